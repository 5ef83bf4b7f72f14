//! CPU time the whole process has run, for benchmarks on a CPU adapter (lavapipe): there the
//! rasteriser's threads are the GPU, and the time they run is the frame's cost whether or not
//! the machine's other work delayed them, so it varies far less from run to run than wall time.

/// Nanoseconds every thread of this process has run on a CPU, from each thread's
/// `/proc/self/task/*/schedstat` (nanosecond resolution, unlike `/proc/self/stat`'s ticks).
/// Threads that ended before the call no longer count, so take differences over spans in which
/// no thread ends. `None` off Linux.
pub fn process_cpu_ns() -> Option<u64> {
    cpu_split().map(CpuSplit::total)
}

/// CPU time split by what ran it. On lavapipe the driver's queue thread executes the command
/// buffers: it runs the vertex stage, primitive setup and binning, one thread for the whole
/// frame, while the `llvmpipe-N` threads rasterise and run the fragment stage. The split shows
/// which of the two a frame waits on, which the GPU timers cannot: they time the draw whole.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CpuSplit {
    /// The process's main thread and the threads tessera names (its page loaders).
    pub app_ns: u64,
    /// The driver's other threads (lavapipe: its queue thread).
    pub queue_ns: u64,
    /// llvmpipe's rasteriser threads.
    pub raster_ns: u64,
}

impl CpuSplit {
    /// The time run between `earlier` and `self`.
    pub fn since(self, earlier: CpuSplit) -> CpuSplit {
        CpuSplit {
            app_ns: self.app_ns.saturating_sub(earlier.app_ns),
            queue_ns: self.queue_ns.saturating_sub(earlier.queue_ns),
            raster_ns: self.raster_ns.saturating_sub(earlier.raster_ns),
        }
    }

    pub fn total(self) -> u64 {
        self.app_ns + self.queue_ns + self.raster_ns
    }

    /// Each role's time over `n` (a frame's share of `n` frames).
    pub fn divided_by(self, n: u64) -> CpuSplit {
        CpuSplit { app_ns: self.app_ns / n, queue_ns: self.queue_ns / n, raster_ns: self.raster_ns / n }
    }

    /// Counts `ns` run by a thread named `name`, the main thread where `main`.
    fn add(&mut self, main: bool, name: &str, ns: u64) {
        let slot = if name.starts_with("llvmpipe-") {
            &mut self.raster_ns
        } else if main || name.starts_with("vt-loader-") {
            &mut self.app_ns
        } else {
            &mut self.queue_ns
        };
        *slot += ns;
    }
}

/// The process's CPU time so far by [`CpuSplit`]'s roles, with [`process_cpu_ns`]' caveat
/// about threads that end. `None` off Linux.
pub fn cpu_split() -> Option<CpuSplit> {
    let pid = std::process::id().to_string();
    let mut split = CpuSplit::default();
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path();
        let (Ok(stat), Ok(name)) =
            (std::fs::read_to_string(path.join("schedstat")), std::fs::read_to_string(path.join("comm")))
        else {
            continue;
        };
        let ns = stat.split_whitespace().next()?.parse::<u64>().ok()?;
        split.add(path.file_name().is_some_and(|t| t.to_str() == Some(pid.as_str())), name.trim_end(), ns);
    }
    Some(split)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Some tens of milliseconds of work on this thread.
    fn busy() {
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(i));
        }
        std::hint::black_box(x);
    }

    #[test]
    fn threads_are_counted_by_their_role() {
        let mut split = CpuSplit::default();
        split.add(true, "tessera", 1);
        split.add(false, "vt-loader-0", 2);
        split.add(false, "tessera", 40);
        split.add(false, "tessera:disk$0", 100);
        split.add(false, "llvmpipe-0", 1000);
        split.add(false, "llvmpipe-1", 2000);
        assert_eq!(split, CpuSplit { app_ns: 3, queue_ns: 140, raster_ns: 3000 });
        assert_eq!(split.total(), 3143);
        assert_eq!(split.divided_by(2), CpuSplit { app_ns: 1, queue_ns: 70, raster_ns: 1500 });
        let later = CpuSplit { app_ns: 5, queue_ns: 150, raster_ns: 3500 };
        assert_eq!(later.since(split), CpuSplit { app_ns: 2, queue_ns: 10, raster_ns: 500 });
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_split_counts_this_thread_s_work() {
        // The test harness runs tests on threads of its own, which count as the queue's.
        let before = cpu_split().expect("schedstat readable");
        busy();
        let d = cpu_split().unwrap().since(before);
        assert!(d.app_ns + d.queue_ns > 1_000_000, "{d:?}");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn cpu_time_grows_with_work_done() {
        let before = process_cpu_ns().expect("schedstat readable");
        busy();
        let after = process_cpu_ns().unwrap();
        assert!(after > before + 1_000_000, "{before} → {after}");
    }
}

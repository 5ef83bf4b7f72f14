//! CPU time the whole process has run, for benchmarks on a CPU adapter (lavapipe): there the
//! rasteriser's threads are the GPU, and the time they run is the frame's cost whether or not
//! the machine's other work delayed them, so it varies far less from run to run than wall time.

/// Nanoseconds every thread of this process has run on a CPU, from each thread's
/// `/proc/self/task/*/schedstat` (nanosecond resolution, unlike `/proc/self/stat`'s ticks).
/// Threads that ended before the call no longer count, so take differences over spans in which
/// no thread ends. `None` off Linux.
pub fn process_cpu_ns() -> Option<u64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let Ok(text) = std::fs::read_to_string(task.ok()?.path().join("schedstat")) else {
            continue;
        };
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn cpu_time_grows_with_work_done() {
        let before = process_cpu_ns().expect("schedstat readable");
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(i));
        }
        std::hint::black_box(x);
        let after = process_cpu_ns().unwrap();
        assert!(after > before + 1_000_000, "{before} → {after}");
    }
}

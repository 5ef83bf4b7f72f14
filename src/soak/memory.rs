//! Memory readings of the soak: resident memory, the C heap, OS page faults, GPU bytes, and
//! the growth judged from the first readings to the last.

use super::*;

/// Memory after one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MemorySample {
    pub frame: u64,
    /// Resident set size of the process (`VmRSS`); `None` off Linux. On lavapipe it includes
    /// what the "GPU" holds, since that memory is the process's own.
    pub rss_bytes: Option<u64>,
    /// `VmRSS` again after glibc's `malloc_trim` handed the heap's free pages back to the
    /// system, so that it counts what the process holds rather than what its allocator keeps
    /// for later (the same reading elsewhere).
    pub rss_trimmed_bytes: Option<u64>,
    /// Bytes the C heap has handed out and not had back (glibc's `mallinfo2`; `None` off
    /// glibc): Rust's, wgpu's and lavapipe's allocations, lavapipe's "GPU memory" included.
    pub heap_bytes: Option<u64>,
    /// The scene's textures (`GpuScene::texture_bytes`: the virtual texture's caches and page
    /// table).
    pub scene_texture_bytes: u64,
    /// The offscreen target: colour, MSAA colour and depth.
    pub target_texture_bytes: u64,
    /// The scene's buffers that the renderer exposes: vertices, indices, the wireframe line
    /// list and the displacement weld records (not its private patch and per-part buffers).
    pub scene_buffer_bytes: u64,
    /// Everything the device's memory allocator holds for buffers and textures, the
    /// renderer's own included (Vulkan and DX12; `None` elsewhere).
    pub gpu_allocated_bytes: Option<u64>,
    pub gpu_allocations: Option<usize>,
}

/// Memory growth in percent: from frame [`RSS_FRAME`] to the end, as read, and the growth
/// judged.
///
/// Resident memory on lavapipe is a poor leak detector: the same path, to the same frame,
/// reads up to 10 % apart from one run to the next, because lavapipe's and the loaders'
/// threads each fill glibc arenas of their own, whose partly used pages stay resident, and
/// LLVM's JIT buffers and code pages come and go beside them. So the quantity judged is the
/// heap's bytes in use, which only a leak raises (a leaked scene, texture, buffer or pipeline
/// is memory lavapipe or wgpu allocated there); where glibc is not there to say, it is the
/// trimmed resident set.
///
/// Even the heap, read in the same scene and state, moves by some 10 % between readings. In
/// one such pair heaptrack put the whole 37 MiB difference in `libvulkan_lvp.so`, allocated on
/// its queue thread while it ran command buffers: that is where llvmpipe compiles the shader
/// variants each draw's state needs, and it evicts them by limits of its own. So two readings
/// can tell a full cache from an emptied one, not a leak. The growth judged is that of the floor: the lowest reading over
/// the first third of the readings from frame [`RSS_FRAME`], against the lowest over the last
/// third. A leak lifts every reading after it, the lowest too; a cache that fills and empties
/// lifts only some.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MemoryGrowth {
    /// Frame [`RSS_FRAME`]'s reading against the last.
    pub end_to_end: Growth,
    /// The lowest reading over the first third of the readings against the lowest over the
    /// last third.
    pub floor_to_floor: Growth,
    /// Which quantity is judged, floor to floor: `heap` or `rss_trimmed`.
    pub judged: String,
    /// Its two floors, in bytes.
    pub floors: Option<(u64, u64)>,
    /// Whether the run is long enough to judge it ([`RSS_CHECK_MIN_FRAMES`]).
    pub checked: bool,
    pub limit_percent: f64,
}

/// Growth in percent of each quantity a [`MemorySample`] reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Growth {
    pub rss: Option<f64>,
    pub rss_trimmed: Option<f64>,
    pub heap: Option<f64>,
}

type Quantity = fn(&MemorySample) -> Option<u64>;
const RSS: Quantity = |m| m.rss_bytes;
const RSS_TRIMMED: Quantity = |m| m.rss_trimmed_bytes;
const HEAP: Quantity = |m| m.heap_bytes;

fn percent((a, b): (u64, u64)) -> Option<f64> {
    (a > 0).then(|| (b as f64 - a as f64) / a as f64 * 100.0)
}

impl Growth {
    fn of(pair: impl Fn(Quantity) -> Option<(u64, u64)>) -> Self {
        let p = |q| pair(q).and_then(percent);
        Self { rss: p(RSS), rss_trimmed: p(RSS_TRIMMED), heap: p(HEAP) }
    }
}

impl MemoryGrowth {
    /// The growth over `samples`, the readings of a run of `frames` frames in frame order.
    pub(super) fn new(samples: &[MemorySample], frames: u64) -> Self {
        let at = samples.iter().find(|s| s.frame == RSS_FRAME && frames > RSS_FRAME);
        let end = samples.last().filter(|_| at.is_some());
        let ends = |q: Quantity| Some((q(at?)?, q(end?)?));
        let floors = |q: Quantity| Self::floors(samples, end?.frame, q);
        let heap = samples.last().is_some_and(|e| e.heap_bytes.is_some());
        let (judged, quantity) = if heap { ("heap", HEAP) } else { ("rss_trimmed", RSS_TRIMMED) };
        let mut g = Self {
            end_to_end: Growth::of(ends),
            floor_to_floor: Growth::of(floors),
            judged: judged.to_string(),
            floors: floors(quantity),
            checked: false,
            limit_percent: GROWTH_LIMIT_PERCENT,
        };
        g.checked = frames >= RSS_CHECK_MIN_FRAMES && g.judged_percent().is_some();
        g
    }

    /// The lowest of `q` over the readings in the first third of frames [`RSS_FRAME`]..=`end`
    /// and over those in the last third.
    fn floors(samples: &[MemorySample], end: u64, q: Quantity) -> Option<(u64, u64)> {
        let third = end.saturating_sub(RSS_FRAME) / 3;
        let lowest = |frames: std::ops::RangeInclusive<u64>| {
            samples.iter().filter(|s| frames.contains(&s.frame)).filter_map(q).min()
        };
        Some((lowest(RSS_FRAME..=RSS_FRAME + third)?, lowest(end - third..=end)?))
    }

    /// The growth judged: the judged quantity's, floor to floor.
    pub fn judged_percent(&self) -> Option<f64> {
        self.floors.and_then(percent)
    }
}

/// Reads a `kB` field of `/proc/self/status` as bytes.
pub(super) fn proc_status_bytes(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line[field.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kb * 1024)
}

/// Bytes the C heap has handed out and not yet had back (glibc's `mallinfo2`: `uordblks`
/// plus `hblkhd`, over every arena), or `None` off glibc. Rust's allocations, wgpu's and
/// lavapipe's "device memory" all come from there, so a leak in any of them grows it; the
/// allocator's free pages, code pages and LLVM's JIT buffers do not count.
pub(super) fn heap_in_use() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        #[repr(C)]
        struct Mallinfo2 {
            arena: usize,
            ordblks: usize,
            smblks: usize,
            hblks: usize,
            hblkhd: usize,
            usmblks: usize,
            fsmblks: usize,
            uordblks: usize,
            fordblks: usize,
            keepcost: usize,
        }
        unsafe extern "C" {
            fn mallinfo2() -> Mallinfo2;
        }
        // SAFETY: mallinfo2 (glibc 2.33 and later) takes nothing and returns a struct by
        // value; it only reads the allocator's counters under its locks.
        let m = unsafe { mallinfo2() };
        Some((m.uordblks + m.hblkhd) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    None
}

/// `VmRSS` after handing the heap's free pages back to the system (glibc's `malloc_trim`).
pub(super) fn trimmed_rss() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> std::ffi::c_int;
        }
        // SAFETY: malloc_trim takes no pointers and may be called at any time; it only
        // returns free memory of the allocator's arenas to the system.
        unsafe {
            malloc_trim(0);
        }
    }
    proc_status_bytes("VmRSS:")
}

pub(super) fn os_page_faults() -> Option<OsPageFaults> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the command name in parentheses: state, ppid, pgrp, session, tty_nr, tpgid,
    // flags, minflt, cminflt, majflt.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    Some(OsPageFaults { minor: fields.get(7)?.parse().ok()?, major: fields.get(9)?.parse().ok()? })
}

pub(super) fn scene_buffer_bytes(scene: &GpuScene) -> u64 {
    let m = &scene.mesh;
    m.vertices.size()
        + m.indices.size()
        + m.line_indices.as_ref().map_or(0, |(b, _)| b.size())
        + scene.displace.as_ref().map_or(0, |d| d.weld.size())
}

pub(super) fn allocator(gpu: &GpuContext) -> Option<(u64, usize)> {
    gpu.device.generate_allocator_report().map(|r| (r.total_allocated_bytes, r.allocations.len()))
}

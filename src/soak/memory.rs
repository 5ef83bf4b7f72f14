//! Memory readings of the soak: resident memory, the C heap, OS page faults, GPU bytes, and
//! the growth judged between frame `RSS_FRAME` and the end.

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

/// Memory growth from frame [`RSS_FRAME`] to the end, in percent.
///
/// Resident memory on lavapipe is a poor leak detector: the same path, to the same frame,
/// reads up to 10 % apart from one run to the next, because lavapipe's and the loaders'
/// threads each fill glibc arenas of their own, whose partly used pages stay resident, and
/// LLVM's JIT buffers and code pages come and go beside them. So the growth judged is that of
/// the heap's bytes in use, which only a leak raises (a leaked scene, texture, buffer or
/// pipeline is memory lavapipe or wgpu allocated there); where glibc is not there to say, it
/// is the trimmed resident set's.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MemoryGrowth {
    pub rss_percent: Option<f64>,
    pub rss_trimmed_percent: Option<f64>,
    pub heap_percent: Option<f64>,
    /// Which one is judged: `heap` or `rss_trimmed`.
    pub judged: String,
    /// Whether the run is long enough to judge it ([`RSS_CHECK_MIN_FRAMES`]).
    pub checked: bool,
    pub limit_percent: f64,
}

impl MemoryGrowth {
    pub(super) fn new(at: Option<&MemorySample>, end: &MemorySample, frames: u64) -> Self {
        let growth = |f: fn(&MemorySample) -> Option<u64>| match (at.and_then(f), f(end)) {
            (Some(a), Some(b)) if a > 0 => Some((b as f64 - a as f64) / a as f64 * 100.0),
            _ => None,
        };
        let heap_percent = growth(|m| m.heap_bytes);
        let judged = if end.heap_bytes.is_some() { "heap" } else { "rss_trimmed" };
        let mut g = Self {
            rss_percent: growth(|m| m.rss_bytes),
            rss_trimmed_percent: growth(|m| m.rss_trimmed_bytes),
            heap_percent,
            judged: judged.to_string(),
            checked: false,
            limit_percent: GROWTH_LIMIT_PERCENT,
        };
        g.checked = frames >= RSS_CHECK_MIN_FRAMES && g.judged_percent().is_some();
        g
    }

    pub fn judged_percent(&self) -> Option<f64> {
        if self.judged == "heap" { self.heap_percent } else { self.rss_trimmed_percent }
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

//! Memory readings of the soak: resident memory, the C heap, OS page faults, GPU bytes, and
//! the growth judged from the first readings to the last.

use super::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    /// Bytes Rust code holds on the heap ([`CountingAllocator`]; `None` where the program
    /// does not use it): tessera's, wgpu's and naga's data, not the driver's.
    pub rust_heap_bytes: Option<u64>,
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
    /// The device's live objects, where the backend counts them (`None` elsewhere).
    pub gpu_objects: Option<GpuObjects>,
}

/// Live objects of one device, by kind (wgpu-hal's counters). A leaked pipeline, bind group
/// or view holds few bytes of Rust heap but is one more here. Textures are left out: wgpu-hal
/// 30's Vulkan backend counts their destruction and not their creation, so the count only
/// falls; their views stand for them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct GpuObjects {
    pub buffers: u64,
    pub texture_views: u64,
    pub samplers: u64,
    pub bind_groups: u64,
    pub bind_group_layouts: u64,
    pub pipeline_layouts: u64,
    pub shader_modules: u64,
    pub render_pipelines: u64,
    pub compute_pipelines: u64,
    pub query_sets: u64,
}

impl GpuObjects {
    /// The device's counts, or `None` where its backend keeps none.
    pub fn of(device: &wgpu::Device) -> Option<Self> {
        let c = device.get_internal_counters().hal;
        let n = |c: &wgpu::wgt::InternalCounter| c.read().max(0) as u64;
        let objects = Self {
            buffers: n(&c.buffers),
            texture_views: n(&c.texture_views),
            samplers: n(&c.samplers),
            bind_groups: n(&c.bind_groups),
            bind_group_layouts: n(&c.bind_group_layouts),
            pipeline_layouts: n(&c.pipeline_layouts),
            shader_modules: n(&c.shader_modules),
            render_pipelines: n(&c.render_pipelines),
            compute_pipelines: n(&c.compute_pipelines),
            query_sets: n(&c.query_sets),
        };
        (objects.total() > 0).then_some(objects)
    }

    pub fn total(&self) -> u64 {
        let Self {
            buffers,
            texture_views,
            samplers,
            bind_groups,
            bind_group_layouts,
            pipeline_layouts,
            shader_modules,
            render_pipelines,
            compute_pipelines,
            query_sets,
        } = *self;
        buffers
            + texture_views
            + samplers
            + bind_groups
            + bind_group_layouts
            + pipeline_layouts
            + shader_modules
            + render_pipelines
            + compute_pipelines
            + query_sets
    }
}

/// Memory growth in percent: from frame [`RSS_FRAME`] to the end, as read, and the growth
/// judged.
///
/// Resident memory and the C heap are poor leak detectors on a CPU adapter: both hold the
/// driver, whose arenas and shader caches come and go between two readings of the same state
/// (docs/benchmarks.md, Soak). So the quantity judged is what tessera holds
/// ([`MemorySample::held_bytes`]: its Rust heap and its device memory), which a leaked scene,
/// texture, buffer or pipeline raises and the driver's caches do not. Where the Rust heap is
/// not counted it is the C heap, and off glibc the trimmed resident set.
///
/// Even so, the growth judged is that of the floor: the lowest reading over the first third
/// of the readings from frame [`RSS_FRAME`], against the lowest over the last third. A leak
/// lifts every reading after it, the lowest too; a cache that fills and empties lifts only
/// some.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MemoryGrowth {
    /// Frame [`RSS_FRAME`]'s reading against the last.
    pub end_to_end: Growth,
    /// The lowest reading over the first third of the readings against the lowest over the
    /// last third.
    pub floor_to_floor: Growth,
    /// Which quantity is judged, floor to floor: `held`, or where the Rust heap is not
    /// counted, `heap`, or off glibc `rss_trimmed`.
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
    /// What tessera holds: the Rust heap and the device memory (see [`MemoryGrowth`]).
    pub held: Option<f64>,
    /// The device's live objects, all kinds together.
    pub gpu_objects: Option<f64>,
}

type Quantity = fn(&MemorySample) -> Option<u64>;
const RSS: Quantity = |m| m.rss_bytes;
const RSS_TRIMMED: Quantity = |m| m.rss_trimmed_bytes;
const HEAP: Quantity = |m| m.heap_bytes;
const HELD: Quantity = |m| m.held_bytes();
const GPU_OBJECTS: Quantity = |m| m.gpu_objects.map(|o| o.total());

impl MemorySample {
    /// What tessera holds: its Rust heap and the device memory of its buffers and textures.
    pub fn held_bytes(&self) -> Option<u64> {
        Some(self.rust_heap_bytes? + self.gpu_allocated_bytes.unwrap_or(0))
    }
}

fn percent((a, b): (u64, u64)) -> Option<f64> {
    (a > 0).then(|| (b as f64 - a as f64) / a as f64 * 100.0)
}

impl Growth {
    fn of(pair: impl Fn(Quantity) -> Option<(u64, u64)>) -> Self {
        let p = |q| pair(q).and_then(percent);
        Self { rss: p(RSS), rss_trimmed: p(RSS_TRIMMED), heap: p(HEAP), held: p(HELD), gpu_objects: p(GPU_OBJECTS) }
    }
}

impl MemoryGrowth {
    /// The growth over `samples`, the readings of a run of `frames` frames in frame order.
    pub(super) fn new(samples: &[MemorySample], frames: u64) -> Self {
        let at = samples.iter().find(|s| s.frame == RSS_FRAME && frames > RSS_FRAME);
        let end = samples.last().filter(|_| at.is_some());
        let ends = |q: Quantity| Some((q(at?)?, q(end?)?));
        let floors = |q: Quantity| Self::floors(samples, end?.frame, q);
        let last = samples.last();
        let (judged, quantity) = if last.is_some_and(|e| e.rust_heap_bytes.is_some()) {
            ("held", HELD)
        } else if last.is_some_and(|e| e.heap_bytes.is_some()) {
            ("heap", HEAP)
        } else {
            ("rss_trimmed", RSS_TRIMMED)
        };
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

    /// The growth of the device's live objects, floor to floor, judged as the bytes are.
    pub fn objects_percent(&self) -> Option<f64> {
        self.floor_to_floor.gpu_objects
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

/// Bytes handed out through [`CountingAllocator`] and not yet given back.
static RUST_HEAP_BYTES: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting the bytes Rust code holds. The C heap's count
/// ([`heap_in_use`]) includes the driver's own allocations, and lavapipe's caches of compiled
/// shader variants move it by tens of MiB between readings; this count holds only what Rust
/// code allocates, which is every byte of tessera's, wgpu's and naga's data. The program
/// installs it (`src/main.rs`); libraries and their tests need not.
pub struct CountingAllocator;

// SAFETY: every call goes to `System` with the caller's arguments unchanged; the counter is
// only read for reports.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller upholds `alloc`'s contract, which `System.alloc` shares.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            RUST_HEAP_BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            RUST_HEAP_BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, so from `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) };
        RUST_HEAP_BYTES.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `dealloc`, and `new_size` as `realloc` requires.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            RUST_HEAP_BYTES.fetch_add(new_size, Ordering::Relaxed);
            RUST_HEAP_BYTES.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
}

/// Bytes Rust code holds, where the program allocates through [`CountingAllocator`].
pub(super) fn rust_heap_in_use() -> Option<u64> {
    // A running program holds some heap, so zero means nothing has counted.
    Some(RUST_HEAP_BYTES.load(Ordering::Relaxed) as u64).filter(|&b| b > 0)
}

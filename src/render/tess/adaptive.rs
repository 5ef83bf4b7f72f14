//! Adaptive tessellation on the GPU (shaders/tess_adaptive.wgsl): each frame, compute passes
//! give every distinct mesh edge a level from its length on screen, cull the patches that
//! cannot be seen, fit the levels to the triangle budget, and tessellate each visible patch
//! with OpenGL's general tessellator into one bounded list of emitted points and triangles;
//! per mesh part, an indirect compute domain pass then evaluates and displaces its points into
//! a vertex buffer (`cs_domain_adaptive`), and an indexed indirect draw fetches them. The CPU
//! never waits for any of it: the frame's counters come back a frame or more later, for the
//! stats.

use anyhow::{Result, bail};

use super::displaced_points::DisplacedPoint;
use super::general_pattern::MAX_PATCH_POINTS;
use crate::gpu::GpuContext;
use crate::render::base::pipeline::{self, entry};
use crate::settings::InnerLevel;

pub const ADAPTIVE_SHADER: &str = "tess_adaptive.wgsl";
pub(super) const WORKGROUP: u32 = 64;
/// `overflow_at` when nothing overflowed.
pub(super) const NO_OVERFLOW: u32 = u32::MAX;
/// Counts and fits of the levels to the budget per frame (`fit_budget` in the shader says why
/// one is not enough).
pub(super) const BUDGET_ROUNDS: usize = 3;
/// Buckets of the level histogram: inner levels 1, 2–3, 4–7, … 32–63, 64.
pub const HISTOGRAM_BUCKETS: usize = 7;
/// The buckets' names, for the panel and reports.
pub const BUCKET_LABELS: [&str; HISTOGRAM_BUCKETS] = ["1", "2–3", "4–7", "8–15", "16–31", "32–63", "64"];
/// The level view's colour of each bucket, as shown (sRGB, 0..1: `raw_output` writes it to the
/// image unchanged), as `tess_level_colour` in
/// tess_levels.wgsl; `tests/adaptive.rs` holds the two together).
pub const LEVEL_COLOURS: [[f32; 3]; HISTOGRAM_BUCKETS] = [
    [0.2, 0.2, 0.8],
    [0.1, 0.6, 0.9],
    [0.1, 0.8, 0.4],
    [0.7, 0.9, 0.1],
    [1.0, 0.7, 0.1],
    [1.0, 0.3, 0.1],
    [0.9, 0.1, 0.6],
];

crate::gpu_struct! {
    /// One mesh part's dispatch parameters (`AdaptiveParams` in tess_adaptive.wgsl).
    pub struct AdaptiveParams {
        pub first_patch: u32,
        pub part_patches: u32,
        pub part: u32,
        pub patches: u32,
        pub edges: u32,
        pub spacing: u32,
        pub cull_back: u32,
        pub indices_per_triangle: u32,
        pub budget: u32,
        pub triangle_room: u32,
        pub point_room: u32,
        pub watertight: u32,
        pub cull_patches: u32,
        pub inner_rule: u32,
    }
}

crate::gpu_struct! {
    /// One distinct mesh edge and its level this frame (`AdaptiveEdge`, tess_adaptive_common.wgsl).
    pub struct AdaptiveEdge {
        pub start: u32,
        pub end: u32,
        pub level: f32,
        pub screen: f32,
        pub height_min: f32,
        pub height_max: f32,
    }
}

crate::gpu_struct! {
    /// What adaptive mode keeps per patch: its heights' range, and its inner level and emitted
    /// points this frame (`AdaptivePatch`, tess_adaptive_common.wgsl).
    pub struct AdaptivePatch {
        pub height_min: f32,
        pub height_max: f32,
        pub inner: f32,
        pub first_point: u32,
        pub points: u32,
    }
}

crate::gpu_struct! {
    /// One emitted point: its patch and its (u, v) in 16.16 fixed point (`EmittedPoint`).
    pub struct EmittedPoint {
        pub patch_index: u32,
        pub u: u32,
        pub v: u32,
    }
}

crate::gpu_struct! {
    /// One mesh part's indirect arguments, as `close_part` writes them (`PartArgs`): its indexed
    /// draw (wgpu's `DrawIndexedIndirectArgs`), its domain pass's dispatch
    /// (`DispatchIndirectArgs`), and the emitted points that pass evaluates.
    pub struct PartArgs {
        pub index_count: u32,
        pub instance_count: u32,
        pub first_index: u32,
        pub base_vertex: i32,
        pub first_instance: u32,
        pub groups_x: u32,
        pub groups_y: u32,
        pub groups_z: u32,
        pub first_point: u32,
        pub points: u32,
    }
}

/// Where a part's draw and its domain pass's dispatch lie in the indirect buffer.
pub(super) const ARGS_STRIDE: u64 = std::mem::size_of::<PartArgs>() as u64;
pub(super) const DISPATCH_OFFSET: u64 = std::mem::offset_of!(PartArgs, groups_x) as u64;

crate::gpu_struct! {
    /// One window of the displaced points, which one storage binding holds: each part's domain
    /// pass runs once per window (`DomainWindow` in displacement.wgsl).
    pub struct DomainWindow {
        pub first_point: u32,
        pub points: u32,
    }
}

crate::gpu_struct! {
    /// The frame's counters (`AdaptiveCounters`): reset before the passes, read back after.
    pub struct AdaptiveCounters {
        pub wanted: u32,
        pub first_wanted: u32,
        pub triangles: u32,
        pub points: u32,
        pub overflow_at: u32,
        pub culled: u32,
        pub dropped: u32,
        pub flat: u32,
        pub part_start: u32,
        pub point_start: u32,
        pub scale: f32,
        pub most_points: u32,
        pub histogram: [u32; 8],
    }
}

impl AdaptiveCounters {
    pub(super) fn reset() -> Self {
        Self { overflow_at: NO_OVERFLOW, scale: 1.0, ..bytemuck::Zeroable::zeroed() }
    }
}

/// What one adaptive frame emitted, from its counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdaptiveStats {
    /// Triangles drawn.
    pub triangles: u64,
    /// Triangles the visible patches wanted before the budget lowered their levels.
    pub wanted: u64,
    pub patches_culled: u32,
    /// Patches that did not fit the emitted lists (zero unless the budget scale fell short).
    pub patches_dropped: u32,
    /// Emitted patches whose inner level the flatness rule lowered.
    pub patches_flat: u32,
    /// The budget lowered every level this frame.
    pub budget_scaled: bool,
    /// Emitted patches by inner level: 1, 2–3, 4–7, 8–15, 16–31, 32–63, 64.
    pub histogram: [u32; HISTOGRAM_BUCKETS],
}

impl AdaptiveStats {
    pub(super) fn of(c: &AdaptiveCounters, triangle_room: u32) -> Self {
        let drawn = c.triangles.min(c.overflow_at).min(triangle_room);
        let mut histogram = [0; HISTOGRAM_BUCKETS];
        histogram.copy_from_slice(&c.histogram[..HISTOGRAM_BUCKETS]);
        Self {
            triangles: u64::from(drawn),
            wanted: u64::from(c.first_wanted),
            patches_culled: c.culled,
            patches_dropped: c.dropped,
            patches_flat: c.flat,
            budget_scaled: c.scale < 1.0,
            histogram,
        }
    }
}

/// The passes, in dispatch order (entry points of tess_adaptive.wgsl).
pub(super) struct Pipelines {
    pub(super) measure_edges: wgpu::ComputePipeline,
    pub(super) count_patches: wgpu::ComputePipeline,
    pub(super) fit_budget: wgpu::ComputePipeline,
    pub(super) scale_edges: wgpu::ComputePipeline,
    pub(super) emit_patches: wgpu::ComputePipeline,
    pub(super) close_part: wgpu::ComputePipeline,
}

impl Pipelines {
    fn new(device: &wgpu::Device, layout: &wgpu::PipelineLayout, source: &str) -> Self {
        let module = pipeline::shader_module(device, ADAPTIVE_SHADER, source);
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Self {
            measure_edges: make("measure_edges"),
            count_patches: make("count_patches"),
            fit_budget: make("fit_budget"),
            scale_edges: make("scale_edges"),
            emit_patches: make("emit_patches"),
            close_part: make("close_part"),
        }
    }
}

/// `AdaptiveParams::inner_rule`'s values (`INNER_*` in tess_adaptive.wgsl).
pub const INNER_FINEST: u32 = 0;
pub const INNER_AREA: u32 = 1;

pub(super) fn inner_rule_code(rule: InnerLevel) -> u32 {
    match rule {
        InnerLevel::Finest => INNER_FINEST,
        InnerLevel::Area => INNER_AREA,
    }
}

/// The long-lived half: the passes and their layouts.
pub struct AdaptivePass {
    /// Made when a frame first draws adaptive tessellation: llvmpipe keeps compiled code, and
    /// uniform-only runs need none of it.
    pipelines: std::cell::OnceCell<Pipelines>,
    device: wgpu::Device,
    source: String,
    pipeline_layout: wgpu::PipelineLayout,
    pub(super) compute_layout: wgpu::BindGroupLayout,
    /// Group 3 of the domain pass: the edges' levels, the emitted points, the patches, the
    /// parts' arguments, and a window of the displaced points with its uniforms.
    pub domain_layout: wgpu::BindGroupLayout,
    /// Dynamic-offset stride of the compute passes' parameters and of the domain windows.
    pub(super) params_stride: u64,
    /// The most displaced points one storage binding holds.
    pub(super) window_room: u64,
}

impl AdaptivePass {
    /// `window_points`: [`RendererConfig::adaptive_window_points`](crate::render::RendererConfig).
    pub fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        source: &str,
        window_points: Option<u64>,
    ) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let read = |b| entry::storage(b, c, true);
        let write = |b| entry::storage(b, c, false);
        let entries = [
            entry::uniform_dynamic(0, c),
            read(1),
            read(2),
            read(3),
            read(4),
            write(5),
            write(6),
            write(7),
            write(8),
            write(9),
        ];
        let compute_layout = pipeline::bind_group_layout(device, "adaptive tessellation", &entries);
        let domain_entries = [read(0), read(1), read(2), write(9), entry::uniform_dynamic(11, c)];
        let domain_layout = pipeline::bind_group_layout(device, "adaptive domain pass", &domain_entries);
        let pipeline_layout =
            pipeline::pipeline_layout(device, "adaptive tessellation", &[frame_layout, &compute_layout]);
        let limits = device.limits();
        let align = u64::from(limits.min_uniform_buffer_offset_alignment);
        let uniform = std::mem::size_of::<AdaptiveParams>().max(std::mem::size_of::<DomainWindow>()) as u64;
        let params_stride = uniform.div_ceil(align) * align;
        let binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let binding_points = binding / std::mem::size_of::<DisplacedPoint>() as u64;
        // Four points are 256 bytes, so every window starts at an aligned offset.
        let window_room = (window_points.unwrap_or(binding_points).min(binding_points) / 4 * 4).max(4);
        Self {
            pipelines: std::cell::OnceCell::new(),
            device: device.clone(),
            source: source.to_string(),
            pipeline_layout,
            compute_layout,
            domain_layout,
            params_stride,
            window_room,
        }
    }

    /// The passes made from `source`, unless that is what they run already. Returns whether
    /// they were made anew.
    pub fn reload(&mut self, source: &str) -> bool {
        if self.source == source {
            return false;
        }
        self.source = source.to_string();
        // Made again from the new source when a frame next needs them.
        self.pipelines.take();
        true
    }
}

impl AdaptivePass {
    pub(super) fn pipelines(&self) -> &Pipelines {
        self.pipelines.get_or_init(|| Pipelines::new(&self.device, &self.pipeline_layout, &self.source))
    }
}

/// The mesh buffers the passes read, which the displacement technique already holds.
pub struct MeshBuffers<'a> {
    pub vertices: &'a wgpu::Buffer,
    pub indices: &'a wgpu::Buffer,
    pub weld: &'a wgpu::Buffer,
    pub patches: &'a wgpu::Buffer,
}

/// How large the emitted lists are, and what they hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    pub budget: u32,
    pub triangle_room: u32,
    pub point_room: u32,
    /// 3, or 6 for the line-list wireframe.
    pub indices_per_triangle: u32,
}

impl Capacity {
    /// Room for `budget` triangles: a patch of T triangles has at most T + 2 points. Fails
    /// where the lists would not fit one storage binding of this adapter, or their displaced
    /// points one buffer.
    pub fn new(gpu: &GpuContext, budget: u32, patches: u32, line_list: bool) -> Result<Self> {
        let indices_per_triangle = if line_list { 6 } else { 3 };
        let point_room = budget.saturating_add(2 * patches.min(budget)).max(MAX_PATCH_POINTS);
        let limits = gpu.device.limits();
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let index_bytes = u64::from(budget) * u64::from(indices_per_triangle) * 4;
        let point_bytes = u64::from(point_room) * std::mem::size_of::<EmittedPoint>() as u64;
        if index_bytes.max(point_bytes) > max {
            bail!(
                "a triangle budget of {budget} needs {} bytes of emitted data, more than this adapter's storage binding limit ({max} bytes); lower --tess-budget",
                index_bytes.max(point_bytes)
            );
        }
        let displaced_bytes = u64::from(point_room) * std::mem::size_of::<DisplacedPoint>() as u64;
        if displaced_bytes > limits.max_buffer_size {
            bail!(
                "a triangle budget of {budget} needs {displaced_bytes} bytes of displaced points, more than this adapter's buffer size limit ({} bytes); lower --tess-budget",
                limits.max_buffer_size
            );
        }
        Ok(Self { budget, triangle_room: budget, point_room, indices_per_triangle })
    }
}

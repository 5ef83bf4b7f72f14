//! Adaptive tessellation on the GPU (shaders/tess_adaptive.wgsl): each frame, compute passes
//! give every distinct mesh edge a level from its length on screen, cull the patches that
//! cannot be seen, fit the levels to the triangle budget, and tessellate each visible patch
//! with OpenGL's general tessellator into one bounded list of emitted points and triangles;
//! per mesh part, an indirect compute domain pass then evaluates and displaces its points into
//! a vertex buffer (`cs_domain_adaptive`), and an indexed indirect draw fetches them. The CPU
//! never waits for any of it: the frame's counters come back a frame or more later, for the
//! stats.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

use super::displaced_points::DisplacedPoint;
use super::general_pattern::{MAX_PATCH_POINTS, spacing_code};
use super::pipeline::{self, entry};
use crate::gpu::GpuContext;
use crate::settings::AdaptiveTess;
use crate::tess::flatness::HeightRanges;
use crate::tess::patches::CanonicalEdge;

pub const ADAPTIVE_SHADER: &str = "tess_adaptive.wgsl";
const WORKGROUP: u32 = 64;
/// `overflow_at` when nothing overflowed.
const NO_OVERFLOW: u32 = u32::MAX;
/// Counts and fits of the levels to the budget per frame (`fit_budget` in the shader says why
/// one is not enough).
const BUDGET_ROUNDS: usize = 3;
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
    /// What adaptive mode keeps per patch: its heights' range and its inner level this frame
    /// (`AdaptivePatch`, tess_adaptive_common.wgsl).
    pub struct AdaptivePatch {
        pub height_min: f32,
        pub height_max: f32,
        pub inner: f32,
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
const ARGS_STRIDE: u64 = std::mem::size_of::<PartArgs>() as u64;
const DISPATCH_OFFSET: u64 = std::mem::offset_of!(PartArgs, groups_x) as u64;

crate::gpu_struct! {
    /// One dispatch of the domain pass: a part's points that lie in one window of the displaced
    /// points (`DomainWindow` in displacement.wgsl).
    pub struct DomainWindow {
        pub part: u32,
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
        pub histogram: [u32; 8],
    }
}

impl AdaptiveCounters {
    fn reset() -> Self {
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
    fn of(c: &AdaptiveCounters, triangle_room: u32) -> Self {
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
struct Pipelines {
    measure_edges: wgpu::ComputePipeline,
    count_patches: wgpu::ComputePipeline,
    fit_budget: wgpu::ComputePipeline,
    scale_edges: wgpu::ComputePipeline,
    emit_patches: wgpu::ComputePipeline,
    close_part: wgpu::ComputePipeline,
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

/// The long-lived half: the passes and their layouts.
pub struct AdaptivePass {
    /// Made when a frame first draws adaptive tessellation: llvmpipe keeps compiled code, and
    /// uniform-only runs need none of it.
    pipelines: std::cell::OnceCell<Pipelines>,
    device: wgpu::Device,
    source: String,
    pipeline_layout: wgpu::PipelineLayout,
    compute_layout: wgpu::BindGroupLayout,
    /// Group 3 of the domain pass: the edges' levels, the emitted points, the patches, the
    /// parts' arguments, and a window of the displaced points with its uniforms.
    pub domain_layout: wgpu::BindGroupLayout,
    /// Dynamic-offset stride of the compute passes' parameters and of the domain windows.
    params_stride: u64,
    /// The most displaced points one storage binding holds.
    window_room: u64,
}

impl AdaptivePass {
    /// `window_points`: [`RendererConfig::adaptive_window_points`](super::RendererConfig).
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
        let domain_entries = [read(0), read(1), read(2), write(9), read(10), entry::uniform_dynamic(11, c)];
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
    fn pipelines(&self) -> &Pipelines {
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

/// One scene's half: the edges' levels, the emitted lists and the draws.
pub struct AdaptiveScene {
    pub capacity: Capacity,
    edges: u32,
    patches: u32,
    /// (first patch, patches) of each part.
    parts: Vec<(u32, u32)>,
    buffers: Buffers,
    compute_group: wgpu::BindGroup,
    /// The domain pass's group 3, one per window of the displaced points.
    domain_groups: Vec<wgpu::BindGroup>,
    readback: CounterReadback,
}

/// The records a scene's adaptive buffers start from.
struct Records<'a> {
    edges: &'a [AdaptiveEdge],
    patches: &'a [AdaptivePatch],
}

/// One scene's buffers for adaptive mode: the edges' levels, the counters and draws, and the
/// emitted lists sized for a capacity.
struct Buffers {
    edges: wgpu::Buffer,
    patches: wgpu::Buffer,
    params: wgpu::Buffer,
    state: wgpu::Buffer,
    args: wgpu::Buffer,
    points: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// The domain pass's output, which the draws fetch: one `DisplacedPoint` per emitted point.
    displaced: wgpu::Buffer,
    /// Each (part, window)'s `DomainWindow`, `params_stride` apart.
    windows: wgpu::Buffer,
}

impl Buffers {
    fn new(device: &wgpu::Device, pass: &AdaptivePass, records: Records, parts: usize, c: Capacity) -> Self {
        let storage = |label, bytes: &[u8], size: usize| {
            let zeros = vec![0; size];
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() { &zeros } else { bytes },
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let edges = storage("adaptive edges", bytemuck::cast_slice(records.edges), size_of::<AdaptiveEdge>());
        let patches = storage("adaptive patches", bytemuck::cast_slice(records.patches), size_of::<AdaptivePatch>());
        let buffer = |label, size: u64, usage| {
            let size = size.max(16);
            device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
        };
        use wgpu::BufferUsages as U;
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        let args_bytes = parts as u64 * ARGS_STRIDE;
        let point_bytes = u64::from(c.point_room) * std::mem::size_of::<EmittedPoint>() as u64;
        let index_bytes = u64::from(c.triangle_room) * u64::from(c.indices_per_triangle) * 4;
        let displaced_bytes = u64::from(c.point_room) * std::mem::size_of::<DisplacedPoint>() as u64;
        let window_bytes = (parts * windows(c, pass.window_room).len()).max(1) as u64 * pass.params_stride;
        Self {
            edges,
            patches,
            params: buffer("adaptive params", pass.params_stride * parts.max(1) as u64, U::UNIFORM | U::COPY_DST),
            state: buffer("adaptive state", counters + args_bytes, U::STORAGE | U::COPY_SRC | U::COPY_DST),
            args: buffer("adaptive draws", args_bytes, U::INDIRECT | U::STORAGE | U::COPY_DST),
            points: buffer("emitted points", point_bytes, U::STORAGE),
            indices: buffer("emitted indices", index_bytes, U::STORAGE | U::INDEX),
            displaced: buffer("adaptive displaced points", displaced_bytes, U::STORAGE | U::VERTEX),
            windows: buffer("adaptive domain windows", window_bytes, U::UNIFORM | U::COPY_DST),
        }
    }

    /// The compute passes' group 1, and the domain pass's group 3 for each window.
    fn bind_groups(
        &self,
        device: &wgpu::Device,
        pass: &AdaptivePass,
        mesh: MeshBuffers,
        windows: &[(u64, u64)],
    ) -> (wgpu::BindGroup, Vec<wgpu::BindGroup>) {
        let params = wgpu::BufferBinding {
            buffer: &self.params,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<AdaptiveParams>() as u64),
        };
        let resources = vec![
            wgpu::BindingResource::Buffer(params),
            mesh.vertices.as_entire_binding(),
            mesh.indices.as_entire_binding(),
            mesh.weld.as_entire_binding(),
            mesh.patches.as_entire_binding(),
            self.edges.as_entire_binding(),
            self.state.as_entire_binding(),
            self.points.as_entire_binding(),
            self.indices.as_entire_binding(),
            self.patches.as_entire_binding(),
        ];
        let compute = pipeline::bind_group(device, "adaptive tessellation", &pass.compute_layout, resources);
        let point_bytes = std::mem::size_of::<DisplacedPoint>() as u64;
        let window = |&(first, points): &(u64, u64)| {
            let slice = wgpu::BufferBinding {
                buffer: &self.displaced,
                offset: first * point_bytes,
                size: wgpu::BufferSize::new(points * point_bytes),
            };
            let uniform = wgpu::BufferBinding {
                buffer: &self.windows,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<DomainWindow>() as u64),
            };
            let entries = [
                (0, self.edges.as_entire_binding()),
                (1, self.points.as_entire_binding()),
                (2, self.patches.as_entire_binding()),
                (9, wgpu::BindingResource::Buffer(slice)),
                (10, self.args.as_entire_binding()),
                (11, wgpu::BindingResource::Buffer(uniform)),
            ]
            .map(|(binding, resource)| wgpu::BindGroupEntry { binding, resource });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("adaptive domain pass"),
                layout: &pass.domain_layout,
                entries: &entries,
            })
        };
        (compute, windows.iter().map(window).collect())
    }
}

/// The windows of the displaced points that one storage binding each can hold, as (first
/// point, points): one, unless the emitted lists have room for more points than `room`.
fn windows(c: Capacity, room: u64) -> Vec<(u64, u64)> {
    let total = u64::from(c.point_room);
    (0..total.div_ceil(room).max(1)).map(|w| (w * room, room.min(total - w * room))).collect()
}

impl AdaptiveScene {
    /// `ranges`: the heights each edge and patch can be displaced by (`tess::flatness`).
    pub fn new(
        gpu: &GpuContext,
        pass: &AdaptivePass,
        (mesh, canonical, ranges): (MeshBuffers, &[CanonicalEdge], &HeightRanges),
        parts: Vec<(u32, u32)>,
        capacity: Capacity,
    ) -> Self {
        let edges: Vec<AdaptiveEdge> = canonical
            .iter()
            .zip(&ranges.edges)
            .map(|(e, &[height_min, height_max])| AdaptiveEdge {
                start: e.start,
                end: e.end,
                level: 1.0,
                screen: 1.0,
                height_min,
                height_max,
            })
            .collect();
        let patches: Vec<AdaptivePatch> = ranges
            .patches
            .iter()
            .map(|&[height_min, height_max]| AdaptivePatch { height_min, height_max, inner: 1.0 })
            .collect();
        let records = Records { edges: &edges, patches: &patches };
        let buffers = Buffers::new(&gpu.device, pass, records, parts.len(), capacity);
        let windows = windows(capacity, pass.window_room);
        for part in 0..parts.len() {
            for (w, &(first, points)) in windows.iter().enumerate() {
                let u = DomainWindow { part: part as u32, first_point: first as u32, points: points as u32 };
                let at = (part * windows.len() + w) as u64 * pass.params_stride;
                gpu.queue.write_buffer(&buffers.windows, at, bytemuck::bytes_of(&u));
            }
        }
        let (compute_group, domain_groups) = buffers.bind_groups(&gpu.device, pass, mesh, &windows);
        Self {
            capacity,
            edges: edges.len() as u32,
            patches: parts.iter().map(|p| p.1).sum(),
            parts,
            buffers,
            compute_group,
            domain_groups,
            readback: CounterReadback::default(),
        }
    }

    /// Writes the frame's parameters and resets the counters, through the queue (before the
    /// passes are submitted).
    pub fn write_params(
        &self,
        gpu: &GpuContext,
        adaptive: &AdaptivePass,
        tess: &AdaptiveTess,
        (cull_back, watertight): (bool, bool),
    ) {
        let c = self.capacity;
        for (i, &(first_patch, part_patches)) in self.parts.iter().enumerate() {
            let params = AdaptiveParams {
                first_patch,
                part_patches,
                part: i as u32,
                patches: self.patches,
                edges: self.edges,
                spacing: spacing_code(tess.spacing),
                cull_back: u32::from(cull_back),
                indices_per_triangle: c.indices_per_triangle,
                budget: c.budget,
                triangle_room: c.triangle_room,
                point_room: c.point_room,
                watertight: u32::from(watertight),
                cull_patches: u32::from(tess.cull_patches),
            };
            gpu.queue.write_buffer(
                &self.buffers.params,
                i as u64 * adaptive.params_stride,
                bytemuck::bytes_of(&params),
            );
        }
        gpu.queue.write_buffer(&self.buffers.state, 0, bytemuck::bytes_of(&AdaptiveCounters::reset()));
    }

    fn dispatch(
        &self,
        adaptive: &AdaptivePass,
        pass: &mut wgpu::ComputePass<'_>,
        (pipeline, part, invocations): (&wgpu::ComputePipeline, usize, u32),
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(1, &self.compute_group, &[(part as u64 * adaptive.params_stride) as u32]);
        pass.dispatch_workgroups(invocations.div_ceil(WORKGROUP), 1, 1);
    }

    /// The level pass: every edge's level, fitted to the budget.
    pub fn record_levels(&self, adaptive: &AdaptivePass, pass: &mut wgpu::ComputePass<'_>) {
        let p = adaptive.pipelines();
        self.dispatch(adaptive, pass, (&p.measure_edges, 0, self.edges));
        for _ in 0..BUDGET_ROUNDS {
            self.dispatch(adaptive, pass, (&p.count_patches, 0, self.patches));
            self.dispatch(adaptive, pass, (&p.fit_budget, 0, 1));
        }
        self.dispatch(adaptive, pass, (&p.scale_edges, 0, self.edges));
    }

    /// The pattern pass: each part's visible patches tessellated into the emitted lists, and
    /// its draw's arguments.
    pub fn record_patterns(&self, adaptive: &AdaptivePass, pass: &mut wgpu::ComputePass<'_>) {
        let p = adaptive.pipelines();
        for (i, &(_, n)) in self.parts.iter().enumerate() {
            self.dispatch(adaptive, pass, (&p.emit_patches, i, n));
            self.dispatch(adaptive, pass, (&p.close_part, i, 1));
        }
    }

    /// After the compute pass and before the draws: the draws' arguments into the indirect
    /// buffer.
    pub fn copy_args(&self, encoder: &mut wgpu::CommandEncoder) {
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        let (state, args) = (&self.buffers.state, &self.buffers.args);
        encoder.copy_buffer_to_buffer(state, counters, args, 0, args.size().min(state.size() - counters));
    }

    /// The counters into a readback slot, when one is free.
    pub fn copy_counters(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        self.readback.copy(device, encoder, &self.buffers.state, counters);
    }

    pub fn after_submit(&mut self) {
        self.readback.after_submit();
    }

    /// The newest counters that have come back, as stats (`wait`: wait for the GPU first).
    pub fn stats(&mut self, device: &wgpu::Device, wait: bool) -> Option<AdaptiveStats> {
        if wait && self.readback.pending() {
            let _ = device.poll(wgpu::PollType::wait_indefinitely());
        }
        self.readback.take().map(|c| AdaptiveStats::of(&c, self.capacity.triangle_room))
    }

    /// Records each part's domain pass, an indirect dispatch a window of the displaced points
    /// (the caller has set the pipeline and group 0; `bind_part` binds the part's material and
    /// draw groups, with the part's index).
    pub fn record_domain(
        &self,
        adaptive: &AdaptivePass,
        pass: &mut wgpu::ComputePass<'_>,
        mut bind_part: impl FnMut(&mut wgpu::ComputePass<'_>, usize),
    ) {
        let windows = self.domain_groups.len();
        for i in 0..self.parts.len() {
            bind_part(pass, i);
            for (w, group) in self.domain_groups.iter().enumerate() {
                let offset = ((i * windows + w) as u64 * adaptive.params_stride) as u32;
                pass.set_bind_group(3, group, &[offset]);
                pass.dispatch_workgroups_indirect(&self.buffers.args, i as u64 * ARGS_STRIDE + DISPATCH_OFFSET);
            }
        }
    }

    /// Records each part's indirect draw of the displaced points (materials are bound by
    /// `bind_material`, with the part's index).
    pub fn record_draws(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        mut bind_material: impl FnMut(&mut wgpu::RenderPass<'_>, usize),
    ) {
        pass.set_vertex_buffer(0, self.buffers.displaced.slice(..));
        pass.set_index_buffer(self.buffers.indices.slice(..), wgpu::IndexFormat::Uint32);
        for i in 0..self.parts.len() {
            bind_material(pass, i);
            pass.draw_indexed_indirect(&self.buffers.args, i as u64 * ARGS_STRIDE);
        }
    }
}

const IDLE: u8 = 0;
const COPIED: u8 = 1;
const MAPPING: u8 = 2;
const READY: u8 = 3;
const RING: usize = 3;

/// A ring of small mappable buffers the counters are copied into, mapped asynchronously.
#[derive(Default)]
struct CounterReadback {
    slots: Vec<(wgpu::Buffer, Arc<AtomicU8>, u64)>,
    copies: u64,
}

impl CounterReadback {
    fn copy(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, state: &wgpu::Buffer, bytes: u64) {
        let idle = self.slots.iter().position(|s| s.1.load(Ordering::Acquire) == IDLE);
        let index = match idle {
            Some(i) => i,
            None if self.slots.len() < RING => {
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("adaptive counters readback"),
                    size: bytes,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                self.slots.push((buffer, Arc::new(AtomicU8::new(IDLE)), 0));
                self.slots.len() - 1
            }
            None => return,
        };
        self.copies += 1;
        let slot = &mut self.slots[index];
        encoder.copy_buffer_to_buffer(state, 0, &slot.0, 0, bytes);
        slot.2 = self.copies;
        slot.1.store(COPIED, Ordering::Release);
    }

    fn after_submit(&mut self) {
        for (buffer, state, _) in &self.slots {
            if state.load(Ordering::Acquire) == COPIED {
                state.store(MAPPING, Ordering::Release);
                let state = state.clone();
                buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
                });
            }
        }
    }

    fn pending(&self) -> bool {
        self.slots.iter().any(|s| matches!(s.1.load(Ordering::Acquire), COPIED | MAPPING))
    }

    /// The newest counters that arrived; older arrivals are dropped.
    fn take(&mut self) -> Option<AdaptiveCounters> {
        let ready = |s: &(wgpu::Buffer, Arc<AtomicU8>, u64)| s.1.load(Ordering::Acquire) == READY;
        let newest = self.slots.iter().filter(|s| ready(s)).map(|s| s.2).max()?;
        let mut out = None;
        for (buffer, state, copy) in self.slots.iter().filter(|s| ready(s)) {
            if *copy == newest {
                out = buffer.slice(..).get_mapped_range().ok().map(|d| bytemuck::pod_read_unaligned(&d[..]));
            }
            buffer.unmap();
            state.store(IDLE, Ordering::Release);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_windows_cover_the_room_in_order_each_within_a_binding() {
        let capacity = |point_room| Capacity { budget: 0, triangle_room: 0, point_room, indices_per_triangle: 3 };
        for (room, window, count) in [(2_107_392, 2_097_152, 2), (2_097_152, 2_097_152, 1), (100, 16, 7), (3, 4, 1)] {
            let w = windows(capacity(room), window);
            assert_eq!(w.len(), count, "{room} in {window}");
            let mut next = 0;
            for &(first, points) in &w {
                assert_eq!(first, next);
                assert!(points > 0 && points <= window);
                next += points;
            }
            assert_eq!(next, u64::from(room));
        }
    }
}

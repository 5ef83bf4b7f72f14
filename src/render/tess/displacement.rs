//! The displacement detail in uniform mode: a compute pre-pass that builds the tessellation
//! pattern (points, and indices repeated for a group of patches), then for each chunk of
//! patches a compute domain pass that evaluates and displaces every (patch, pattern point) into
//! a bounded vertex buffer, and the draws that fetch it (adaptive mode's passes and draws are
//! `render::tess::adaptive`'s, with the same draw; the per-scene mesh data here serves both). The domain pass reads a
//! patch's corners, weld and edge records once for a slice of its points, in compute, which
//! spreads over every core of a CPU adapter where the vertex stage of a draw runs on one
//! thread; the draw's vertex stage then only fetches. A frame's points do not all fit (the thesis' sphere at level 64 has
//! 16 million), so the chunks take turns with one buffer: a compute pass, then a render pass
//! that loads what the one before it drew.

use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

use super::adaptive::{AdaptivePass, Capacity, MeshBuffers};
use super::adaptive_scene::AdaptiveScene;
use super::displaced_points::DisplacedPoint;
use crate::gpu::GpuContext;
use crate::render::base::mesh_gpu::GpuMesh;
use crate::render::base::pipeline::{self, entry};
use crate::scene::Scene;
use crate::tess::flatness::{HeightRanges, scene_height_ranges};
use crate::tess::patches::{CanonicalEdge, PatchRecord, WeldRecord};
use crate::tess::{MAX_LEVEL, PatchData, triangle_count, vertex_count};

const WORKGROUP: u32 = 64;

/// Points one draw covers at most (the pattern's indices are repeated for as many patches).
pub const GROUP_POINTS: u32 = 1 << 16;

/// Points one domain invocation evaluates (`DOMAIN_SLICE` in displacement.wgsl).
pub const DOMAIN_SLICE: u32 = 64;

/// Patches one chunk holds at most: its dispatch has a workgroup row for each.
const MAX_CHUNK_PATCHES: u32 = 65535;

/// The domain pass's vertex buffer at most: a storage binding every adapter wgpu runs on has.
const DOMAIN_BYTES: u64 = 128 << 20;

/// The domain passes' entry points in the technique's shader: uniform mode's and adaptive
/// mode's.
pub const DOMAIN_ENTRY: &str = "cs_domain";
pub const ADAPTIVE_DOMAIN_ENTRY: &str = "cs_domain_adaptive";

crate::gpu_struct! {
    /// The pre-pass's parameters: one patch's pattern at `level`.
    pub struct TessParams {
        pub level: u32,
        /// Points and triangles in one patch at `level`.
        pub points: u32,
        pub triangles: u32,
        /// 3 for triangles, 6 for the line-list wireframe (each triangle's three edges).
        pub indices_per_triangle: u32,
        /// Patches the index list covers, each copy offset by `points`.
        pub copies: u32,
    }
}

crate::gpu_struct! {
    /// One mesh part's draw: its first triangle and its triangles, and whether it displaces
    /// watertight; whether its visibility-buffer shading pass adds the background.
    pub struct PartUniforms {
        pub base_triangle: u32,
        pub triangles: u32,
        pub watertight: u32,
        pub shades_background: u32,
    }
}

crate::gpu_struct! {
    /// One point of the tessellation pattern, as the pre-pass writes it (`tess::PatternPoint`
    /// is the CPU reference). The CPU never reads these: the struct gives their size.
    pub struct PatternPoint {
        /// `POINT_CORNER`, `POINT_EDGE` or `POINT_INTERIOR` (tess_common.wgsl).
        pub kind: u32,
        pub index: u32,
        pub step: u32,
        pub level: u32,
        pub bary: [f32; 3],
        pub _pad: u32,
    }
}

crate::gpu_struct! {
    /// One chunk of the domain pass: which of a part's patches it evaluates.
    pub struct DomainChunk {
        /// Counted from the part's first patch.
        pub first_patch: u32,
        pub patches: u32,
        /// Points in one patch's pattern.
        pub points: u32,
    }
}

/// One chunk of a uniform frame: `patches` patches of part `part` from its `first_patch`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub part: usize,
    pub first_patch: u32,
    pub patches: u32,
    /// Points in one patch's pattern.
    pub points: u32,
}

/// Patches one draw covers at `level`: as many as keep its points within [`GROUP_POINTS`].
pub fn group_patches(level: u32) -> u32 {
    (GROUP_POINTS / vertex_count(level)).max(1)
}

/// A uniform frame's chunks at `level`: each part's patches, cut into pieces whose points fit
/// `room` points, each a whole number of draw groups.
pub fn plan_chunks(parts: &[(u32, u32, usize)], level: u32, room: u64) -> Vec<Chunk> {
    let points = vertex_count(level);
    let group = u64::from(group_patches(level));
    // A chunk's patches are one dimension of its dispatch: at most wgpu's default 65535.
    let room = (room / u64::from(points)).min(u64::from(MAX_CHUNK_PATCHES));
    let per_chunk = (room / group * group).max(group) as u32;
    let mut chunks = Vec::new();
    for (part, &(_, patches, _)) in parts.iter().enumerate() {
        let mut first_patch = 0;
        while first_patch < patches {
            let n = per_chunk.min(patches - first_patch);
            chunks.push(Chunk { part, first_patch, patches: n, points });
            first_patch += n;
        }
    }
    chunks
}

/// The domain pass's buffers: the points of one chunk, and each chunk's uniforms. Both grow
/// to what a frame needs, up to [`DOMAIN_BYTES`] of points.
struct DomainBuffers {
    points: wgpu::Buffer,
    chunks: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl DomainBuffers {
    fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, point_bytes: u64, chunk_bytes: u64) -> Self {
        use wgpu::BufferUsages as U;
        let buffer = |label, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
        };
        let points = buffer("displaced points", point_bytes, U::STORAGE | U::VERTEX);
        let chunks = buffer("domain chunks", chunk_bytes, U::UNIFORM | U::COPY_DST);
        let chunk = wgpu::BufferBinding {
            buffer: &chunks,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<DomainChunk>() as u64),
        };
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("domain pass"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::Buffer(chunk) },
                wgpu::BindGroupEntry { binding: 9, resource: points.as_entire_binding() },
            ],
        });
        Self { points, chunks, group }
    }
}

/// The long-lived half: pipelines, layouts and the pattern buffer (sized for level 64).
pub struct DisplacePass {
    compute: wgpu::ComputePipeline,
    /// The WGSL `compute` was made from.
    compute_source: String,
    compute_layout: wgpu::BindGroupLayout,
    pub draw_layout: wgpu::BindGroupLayout,
    /// Group 3 of the domain pass: its chunk's uniforms and the points it writes.
    pub domain_layout: wgpu::BindGroupLayout,
    domain: std::cell::RefCell<Option<DomainBuffers>>,
    params: wgpu::Buffer,
    /// One patch's points (`PatternPoint`), shared by every patch.
    pattern: wgpu::Buffer,
    /// The pattern's triangles (or, for the line-list wireframe, their edges) as point indices.
    indices: wgpu::Buffer,
    /// Dynamic-offset stride of the per-part and per-chunk uniforms.
    part_stride: u64,
    /// The most points one chunk holds on this adapter.
    domain_room: u64,
}

/// One scene's half: its patch data, per-part draws and bind groups.
pub struct DisplaceScene {
    compute_group: wgpu::BindGroup,
    pub draw_group: wgpu::BindGroup,
    part_uniforms: wgpu::Buffer,
    /// (first triangle, triangles, material) of each part.
    pub parts: Vec<(u32, u32, usize)>,
    pub patches: u64,
    /// Per mesh vertex, a `WeldRecord`; also a vertex buffer, through which
    /// the feedback pass reads each corner's uv length ([`WELD_LOD_LAYOUT`]).
    pub weld: wgpu::Buffer,
    /// Per patch, its `PatchRecord`.
    patch_records: wgpu::Buffer,
    /// The mesh's distinct edges, which adaptive mode gives levels.
    canonical: Vec<CanonicalEdge>,
    /// The heights each distinct edge and patch can be displaced by, for adaptive mode's
    /// flatness rule.
    ranges: HeightRanges,
    /// Adaptive mode's half, made when a frame first asks for it (and again when its budget
    /// or wireframe kind changes).
    pub adaptive: Option<AdaptiveScene>,
}

impl DisplaceScene {
    /// Makes the adaptive half for `capacity` (which `Capacity::new` has checked against the
    /// adapter) unless it exists with it.
    pub fn ensure_adaptive(&mut self, gpu: &GpuContext, pass: &AdaptivePass, mesh: &GpuMesh, capacity: Capacity) {
        if self.adaptive.as_ref().is_some_and(|a| a.capacity == capacity) {
            return;
        }
        let buffers = MeshBuffers {
            vertices: &mesh.vertices,
            indices: &mesh.indices,
            weld: &self.weld,
            patches: &self.patch_records,
        };
        let parts = self.parts.iter().map(|&(first, n, _)| (first, n)).collect();
        let records = (buffers, self.canonical.as_slice(), &self.ranges);
        self.adaptive = Some(AdaptiveScene::new(gpu, pass, records, parts, capacity));
    }
}

/// The weld records as a vertex buffer of one attribute: the corner's log2 uv length.
pub const WELD_LOD_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<WeldRecord>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32,
        offset: std::mem::offset_of!(WeldRecord, corner_log2_uv) as u64,
        shader_location: 4,
    }],
};

impl DisplacePass {
    pub fn new(device: &wgpu::Device, compute_source: &str) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let compute_entries = [entry::uniform(0, c), entry::storage(1, c, false), entry::storage(2, c, false)];
        let compute_layout = pipeline::bind_group_layout(device, "tess pre-pass", &compute_entries);
        // Both modes' domain passes read these, and the visibility buffer's shading pass,
        // which evaluates each pixel's patch.
        let v = wgpu::ShaderStages::FRAGMENT | c;
        let read = |binding| entry::storage(binding, v, true);
        let draw_entries = [entry::uniform_dynamic(0, v), read(1), read(2), read(3), read(4), read(5)];
        let draw_layout = pipeline::bind_group_layout(device, "displaced draw", &draw_entries);
        let domain_entries = [entry::uniform_dynamic(8, c), entry::storage(9, c, false)];
        let domain_layout = pipeline::bind_group_layout(device, "domain pass", &domain_entries);
        let compute = Self::build_compute(device, &compute_layout, compute_source);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tess params"),
            size: std::mem::size_of::<TessParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let pattern = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tess pattern points"),
            size: u64::from(vertex_count(MAX_LEVEL)) * std::mem::size_of::<PatternPoint>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let indices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tess pattern indices"),
            size: (1..=MAX_LEVEL).map(|n| u64::from(group_patches(n) * triangle_count(n))).max().unwrap_or(0) * 6 * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::INDEX,
            mapped_at_creation: false,
        });
        let align = u64::from(device.limits().min_uniform_buffer_offset_alignment);
        let uniform = std::mem::size_of::<PartUniforms>().max(std::mem::size_of::<DomainChunk>()) as u64;
        let part_stride = uniform.div_ceil(align) * align;
        let compute_source = compute_source.to_string();
        let limits = device.limits();
        let max_bytes = DOMAIN_BYTES.min(limits.max_storage_buffer_binding_size).min(limits.max_buffer_size);
        let domain_room = max_bytes / std::mem::size_of::<DisplacedPoint>() as u64;
        Self {
            compute,
            compute_source,
            compute_layout,
            draw_layout,
            domain_layout,
            domain: std::cell::RefCell::new(None),
            params,
            pattern,
            indices,
            part_stride,
            domain_room,
        }
    }

    fn build_compute(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, source: &str) -> wgpu::ComputePipeline {
        let module = pipeline::shader_module(device, "tess_pattern.wgsl", source);
        pipeline::compute_pipeline(device, "tess pre-pass", layout, &module, "build_pattern")
    }

    /// The pre-pass made from `compute_source`, unless that is the source it runs already.
    /// Returns whether it was made anew.
    pub fn reload(&mut self, device: &wgpu::Device, compute_source: &str) -> bool {
        if self.compute_source == compute_source {
            return false;
        }
        self.compute = Self::build_compute(device, &self.compute_layout, compute_source);
        self.compute_source = compute_source.to_string();
        true
    }

    /// The pattern's points and indices, for tests that read back what the pre-pass built.
    pub fn pattern_buffers(&self) -> (&wgpu::Buffer, &wgpu::Buffer) {
        (&self.pattern, &self.indices)
    }

    /// Prepares a scene for displacement, or says why it cannot be (a mesh too large for this
    /// adapter's storage bindings).
    pub fn prepare(&self, gpu: &GpuContext, scene: &Scene, mesh: &GpuMesh) -> Result<DisplaceScene> {
        let patches = scene.mesh.triangle_count() as u64;
        check_bindings_fit(gpu, scene)?;
        let data = PatchData::new(&scene.mesh);
        let device = &gpu.device;
        let weld = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("weld"),
            contents: bytemuck::cast_slice(&data.weld),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX,
        });
        let patch_records = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("patch edges"),
            contents: bytemuck::cast_slice(&data.edges),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let parts: Vec<(u32, u32, usize)> = mesh
            .parts
            .iter()
            .map(|(range, material)| (range.start / 3, (range.end - range.start) / 3, *material))
            .collect();
        let part_uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("part uniforms"),
            size: self.part_stride * parts.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let compute_group = pipeline::bind_group(
            device,
            "tess pre-pass",
            &self.compute_layout,
            vec![self.params.as_entire_binding(), self.pattern.as_entire_binding(), self.indices.as_entire_binding()],
        );
        // Each part's uniforms are bound at its own offset (`part_stride` apart).
        let part = wgpu::BufferBinding {
            buffer: &part_uniforms,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<PartUniforms>() as u64),
        };
        let draw_resources = vec![
            wgpu::BindingResource::Buffer(part),
            self.pattern.as_entire_binding(),
            mesh.vertices.as_entire_binding(),
            mesh.indices.as_entire_binding(),
            weld.as_entire_binding(),
            patch_records.as_entire_binding(),
        ];
        let draw_group = pipeline::bind_group(device, "displaced draw", &self.draw_layout, draw_resources);
        let ranges = scene_height_ranges(scene, &data);
        let canonical = data.canonical;
        Ok(DisplaceScene {
            compute_group,
            draw_group,
            part_uniforms,
            parts,
            patches,
            weld,
            patch_records,
            canonical,
            ranges,
            adaptive: None,
        })
    }

    /// Records the pre-pass for `level`: the pattern's points and indices.
    pub fn record_prepass(
        &self,
        gpu: &GpuContext,
        pass: &mut wgpu::ComputePass<'_>,
        scene: &DisplaceScene,
        level: u32,
        line_list: bool,
        watertight: bool,
    ) {
        let params = TessParams {
            level,
            points: vertex_count(level),
            triangles: triangle_count(level),
            indices_per_triangle: if line_list { 6 } else { 3 },
            copies: group_patches(level),
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.write_part_uniforms(gpu, scene, watertight);
        pass.set_pipeline(&self.compute);
        pass.set_bind_group(0, &scene.compute_group, &[]);
        let threads = params.triangles.max(params.points);
        pass.dispatch_workgroups(threads.div_ceil(WORKGROUP), params.copies, 1);
    }

    /// A uniform frame's chunks at `level`, with their uniforms written through the queue and
    /// the domain buffers grown to hold the largest.
    pub fn prepare_chunks(&self, gpu: &GpuContext, scene: &DisplaceScene, level: u32) -> Vec<Chunk> {
        let chunks = plan_chunks(&scene.parts, level, self.domain_room);
        let point_bytes = chunks.iter().map(|c| u64::from(c.patches) * u64::from(c.points)).max().unwrap_or(1)
            * std::mem::size_of::<DisplacedPoint>() as u64;
        let chunk_bytes = chunks.len().max(1) as u64 * self.part_stride;
        let mut domain = self.domain.borrow_mut();
        let fits = domain.as_ref().is_some_and(|d| d.points.size() >= point_bytes && d.chunks.size() >= chunk_bytes);
        if !fits {
            let (p, c) = domain.as_ref().map_or((0, 0), |d| (d.points.size(), d.chunks.size()));
            *domain =
                Some(DomainBuffers::new(&gpu.device, &self.domain_layout, point_bytes.max(p), chunk_bytes.max(c)));
        }
        let buffers = domain.as_ref().expect("made above");
        for (i, c) in chunks.iter().enumerate() {
            let u = DomainChunk { first_patch: c.first_patch, patches: c.patches, points: c.points };
            gpu.queue.write_buffer(&buffers.chunks, i as u64 * self.part_stride, bytemuck::bytes_of(&u));
        }
        chunks
    }

    /// Records chunk `i` of the domain pass (`chunks[i]`, from [`prepare_chunks`]); the
    /// caller has set the pipeline and groups 0 and 1.
    ///
    /// [`prepare_chunks`]: Self::prepare_chunks
    pub fn record_domain(&self, pass: &mut wgpu::ComputePass<'_>, scene: &DisplaceScene, (i, chunk): (usize, Chunk)) {
        let domain = self.domain.borrow();
        let buffers = domain.as_ref().expect("prepare_chunks makes the domain buffers");
        pass.set_bind_group(2, &scene.draw_group, &[self.part_offset(chunk.part)]);
        pass.set_bind_group(3, &buffers.group, &[(i as u64 * self.part_stride) as u32]);
        // x: the chunk's patches; y: slices of their points.
        pass.dispatch_workgroups(chunk.patches.div_ceil(WORKGROUP), chunk.points.div_ceil(DOMAIN_SLICE), 1);
    }

    /// Each part's uniforms, which both modes' domain passes and the visibility buffer's
    /// shading pass read.
    pub fn write_part_uniforms(&self, gpu: &GpuContext, scene: &DisplaceScene, watertight: bool) {
        for (i, &(base_triangle, triangles, _)) in scene.parts.iter().enumerate() {
            let watertight = u32::from(watertight);
            let u = PartUniforms { base_triangle, triangles, watertight, shades_background: u32::from(i == 0) };
            gpu.queue.write_buffer(&scene.part_uniforms, i as u64 * self.part_stride, bytemuck::bytes_of(&u));
        }
    }

    /// The dynamic offset of part `i`'s uniforms in the draw's bind group.
    pub fn part_offset(&self, i: usize) -> u32 {
        (i as u64 * self.part_stride) as u32
    }

    /// Records chunk `chunk`'s draws from the domain pass's points, a group of patches a draw
    /// (materials are bound by the caller), and returns how many draws that took.
    pub fn record_chunk_draws(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        level: u32,
        line_list: bool,
        chunk: Chunk,
    ) -> u32 {
        let domain = self.domain.borrow();
        let buffers = domain.as_ref().expect("prepare_chunks makes the domain buffers");
        pass.set_vertex_buffer(0, buffers.points.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        let per_patch = triangle_count(level) * if line_list { 6 } else { 3 };
        let group = group_patches(level);
        let (mut first, mut draws) = (0, 0);
        while first < chunk.patches {
            let n = group.min(chunk.patches - first);
            pass.draw_indexed(0..n * per_patch, (first * chunk.points) as i32, 0..1);
            first += n;
            draws += 1;
        }
        draws
    }
}

/// Refuses a mesh whose vertex, index or patch data would not fit one storage binding of this
/// adapter, which the displaced vertex stage reads them through.
fn check_bindings_fit(gpu: &GpuContext, scene: &Scene) -> Result<()> {
    let limits = gpu.device.limits();
    let max_binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    let vertex_bytes = std::mem::size_of_val(scene.mesh.vertices.as_slice()) as u64;
    let patches = scene.mesh.triangle_count() as u64;
    let patch_bytes = patches * std::mem::size_of::<PatchRecord>() as u64;
    for (what, bytes) in [("vertex", vertex_bytes), ("index", patches * 12), ("patch", patch_bytes)] {
        if bytes > max_binding {
            bail!(
                "{}: the mesh's {what} data ({bytes} bytes) exceeds this adapter's storage binding limit ({max_binding} bytes); displacement is unavailable for it",
                scene.mesh.source.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_draw_group_stays_within_its_points_and_a_chunk_within_its_room() {
        for level in 1..=MAX_LEVEL {
            let g = group_patches(level);
            assert!(g * vertex_count(level) <= GROUP_POINTS, "level {level}");
            assert!((g + 1) * vertex_count(level) > GROUP_POINTS, "level {level}: a group could hold more");
        }
        let room = 1 << 21;
        let parts = [(0, 5120, 0), (5120, 7, 1), (5127, 200_000, 2)];
        for level in [1, 2, 17, 64] {
            let chunks = plan_chunks(&parts, level, room);
            let group = group_patches(level);
            for (part, &(_, patches, _)) in parts.iter().enumerate() {
                let mine: Vec<_> = chunks.iter().filter(|c| c.part == part).collect();
                // The part's patches in order, none twice, none left out.
                let mut next = 0;
                for c in &mine {
                    assert_eq!(c.first_patch, next);
                    assert_eq!(c.points, vertex_count(level));
                    assert!(u64::from(c.patches) * u64::from(c.points) <= room);
                    assert!(c.patches <= MAX_CHUNK_PATCHES);
                    next += c.patches;
                }
                assert_eq!(next, patches, "level {level}, part {part}");
                // Every chunk but a part's last is a whole number of draw groups.
                for c in &mine[..mine.len() - 1] {
                    assert_eq!(c.patches % group, 0);
                }
            }
        }
        // The sphere at level 64 in 2²¹ points: 8 chunks of 660 patches (33 groups of 20).
        let sphere = plan_chunks(&parts[..1], 64, room);
        assert_eq!(sphere.len(), 8);
        assert_eq!(sphere[0].patches, 660);
    }
}

//! The displacement detail in uniform mode: a compute pre-pass that builds the tessellation
//! pattern (points and indices), and an instanced draw that evaluates (patch, pattern point) in
//! the vertex stage (adaptive mode's passes and draws are `render::adaptive`'s; the per-scene
//! mesh data here serves both). Vertices are never stored: the thesis' sphere at level 64 makes 31 million triangles,
//! whose vertices would not fit a buffer binding, while one patch's pattern is 3169 points and
//! 6144 triangles at most.
//!
//! The draw is indexed by the pattern's index list, so a GPU's post-transform cache shades each
//! pattern point once per patch (the README's Displacement section has the measurement against
//! looking the index up in the vertex stage).

use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

use crate::gpu::GpuContext;
use crate::render::adaptive::{AdaptivePass, AdaptiveScene, Capacity, MeshBuffers};
use crate::render::mesh_gpu::GpuMesh;
use crate::render::pipeline::{self, entry};
use crate::scene::Scene;
use crate::tess::flatness::{HeightRanges, scene_height_ranges};
use crate::tess::patches::{CanonicalEdge, PatchRecord, WeldRecord};
use crate::tess::{MAX_LEVEL, PatchData, triangle_count, vertex_count};

const WORKGROUP: u32 = 64;

const SHADER: (&str, &str) = super::technique_shader!("displacement.wgsl");

pub const INFO: super::DetailInfo = super::DetailInfo {
    name: "displacement",
    aliases: &[],
    label: "Displacement",
    file: SHADER.0,
    source: SHADER.1,
    vertex: "vs_displace",
    adaptive_vertex: Some("vs_displace_adaptive"),
    fragment: "fs_displace",
    geometry: super::Geometry::Tessellated,
    needs_uvs: true,
    uses_height: true,
    marches_view_ray: false,
};

crate::gpu_struct! {
    /// The pre-pass's parameters: one patch's pattern at `level`.
    pub struct TessParams {
        pub level: u32,
        /// Points and triangles in one patch at `level`.
        pub points: u32,
        pub triangles: u32,
        /// 3 for triangles, 6 for the line-list wireframe (each triangle's three edges).
        pub indices_per_triangle: u32,
    }
}

crate::gpu_struct! {
    /// One mesh part's draw: its first triangle, and whether it displaces watertight.
    pub struct PartUniforms {
        pub base_triangle: u32,
        pub watertight: u32,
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

/// The long-lived half: pipelines, layouts and the pattern buffer (sized for level 64).
pub struct DisplacePass {
    compute: wgpu::ComputePipeline,
    /// The WGSL `compute` was made from.
    compute_source: String,
    compute_layout: wgpu::BindGroupLayout,
    pub draw_layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// One patch's points (`PatternPoint`), shared by every instance.
    pattern: wgpu::Buffer,
    /// The pattern's triangles (or, for the line-list wireframe, their edges) as point indices.
    indices: wgpu::Buffer,
    /// Dynamic-offset stride of the per-part uniforms.
    part_stride: u64,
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
        let v = wgpu::ShaderStages::VERTEX;
        let read = |binding| entry::storage(binding, v, true);
        let draw_entries = [entry::uniform_dynamic(0, v), read(1), read(2), read(3), read(4), read(5)];
        let draw_layout = pipeline::bind_group_layout(device, "displaced draw", &draw_entries);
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
            size: u64::from(triangle_count(MAX_LEVEL)) * 6 * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::INDEX,
            mapped_at_creation: false,
        });
        let align = u64::from(device.limits().min_uniform_buffer_offset_alignment);
        let part_stride = (std::mem::size_of::<PartUniforms>() as u64).div_ceil(align) * align;
        let compute_source = compute_source.to_string();
        Self { compute, compute_source, compute_layout, draw_layout, params, pattern, indices, part_stride }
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
        };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.write_part_uniforms(gpu, scene, watertight);
        pass.set_pipeline(&self.compute);
        pass.set_bind_group(0, &scene.compute_group, &[]);
        let threads = params.triangles.max(params.points);
        pass.dispatch_workgroups(threads.div_ceil(WORKGROUP), 1, 1);
    }

    /// Each part's uniforms, which both modes' draws read.
    pub fn write_part_uniforms(&self, gpu: &GpuContext, scene: &DisplaceScene, watertight: bool) {
        for (i, (base, _, _)) in scene.parts.iter().enumerate() {
            let u = PartUniforms { base_triangle: *base, watertight: u32::from(watertight) };
            gpu.queue.write_buffer(&scene.part_uniforms, i as u64 * self.part_stride, bytemuck::bytes_of(&u));
        }
    }

    /// The dynamic offset of part `i`'s uniforms in the draw's bind group.
    pub fn part_offset(&self, i: usize) -> u32 {
        (i as u64 * self.part_stride) as u32
    }

    /// Records the displaced draws of every part (materials are bound by `bind_material`) and
    /// returns how many draws that took.
    pub fn record_draws(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &DisplaceScene,
        level: u32,
        line_list: bool,
        mut bind_material: impl FnMut(&mut wgpu::RenderPass<'_>, usize),
    ) -> u32 {
        let vertices = triangle_count(level) * if line_list { 6 } else { 3 };
        for (i, (_, patches, material)) in scene.parts.iter().enumerate() {
            bind_material(pass, *material);
            pass.set_bind_group(2, &scene.draw_group, &[(i as u64 * self.part_stride) as u32]);
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..vertices, 0, 0..*patches);
        }
        scene.parts.len() as u32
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

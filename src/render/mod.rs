//! The one renderer behind the window, `tessera render`, the benchmark and the tests. It owns
//! the long-lived GPU state (layouts, pipelines for every technique, samplers, the tessellation
//! pre-pass, GPU timers); a [`GpuScene`] holds one scene's buffers and textures;
//! [`Renderer::render`] records one frame into any texture view of the configured format.

pub mod displace;
pub mod feedback;
pub mod frame;
pub mod gpu_interface;
pub mod height_atlas;
pub mod lighting;
pub mod load;
pub mod material_gpu;
pub mod mesh_gpu;
pub mod raw;
pub mod shaders;
pub mod targets;
pub mod uniforms;
pub mod vt_gpu;

use std::collections::HashMap;

use anyhow::Result;

use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::settings::{RenderSettings, Technique};
use crate::tess::triangle_count;
use displace::{DisplacePass, DisplaceScene, DrawKey};
pub use frame::{Frame, FrameExtras, PreparedFrame};
pub use load::{check_scene_fits, load_scene, upload_scene};
use material_gpu::GpuMaterial;
use mesh_gpu::GpuMesh;
pub use shaders::{Composition, MaterialVariant, ShaderSource};
pub use targets::{FrameTargets, HEADLESS_FORMAT, Offscreen};
use vt_gpu::{VirtualMaterial, VtConfig};

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const SURFACE_SHADER: &str = "surface.wgsl";
const DISPLACE_SHADER: &str = "displace.wgsl";
const PATTERN_SHADER: &str = "tess_pattern.wgsl";

#[derive(Clone, Debug)]
pub struct RendererConfig {
    /// The format of the views `render` draws into.
    pub color_format: wgpu::TextureFormat,
    /// MSAA samples wanted; the renderer takes the largest supported count up to this.
    pub msaa: u32,
    pub shaders: ShaderSource,
    /// Draw wireframes as line lists even where POLYGON_MODE_LINE exists (to test the fallback).
    pub force_line_list_wireframe: bool,
    /// Time the pre-pass and the draw with timestamp queries where the adapter has them.
    pub gpu_timers: bool,
    /// The virtual textures' feedback pass renders this many times smaller on each side.
    pub feedback_scale: u32,
    /// Anisotropic filtering of material maps, 1 (off) to 16: the direct path's sampler and
    /// the virtual texture's own probes both take it.
    pub anisotropy: u16,
    /// A known failure of the virtual textures' feedback, switched on by tests to show that
    /// the checks guarding against it fail; `None` in normal use.
    pub feedback_fault: Option<FeedbackFault>,
}

/// Ways the virtual textures' feedback has been wrong before, kept as switches so that the
/// tests that catch them can be shown to fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackFault {
    /// Displacement's vertex-stage height lookups request no pages of their own.
    NoVertexHeightRequests,
    /// Every material's requests name texture 0, so only the first material streams.
    TextureIdZeroed,
}

impl RendererConfig {
    pub fn new(color_format: wgpu::TextureFormat) -> Self {
        Self {
            color_format,
            msaa: 4,
            shaders: ShaderSource::default(),
            force_line_list_wireframe: false,
            gpu_timers: true,
            feedback_scale: 8,
            anisotropy: 8,
            feedback_fault: None,
        }
    }
}

/// How wireframes are drawn on this adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireframeMode {
    /// `PolygonMode::Line` on the triangle list.
    PolygonLine,
    /// A line list of every triangle edge, for adapters without POLYGON_MODE_LINE.
    LineList,
}

/// Which pipelines a scene draws with: its shaders' composition and, for direct textures,
/// whether their lookups take the LOD bias (`LOD_BIASED`, a pipeline constant of
/// material_direct.wgsl; the virtual texture's always do).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Variant {
    composition: Composition,
    lod_biased: bool,
}

impl Variant {
    /// The variants of `composition`: with and without the bias for direct textures.
    fn of(composition: Composition) -> impl Iterator<Item = Variant> {
        let biased: &[bool] = match composition.material {
            MaterialVariant::Direct => &[false, true],
            MaterialVariant::Virtual => &[false],
        };
        biased.iter().map(move |&lod_biased| Variant { composition, lod_biased })
    }

    /// The fragment stage's pipeline constants.
    fn constants(self) -> &'static [(&'static str, f64)] {
        if self.lod_biased { &[("LOD_BIASED", 1.0)] } else { &[] }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    technique: Technique,
    wireframe: bool,
    cull: bool,
}

/// What one frame drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Triangles submitted for rasterisation: for displacement, the triangles the tessellator
    /// generated (for a line-list wireframe: the triangles whose edges were drawn).
    pub triangles: u64,
    pub draw_calls: u32,
    /// The tessellation level used (0 when the technique has none); below the requested level
    /// when the triangle budget clamped it.
    pub tess_level: u32,
    pub tess_clamped: bool,
    /// Displacement was asked for but this mesh cannot have it (see `GpuScene::displace`), so
    /// the frame fell back to normal mapping.
    pub displacement_unavailable: bool,
}

/// GPU time of the parts of a frame, in milliseconds, from timestamp queries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuTimes {
    /// The tessellation pre-pass (compute).
    pub prepass_ms: Option<f64>,
    /// The main render pass.
    pub draw_ms: Option<f64>,
}

/// One scene's GPU resources.
pub struct GpuScene {
    pub mesh: GpuMesh,
    /// The materials as textures; empty when the scene reads them through virtual textures.
    pub materials: Vec<GpuMaterial>,
    /// The materials as virtual textures (with `--vt on`), in the same order.
    pub virtual_materials: Vec<VirtualMaterial>,
    /// The first feedback copy drawn for this scene (earlier ones were another scene's).
    feedback_since: u64,
    /// The displacement technique's per-scene data, or why this mesh cannot be displaced.
    pub displace: Result<DisplaceScene, String>,
}

impl GpuScene {
    pub fn texture_bytes(&self) -> u64 {
        self.materials.iter().map(|m| m.bytes).sum::<u64>()
            + self.virtual_materials.iter().map(|m| m.stats.gpu_bytes).sum::<u64>()
    }

    pub fn is_virtual(&self) -> bool {
        !self.virtual_materials.is_empty()
    }

    /// The pipelines this scene draws with under `settings`.
    fn variant(&self, settings: &RenderSettings) -> Variant {
        let material = if self.is_virtual() { MaterialVariant::Virtual } else { MaterialVariant::Direct };
        let composition = Composition { material, lighting: settings.lighting };
        Variant { composition, lod_biased: material == MaterialVariant::Direct && settings.lod_bias != 0.0 }
    }

    fn material_group(&self, m: usize) -> &wgpu::BindGroup {
        match self.virtual_materials.get(m) {
            Some(v) => &v.bind_group,
            None => &self.materials[m].bind_group,
        }
    }

    /// Whether every virtual texture has what its last feedback asked for.
    pub fn virtual_textures_settled(&self) -> bool {
        self.virtual_materials.iter().all(VirtualMaterial::settled)
    }
}

/// The fewest cache slots a material gets when a scene's budget is shared out.
pub const MIN_MATERIAL_SLOTS: u32 = 16;

/// Which pass a draw is recorded for.
#[derive(Clone, Copy)]
enum PassKind<'a> {
    Main,
    /// The virtual textures' feedback, with the displacement whose heights it also asks for.
    Feedback(Option<&'a DisplaceScene>),
}

/// Rasteriser state shared by every surface pipeline.
fn primitive_state(wireframe: bool, cull: bool, line_list: bool) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: if line_list { wgpu::PrimitiveTopology::LineList } else { wgpu::PrimitiveTopology::TriangleList },
        front_face: wgpu::FrontFace::Ccw,
        cull_mode: (cull && !line_list).then_some(wgpu::Face::Back),
        polygon_mode: if wireframe && !line_list { wgpu::PolygonMode::Line } else { wgpu::PolygonMode::Fill },
        ..Default::default()
    }
}

/// How a pipeline rasterises, for its label: fill or wireframe, culled or not.
fn primitive_label(p: &wgpu::PrimitiveState) -> String {
    let fill = match (p.topology, p.polygon_mode) {
        (wgpu::PrimitiveTopology::LineList, _) => "line list",
        (_, wgpu::PolygonMode::Line) => "wireframe",
        _ => "filled",
    };
    format!("{fill}, {}", if p.cull_mode.is_some() { "culled" } else { "unculled" })
}

fn depth_state() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

struct Pipelines {
    surface: HashMap<(Variant, PipelineKey), wgpu::RenderPipeline>,
    displace: HashMap<(Variant, DrawKey), wgpu::RenderPipeline>,
    /// The virtual textures' feedback pass, by (culling, displaced: whether it also asks for
    /// the vertex stage's height pages).
    feedback: HashMap<(bool, bool), wgpu::RenderPipeline>,
}

/// The pipeline layouts of one material variant.
struct Layouts {
    surface: wgpu::PipelineLayout,
    displace: wgpu::PipelineLayout,
}

impl Layouts {
    /// Both material variants' layouts: the frame's group, the material's (direct or virtual)
    /// and, for displacement, the draw's own.
    fn all(
        device: &wgpu::Device,
        frame: &wgpu::BindGroupLayout,
        (direct, virtual_): (&wgpu::BindGroupLayout, &wgpu::BindGroupLayout),
        displace: &wgpu::BindGroupLayout,
    ) -> HashMap<MaterialVariant, Layouts> {
        let layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        MaterialVariant::ALL
            .into_iter()
            .map(|v| {
                let material = match v {
                    MaterialVariant::Direct => direct,
                    MaterialVariant::Virtual => virtual_,
                };
                let surface = layout("surface", &[Some(frame), Some(material)]);
                let displace = layout("displacement", &[Some(frame), Some(material), Some(displace)]);
                (v, Layouts { surface, displace })
            })
            .collect()
    }
}

pub struct Renderer {
    pub color_format: wgpu::TextureFormat,
    pub samples: u32,
    pub wireframe_mode: WireframeMode,
    shaders: ShaderSource,
    shader_stamp: Option<std::time::SystemTime>,
    material_layout: wgpu::BindGroupLayout,
    virtual_layout: wgpu::BindGroupLayout,
    layouts: HashMap<MaterialVariant, Layouts>,
    frame: frame::FrameBindings,
    cache_sampler: wgpu::Sampler,
    pub feedback: feedback::FeedbackPass,
    anisotropy: u16,
    feedback_fault: Option<FeedbackFault>,
    pipelines: Pipelines,
    displace: DisplacePass,
    has_16bit_norm: bool,
    profiler: Option<wgpu_profiler::GpuProfiler>,
    /// The newest GPU times the profiler has delivered (they arrive a few frames late).
    pub gpu_times: GpuTimes,
}

impl Renderer {
    pub fn new(gpu: &GpuContext, config: RendererConfig) -> Result<Self> {
        let device = &gpu.device;
        let samples = gpu.supported_samples(config.color_format, DEPTH_FORMAT, config.msaa);
        let wireframe_mode = if gpu.has_feature(wgpu::Features::POLYGON_MODE_LINE) && !config.force_line_list_wireframe
        {
            WireframeMode::PolygonLine
        } else {
            WireframeMode::LineList
        };
        let frame = frame::FrameBindings::new(device, config.anisotropy);
        let material_layout = material_gpu::bind_group_layout(device);
        let virtual_layout = vt_gpu::bind_group_layout(device);
        let displace = DisplacePass::new(device, &config.shaders.load_validated(PATTERN_SHADER)?);
        let layouts = Layouts::all(device, &frame.layout, (&material_layout, &virtual_layout), &displace.draw_layout);
        let profiler = (config.gpu_timers && gpu.has_feature(wgpu::Features::TIMESTAMP_QUERY))
            .then(|| wgpu_profiler::GpuProfiler::new(device, wgpu_profiler::GpuProfilerSettings::default()).ok())
            .flatten();
        let mut renderer = Self {
            color_format: config.color_format,
            samples,
            wireframe_mode,
            shaders: config.shaders,
            shader_stamp: None,
            material_layout,
            virtual_layout,
            layouts,
            frame,
            cache_sampler: vt_gpu::cache_sampler(device),
            feedback: feedback::FeedbackPass::new(config.feedback_scale),
            anisotropy: config.anisotropy.clamp(1, 16),
            feedback_fault: config.feedback_fault,
            pipelines: Pipelines { surface: HashMap::new(), displace: HashMap::new(), feedback: HashMap::new() },
            displace,
            has_16bit_norm: gpu.has_feature(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM),
            profiler,
            gpu_times: GpuTimes::default(),
        };
        renderer.shader_stamp = renderer.shader_stamp_now();
        renderer.pipelines = renderer.build_pipelines(gpu)?;
        log::info!(
            "renderer: {:?}, {}× MSAA, wireframe by {:?}, GPU timers {}",
            renderer.color_format,
            samples,
            wireframe_mode,
            if renderer.profiler.is_some() { "on" } else { "off (no TIMESTAMP_QUERY)" }
        );
        Ok(renderer)
    }

    fn shader_stamp_now(&self) -> Option<std::time::SystemTime> {
        [SURFACE_SHADER, DISPLACE_SHADER, PATTERN_SHADER].iter().filter_map(|s| self.shaders.modified(s)).max()
    }

    fn module(&self, gpu: &GpuContext, name: &str, composition: Composition) -> Result<wgpu::ShaderModule> {
        let source = self.shaders.load_composed(name, composition)?;
        Ok(gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        }))
    }

    fn color_target(&self) -> wgpu::ColorTargetState {
        wgpu::ColorTargetState { format: self.color_format, blend: None, write_mask: wgpu::ColorWrites::ALL }
    }

    /// Every technique's pipelines, for every composition (and, for direct textures, with and
    /// without the LOD bias), compiled up front so that switching is instant (thesis 6.6). Each
    /// composition's shader modules are made once.
    fn build_pipelines(&self, gpu: &GpuContext) -> Result<Pipelines> {
        let mut p = Pipelines { surface: HashMap::new(), displace: HashMap::new(), feedback: HashMap::new() };
        for composition in Composition::all() {
            let surface_module = self.module(gpu, SURFACE_SHADER, composition)?;
            let displace_module = self.module(gpu, DISPLACE_SHADER, composition)?;
            for variant in Variant::of(composition) {
                self.add_technique_pipelines(gpu, variant, (&surface_module, &displace_module), &mut p);
            }
            // The feedback pass lights nothing: one set, built with the default lighting model.
            if composition == (Composition { material: MaterialVariant::Virtual, ..Default::default() }) {
                p.feedback = self.feedback_pipelines(gpu, &surface_module);
            }
        }
        Ok(p)
    }

    /// The mesh techniques' and the displacement's pipelines of one variant.
    fn add_technique_pipelines(
        &self,
        gpu: &GpuContext,
        variant: Variant,
        (surface_module, displace_module): (&wgpu::ShaderModule, &wgpu::ShaderModule),
        p: &mut Pipelines,
    ) {
        let layouts = &self.layouts[&variant.composition.material];
        let line_list_wireframe = self.wireframe_mode == WireframeMode::LineList;
        for technique in [Technique::BlinnPhong, Technique::NormalMap] {
            for wireframe in [false, true] {
                for cull in [true, false] {
                    let key = PipelineKey { technique, wireframe, cull };
                    let fragment = match key.technique {
                        Technique::NormalMap => "fs_normal_map",
                        _ => "fs_blinn_phong",
                    };
                    let pipeline = self.surface_pipeline(
                        &gpu.device,
                        &layouts.surface,
                        surface_module,
                        ("vs_main", &[Some(mesh_gpu::VERTEX_LAYOUT)]),
                        (fragment, variant.constants()),
                        primitive_state(wireframe, cull, wireframe && line_list_wireframe),
                        self.color_target(),
                        self.samples,
                    );
                    p.surface.insert((variant, key), pipeline);
                }
            }
        }
        for (key, pipeline) in displace::build_draw_pipelines(
            &gpu.device,
            &layouts.displace,
            displace_module,
            ("fs_displace", self.color_target(), variant.constants()),
            self.samples,
            line_list_wireframe,
        ) {
            p.displace.insert((variant, key), pipeline);
        }
    }

    /// The virtual textures' feedback pipelines, by (culling, displaced).
    fn feedback_pipelines(
        &self,
        gpu: &GpuContext,
        surface_module: &wgpu::ShaderModule,
    ) -> HashMap<(bool, bool), wgpu::RenderPipeline> {
        let layout = &self.layouts[&MaterialVariant::Virtual].surface;
        let target =
            wgpu::ColorTargetState { format: feedback::FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL };
        let mut out = HashMap::new();
        for cull in [true, false] {
            for displaced in [false, true] {
                let vertex: (&str, &[Option<wgpu::VertexBufferLayout>]) = if displaced {
                    ("vs_feedback_displaced", &[Some(mesh_gpu::VERTEX_LAYOUT), Some(displace::WELD_LOD_LAYOUT)])
                } else {
                    ("vs_feedback", &[Some(mesh_gpu::VERTEX_LAYOUT)])
                };
                let pipeline = self.surface_pipeline(
                    &gpu.device,
                    layout,
                    surface_module,
                    vertex,
                    ("fs_feedback", &[]),
                    primitive_state(false, cull, false),
                    target.clone(),
                    1,
                );
                out.insert((cull, displaced), pipeline);
            }
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn surface_pipeline(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        (vertex, buffers): (&str, &[Option<wgpu::VertexBufferLayout>]),
        (fragment, constants): (&str, &[(&str, f64)]),
        primitive: wgpu::PrimitiveState,
        target: wgpu::ColorTargetState,
        samples: u32,
    ) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("{fragment} {}", primitive_label(&primitive))),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(vertex),
                compilation_options: Default::default(),
                buffers,
            },
            primitive,
            depth_stencil: Some(depth_state()),
            multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(fragment),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                targets: &[Some(target)],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Rebuilds the pipelines if the shader files changed on disk (with `--shader-dir`). A
    /// broken edit is logged and the old pipelines stay. Returns whether anything reloaded.
    pub fn reload_shaders_if_changed(&mut self, gpu: &GpuContext) -> bool {
        let stamp = self.shader_stamp_now();
        if stamp.is_none() || stamp == self.shader_stamp {
            return false;
        }
        self.shader_stamp = stamp;
        let pattern = self.shaders.load_validated(PATTERN_SHADER);
        match (self.build_pipelines(gpu), pattern) {
            (Ok(p), Ok(pattern)) => {
                self.pipelines = p;
                self.displace.reload(&gpu.device, &pattern);
                log::info!("shaders reloaded");
                true
            }
            (Err(e), _) | (_, Err(e)) => {
                log::error!("shader reload failed, keeping the previous shaders: {e:#}");
                false
            }
        }
    }

    /// The mesh buffers and the displacement data, which both ways of uploading share.
    fn upload_geometry(&self, gpu: &GpuContext, scene: &Scene) -> (GpuMesh, Result<DisplaceScene, String>) {
        let mesh = GpuMesh::new(
            &gpu.device,
            &scene.mesh,
            &scene.part_materials,
            self.wireframe_mode == WireframeMode::LineList,
        );
        let displace = self.displace.prepare(gpu, scene, &mesh).map_err(|e| {
            log::warn!("{e:#}");
            format!("{e:#}")
        });
        (mesh, displace)
    }

    pub fn upload_scene(&self, gpu: &GpuContext, scene: &Scene) -> GpuScene {
        let (mesh, displace) = self.upload_geometry(gpu, scene);
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial::new(&gpu.device, &gpu.queue, &self.material_layout, m, self.has_16bit_norm))
            .collect();
        GpuScene { mesh, materials, virtual_materials: Vec::new(), displace, feedback_since: 0 }
    }

    /// [`upload_scene`](Self::upload_scene) with every material read through a virtual
    /// texture: from its own page source (a page file or the procedural rock) or paged from its
    /// decoded maps. `config.slots` is the scene's budget, shared out among its materials (each
    /// gets at least [`MIN_MATERIAL_SLOTS`]), so GPU memory stays fixed however many an OBJ
    /// brings.
    pub fn upload_scene_virtual(&self, gpu: &GpuContext, scene: &Scene, config: VtConfig) -> Result<GpuScene> {
        let n = scene.materials.len().max(1) as u32;
        let config = VtConfig { slots: (config.slots / n).max(MIN_MATERIAL_SLOTS.min(config.slots)), ..config };
        if n > 1 {
            log::info!("virtual textures: {n} materials, {} cache slots each", config.slots);
        }
        let virtual_materials = scene
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let source: std::sync::Arc<dyn crate::vt::source::PageSource> = match &m.source {
                    Some(s) => s.clone(),
                    None => std::sync::Arc::new(crate::vt::source::MemorySource::new(
                        &m.name,
                        m.maps(),
                        crate::vt::layout::Wrap::Repeat,
                    )?),
                };
                VirtualMaterial::new(
                    &gpu.device,
                    &gpu.queue,
                    &self.virtual_layout,
                    &self.cache_sampler,
                    source,
                    config,
                    (i as u32, self.anisotropy),
                    self.has_16bit_norm,
                )
                .map(|mut vm| {
                    if self.feedback_fault == Some(FeedbackFault::TextureIdZeroed) {
                        vm.set_feedback_id(&gpu.queue, 0);
                    }
                    vm
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let (mesh, displace) = self.upload_geometry(gpu, scene);
        let feedback_since = self.feedback.next_copy();
        Ok(GpuScene { mesh, materials: Vec::new(), virtual_materials, displace, feedback_since })
    }

    /// The benchmark's raw-triangle yardstick, for this renderer's format and MSAA.
    pub fn raw_pass(&self, gpu: &GpuContext) -> Result<raw::RawPass> {
        Ok(raw::RawPass::new(&gpu.device, &self.shaders.load_validated("raw.wgsl")?, self.color_format, self.samples))
    }

    /// The compute pass that builds the pattern, for tests that inspect what it wrote.
    pub fn displace_pass(&self) -> &DisplacePass {
        &self.displace
    }

    fn draw_scene(&self, pass: &mut wgpu::RenderPass<'_>, prepared: &frame::PreparedFrame, stats: &mut FrameStats) {
        let Frame { scene, settings, .. } = prepared.frame;
        let line_list = prepared.line_list();
        match prepared.displaced() {
            Some(d) => {
                let key = DrawKey { wireframe: settings.wireframe, cull: settings.cull_back_faces };
                pass.set_pipeline(&self.pipelines.displace[&(scene.variant(settings), key)]);
                stats.draw_calls = self.displace.record_draws(pass, d, prepared.tess_level, line_list, |pass, m| {
                    pass.set_bind_group(1, scene.material_group(m), &[]);
                });
                let per_patch = u64::from(triangle_count(prepared.tess_level));
                stats.triangles = d.parts.iter().map(|p| u64::from(p.1) * per_patch).sum();
            }
            None => self.draw_mesh(pass, scene, settings, line_list, PassKind::Main, stats),
        }
    }

    fn draw_mesh(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &GpuScene,
        settings: &RenderSettings,
        line_list: bool,
        kind: PassKind,
        stats: &mut FrameStats,
    ) {
        // Displacement that this mesh cannot have falls back to normal mapping.
        let technique =
            if settings.technique == Technique::Displacement { Technique::NormalMap } else { settings.technique };
        let key = PipelineKey { technique, wireframe: settings.wireframe, cull: settings.cull_back_faces };
        pass.set_pipeline(match kind {
            PassKind::Main => &self.pipelines.surface[&(scene.variant(settings), key)],
            PassKind::Feedback(d) => &self.pipelines.feedback[&(settings.cull_back_faces, d.is_some())],
        });
        pass.set_vertex_buffer(0, scene.mesh.vertices.slice(..));
        if let PassKind::Feedback(Some(d)) = kind {
            pass.set_vertex_buffer(1, d.weld.slice(..));
        }
        match (&scene.mesh.line_indices, line_list) {
            (Some((lines, ranges)), true) => {
                pass.set_index_buffer(lines.slice(..), wgpu::IndexFormat::Uint32);
                for ((tri_range, material), range) in scene.mesh.parts.iter().zip(ranges) {
                    pass.set_bind_group(1, scene.material_group(*material), &[]);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(tri_range.end - tri_range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
            _ => {
                pass.set_index_buffer(scene.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                for (range, material) in &scene.mesh.parts {
                    pass.set_bind_group(1, scene.material_group(*material), &[]);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(range.end - range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
        }
    }
}

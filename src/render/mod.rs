//! The one renderer behind the window, `tessera render`, the benchmark and the tests. It owns
//! the long-lived GPU state (layouts, pipelines for every technique, samplers, the tessellation
//! pre-pass, GPU timers); a [`GpuScene`] holds one scene's buffers and textures;
//! [`Renderer::render`] records one frame into any texture view of the configured format.

pub mod adaptive;
pub mod compare;
pub mod displaced_points;
pub mod feedback;
pub mod frame;
pub mod general_pattern;
pub mod gpu_interface;
pub mod height_atlas;
pub mod lighting;
pub mod load;
pub mod material_gpu;
pub mod materials;
pub mod mesh_gpu;
pub mod pipeline;
pub mod pipeline_set;
pub mod raw;
pub mod shaders;
pub mod targets;
pub mod techniques;
pub mod uniforms;
pub mod visibility;
pub mod vt_gpu;

use std::collections::HashMap;

use anyhow::Result;

use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::settings::{RenderSettings, SurfaceDetail};
pub use frame::{Frame, FrameExtras, PreparedFrame};
pub use load::{check_scene_fits, load_scene, upload_scene};
use material_gpu::GpuMaterial;
pub use materials::MIN_MATERIAL_SLOTS;
use materials::MaterialUploader;
use mesh_gpu::GpuMesh;
use pipeline_set::{DomainMode, Layouts, PipelineBuild, PipelineSet, RasterKey, Variant};
pub use shaders::{Composition, MaterialVariant, ShaderSource};
pub use targets::{FrameTargets, HEADLESS_FORMAT, Offscreen};
use techniques::displacement::{DisplacePass, DisplaceScene};
use vt_gpu::{VirtualMaterial, VtConfig};

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const PATTERN_SHADER: &str = "tess_pattern.wgsl";
const COMPARE_SHADER: &str = "compare.wgsl";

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
    /// Where the virtual textures' page requests come from: the main pass, where the adapter
    /// can write storage from fragments and force early depth tests, else a separate pass.
    pub feedback: feedback::FeedbackSource,
    /// The separate feedback pass renders this many times smaller on each side.
    pub feedback_scale: u32,
    /// Anisotropic filtering of material maps, 1 (off) to 16: the direct path's sampler and
    /// the virtual texture's own probes both take it.
    pub anisotropy: u16,
    /// A known failure of the virtual textures' feedback, switched on by tests to show that
    /// the checks guarding against it fail; `None` in normal use.
    pub feedback_fault: Option<FeedbackFault>,
    /// The most displaced points one window of adaptive mode's domain pass binds (a multiple
    /// of 4); `None`: as many as one storage binding holds. Tests make it small, so that a
    /// frame's points span several windows.
    pub adaptive_window_points: Option<u64>,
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
            feedback: feedback::FeedbackSource::MainPass,
            feedback_scale: 8,
            anisotropy: 8,
            feedback_fault: None,
            adaptive_window_points: None,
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
    /// Adaptive tessellation was asked for but this adapter cannot hold its triangle budget,
    /// so the frame drew uniform levels.
    pub adaptive_unavailable: bool,
    /// The frame tessellated adaptively (`TessMode::Adaptive` on a displaced mesh).
    pub tess_adaptive: bool,
    /// Adaptive tessellation's counters: this frame's where the frame waited for the GPU
    /// (headless), otherwise the newest that have come back.
    pub adaptive: Option<adaptive::AdaptiveStats>,
    /// Displacement was shaded through the visibility buffer (`settings::Shading`).
    pub visibility: bool,
    /// The visibility buffer was asked for (or chosen by `Auto`) but the frame was shaded
    /// forward, for this reason.
    pub visibility_fallback: Option<visibility::Fallback>,
}

/// GPU time of the parts of a frame, in milliseconds, from timestamp queries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuTimes {
    /// Uniform mode's tessellation pre-pass (compute).
    pub prepass_ms: Option<f64>,
    /// Uniform mode's domain passes (compute), summed over the frame's chunks.
    pub domain_ms: Option<f64>,
    /// Adaptive mode's level pass (edge levels, culling, the budget) and pattern pass (the
    /// patches tessellated into the emitted lists).
    pub levels_ms: Option<f64>,
    pub patterns_ms: Option<f64>,
    /// The main render pass (summed over uniform mode's chunks); with the visibility buffer,
    /// its draw.
    pub draw_ms: Option<f64>,
    /// The visibility buffer's shading pass.
    pub shade_ms: Option<f64>,
    /// The separate feedback pass (where the virtual textures' page requests come from it).
    pub feedback_ms: Option<f64>,
}

impl GpuTimes {
    /// The frame's GPU time: every pass timed, summed; `None` when none was.
    pub fn total_ms(&self) -> Option<f64> {
        let parts = [
            self.prepass_ms,
            self.domain_ms,
            self.levels_ms,
            self.patterns_ms,
            self.draw_ms,
            self.shade_ms,
            self.feedback_ms,
        ];
        parts.iter().flatten().copied().reduce(|a, b| a + b)
    }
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
    /// Per material, in order: its name and whether it has a height map.
    pub material_heights: Vec<(String, bool)>,
}

impl GpuScene {
    pub fn texture_bytes(&self) -> u64 {
        self.materials.iter().map(|m| m.bytes).sum::<u64>()
            + self.virtual_materials.iter().map(|m| m.stats().gpu_bytes).sum::<u64>()
    }

    pub fn is_virtual(&self) -> bool {
        !self.virtual_materials.is_empty()
    }

    /// What the log and the panel say when `detail` cannot be drawn as asked on some material
    /// (`techniques::fallback_note`).
    pub fn fallback_note(&self, detail: SurfaceDetail) -> Option<String> {
        techniques::fallback_note(detail, self.material_heights.iter().map(|(n, h)| (n.as_str(), *h)))
    }

    /// The pipelines this scene draws with under `settings`.
    fn variant(&self, settings: &RenderSettings) -> Variant {
        let material = if self.is_virtual() { MaterialVariant::Virtual } else { MaterialVariant::Direct };
        let composition = Composition { material, lighting: settings.lighting };
        let specialised = match material {
            MaterialVariant::Direct => settings.lod_bias != 0.0,
            MaterialVariant::Virtual => settings.vt_debug != crate::settings::VtDebug::Off,
        };
        Variant { composition, specialised }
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

/// Which pass a draw is recorded for.
#[derive(Clone, Copy)]
enum PassKind<'a> {
    Main,
    /// The virtual textures' feedback, with the displacement whose heights it also asks for.
    Feedback(Option<&'a DisplaceScene>, pipeline_set::FeedbackHeights),
}

/// Each material's name and whether it has a height map, for `GpuScene::material_heights`.
fn material_heights(scene: &Scene) -> Vec<(String, bool)> {
    scene.materials.iter().map(|m| (m.name.clone(), m.has_height)).collect()
}

/// What the pipeline set is built for, from the renderer's parts.
fn pipeline_build<'a>(
    gpu: &'a GpuContext,
    shaders: &'a ShaderSource,
    layouts: &'a HashMap<MaterialVariant, Layouts>,
    targets: PipelineTargets,
) -> PipelineBuild<'a> {
    PipelineBuild {
        device: &gpu.device,
        shaders,
        layouts,
        color_format: targets.color_format,
        samples: targets.samples,
        line_list_wireframe: targets.wireframe_mode == WireframeMode::LineList,
        anisotropy: targets.anisotropy,
        separate_feedback: targets.feedback == feedback::FeedbackSource::SeparatePass,
    }
}

/// The renderer's choices its pipelines are built for.
#[derive(Clone, Copy)]
struct PipelineTargets {
    color_format: wgpu::TextureFormat,
    samples: u32,
    wireframe_mode: WireframeMode,
    anisotropy: u16,
    feedback: feedback::FeedbackSource,
}

pub struct Renderer {
    pub color_format: wgpu::TextureFormat,
    pub samples: u32,
    pub wireframe_mode: WireframeMode,
    /// The most anisotropic taps of every lookup (1: trilinear only).
    anisotropy: u16,
    shaders: ShaderSource,
    shader_stamp: Option<std::time::SystemTime>,
    materials: MaterialUploader,
    layouts: HashMap<MaterialVariant, Layouts>,
    frame: frame::FrameBindings,
    pub feedback: feedback::FeedbackPass,
    feedback_fault: Option<FeedbackFault>,
    pipelines: PipelineSet,
    displace: DisplacePass,
    adaptive: adaptive::AdaptivePass,
    compare: compare::ComparePass,
    visibility: visibility::VisibilityPass,
    /// Adaptive mode was refused for a budget this adapter cannot hold (logged once).
    adaptive_refused: std::cell::Cell<bool>,
    /// The newest adaptive counters, for frames whose own have not come back yet.
    last_adaptive: std::cell::Cell<Option<adaptive::AdaptiveStats>>,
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
        let feedback_source = config.feedback.on(gpu);
        let frame = frame::FrameBindings::new(device, config.anisotropy, feedback_source);
        let materials = MaterialUploader::new(gpu, config.anisotropy, config.feedback_fault);
        let displace = DisplacePass::new(device, &config.shaders.load_validated(PATTERN_SHADER)?);
        let adaptive_source = config.shaders.load_validated(adaptive::ADAPTIVE_SHADER)?;
        let adaptive =
            adaptive::AdaptivePass::new(device, &frame.layout, &adaptive_source, config.adaptive_window_points);
        let compare =
            compare::ComparePass::new(device, &config.shaders.load_validated(COMPARE_SHADER)?, config.color_format);
        let visibility = visibility::VisibilityPass::new(gpu, samples);
        let layouts = Layouts::all(
            device,
            &frame.layout,
            (&materials.direct_layout, &materials.virtual_layout),
            [&displace.draw_layout, &displace.domain_layout, &adaptive.domain_layout, &visibility.layout],
        );
        let profiler = (config.gpu_timers && gpu.has_feature(wgpu::Features::TIMESTAMP_QUERY))
            .then(|| wgpu_profiler::GpuProfiler::new(device, wgpu_profiler::GpuProfilerSettings::default()).ok())
            .flatten();
        let targets = PipelineTargets {
            color_format: config.color_format,
            samples,
            wireframe_mode,
            anisotropy: config.anisotropy,
            feedback: feedback_source,
        };
        let shaders =
            config.shaders.clone().with_main_pass_requests(feedback_source == feedback::FeedbackSource::MainPass);
        let pipelines = PipelineSet::build(&pipeline_build(gpu, &shaders, &layouts, targets))?;
        let mut renderer = Self {
            anisotropy: config.anisotropy,
            color_format: config.color_format,
            samples,
            wireframe_mode,
            shaders,
            shader_stamp: None,
            materials,
            layouts,
            frame,
            feedback: feedback::FeedbackPass::new(config.feedback_scale),
            feedback_fault: config.feedback_fault,
            pipelines,
            displace,
            adaptive,
            compare,
            visibility,
            adaptive_refused: std::cell::Cell::new(false),
            last_adaptive: std::cell::Cell::new(None),
            profiler,
            gpu_times: GpuTimes::default(),
        };
        renderer.shader_stamp = renderer.shader_stamp_now();
        log::info!(
            "renderer: {:?}, {}× MSAA, wireframe by {:?}, GPU timers {}, page requests from {}",
            renderer.color_format,
            samples,
            wireframe_mode,
            if renderer.profiler.is_some() { "on" } else { "off (no TIMESTAMP_QUERY)" },
            match feedback_source {
                feedback::FeedbackSource::MainPass => "the main pass",
                feedback::FeedbackSource::SeparatePass => "a separate pass",
            }
        );
        Ok(renderer)
    }

    fn pipeline_targets(&self) -> PipelineTargets {
        let (color_format, samples, wireframe_mode) = (self.color_format, self.samples, self.wireframe_mode);
        let feedback = match self.frame.requests {
            Some(_) => feedback::FeedbackSource::MainPass,
            None => feedback::FeedbackSource::SeparatePass,
        };
        PipelineTargets { color_format, samples, wireframe_mode, anisotropy: self.anisotropy, feedback }
    }

    fn shader_stamp_now(&self) -> Option<std::time::SystemTime> {
        PipelineSet::entry_files()
            .chain([PATTERN_SHADER, adaptive::ADAPTIVE_SHADER])
            .filter_map(|s| self.shaders.modified(s))
            .max()
    }

    /// Makes the shader modules of `variant`'s composition if no frame has drawn with it yet,
    /// and builds the pipelines a frame of `settings` draws with (adaptive tessellation's
    /// domain pass with `adaptive`, the visibility buffer's passes with `visible`) where none
    /// has.
    fn ensure_pipelines(
        &mut self,
        gpu: &GpuContext,
        variant: Variant,
        settings: &RenderSettings,
        (adaptive, visible): (bool, bool),
    ) {
        let build = pipeline_build(gpu, &self.shaders, &self.layouts, self.pipeline_targets());
        self.pipelines.ensure(&build, variant.composition);
        let keys = PipelineSet::frame_keys(variant, settings.detail, RasterKey::of(settings));
        let mode = if adaptive { DomainMode::Adaptive } else { DomainMode::Uniform };
        self.pipelines.ensure_pipelines(&build, keys, &[mode]);
        if visible {
            self.pipelines.ensure_visibility(&build, variant, settings.detail, settings.cull_back_faces);
        }
    }

    /// Builds every pipeline of the default lighting model with either material module, which
    /// frames otherwise build as they first draw with them: for a test that they all build.
    pub fn build_every_default_pipeline(&mut self, gpu: &GpuContext) {
        let build = pipeline_build(gpu, &self.shaders, &self.layouts, self.pipeline_targets());
        for material in MaterialVariant::ALL {
            let composition = Composition { material, ..Default::default() };
            let modes = [DomainMode::Uniform, DomainMode::Adaptive];
            self.pipelines.ensure_pipelines(&build, PipelineSet::every_key(composition), &modes);
            for (variant, detail, raster) in PipelineSet::every_key(composition) {
                if techniques::info(detail).geometry == techniques::Geometry::Tessellated && !raster.wireframe {
                    self.pipelines.ensure_visibility(&build, variant, detail, raster.cull);
                }
            }
        }
    }

    /// Rebuilds the pipelines if the shader files changed on disk (with `--shader-dir`): those
    /// whose composed source changed (see [`PipelineSet::rebuild`]). A broken edit is logged
    /// and the old pipelines stay. Returns whether the shaders on disk are now the ones in
    /// effect.
    pub fn reload_shaders_if_changed(&mut self, gpu: &GpuContext) -> bool {
        let stamp = self.shader_stamp_now();
        if stamp.is_none() || stamp == self.shader_stamp {
            return false;
        }
        self.shader_stamp = stamp;
        let pattern = self.shaders.load_validated(PATTERN_SHADER);
        let adaptive = self.shaders.load_validated(adaptive::ADAPTIVE_SHADER);
        let compare = self.shaders.load_validated(COMPARE_SHADER);
        let build = pipeline_build(gpu, &self.shaders, &self.layouts, self.pipeline_targets());
        match (PipelineSet::rebuild(&build, Some(&self.pipelines)), pattern, adaptive, compare) {
            (Ok((p, made)), Ok(pattern), Ok(adaptive), Ok(compare)) => {
                self.pipelines = p;
                self.compare = compare::ComparePass::new(&gpu.device, &compare, self.color_format);
                let pre_pass = if self.displace.reload(&gpu.device, &pattern) { " and the pre-pass" } else { "" };
                let passes = if self.adaptive.reload(&adaptive) { " and the adaptive passes" } else { "" };
                log::info!("shaders reloaded: {made} shader modules made anew{pre_pass}{passes}");
                true
            }
            (Err(e), ..) | (_, Err(e), ..) | (_, _, Err(e), _) | (.., Err(e)) => {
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
        let materials = self.materials.direct(gpu, scene);
        let material_heights = material_heights(scene);
        GpuScene { mesh, materials, virtual_materials: Vec::new(), displace, feedback_since: 0, material_heights }
    }

    /// [`upload_scene`](Self::upload_scene) with every material read through a virtual
    /// texture (see [`MaterialUploader::virtual_`]).
    pub fn upload_scene_virtual(&self, gpu: &GpuContext, scene: &Scene, config: VtConfig) -> Result<GpuScene> {
        let virtual_materials = self.materials.virtual_(gpu, scene, config)?;
        let (mesh, displace) = self.upload_geometry(gpu, scene);
        let feedback_since = self.feedback.next_copy();
        let material_heights = material_heights(scene);
        Ok(GpuScene { mesh, materials: Vec::new(), virtual_materials, displace, feedback_since, material_heights })
    }

    /// The benchmark's raw-triangle yardstick, for this renderer's format and MSAA.
    pub fn raw_pass(&self, gpu: &GpuContext) -> Result<raw::RawPass> {
        Ok(raw::RawPass::new(&gpu.device, &self.shaders.load_validated("raw.wgsl")?, self.color_format, self.samples))
    }

    /// OpenGL's general tessellator on the GPU, for tools and tests.
    pub fn general_pattern_pass(&self, gpu: &GpuContext) -> Result<general_pattern::GeneralPatternPass> {
        let source = self.shaders.load_validated("tess_general.wgsl")?;
        Ok(general_pattern::GeneralPatternPass::new(&gpu.device, &source))
    }

    /// The compute pass that builds the pattern, for tests that inspect what it wrote.
    pub fn displace_pass(&self) -> &DisplacePass {
        &self.displace
    }

    fn draw_scene(&self, pass: &mut wgpu::RenderPass<'_>, prepared: &frame::PreparedFrame, stats: &mut FrameStats) {
        let Frame { scene, settings, .. } = prepared.frame;
        let line_list = prepared.line_list();
        match prepared.displaced() {
            Some(d)
                if prepared.adaptive
                    && let Some(a) = &d.adaptive =>
            {
                pass.set_pipeline(self.displaced_pipeline(prepared));
                a.record_draws(pass, |pass, i| pass.set_bind_group(1, scene.material_group(d.parts[i].2), &[]));
                stats.draw_calls = d.parts.len() as u32;
            }
            // Uniform mode draws in chunks, each after its domain pass (`record_uniform`); a
            // mesh without patches has none.
            Some(_) => {}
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
        // A tessellated technique that this mesh cannot have falls back to a mesh technique, and
        // a height technique on a material without height to normal mapping.
        let detail = techniques::mesh_stand_in(settings.detail);
        let mut bound = None;
        let mut bind = |pass: &mut wgpu::RenderPass<'_>, material: usize| {
            let detail = techniques::for_material(detail, scene.material_heights.get(material).is_none_or(|m| m.1));
            if bound != Some(detail) {
                bound = Some(detail);
                pass.set_pipeline(match kind {
                    PassKind::Main => {
                        self.pipelines.technique(scene.variant(settings), detail, RasterKey::of(settings))
                    }
                    PassKind::Feedback(_, heights) => self.pipelines.feedback(settings.cull_back_faces, heights),
                });
            }
            pass.set_bind_group(1, scene.material_group(material), &[]);
        };
        pass.set_vertex_buffer(0, scene.mesh.vertices.slice(..));
        if let PassKind::Feedback(Some(d), _) = kind {
            pass.set_vertex_buffer(1, d.weld.slice(..));
        }
        match (&scene.mesh.line_indices, line_list) {
            (Some((lines, ranges)), true) => {
                pass.set_index_buffer(lines.slice(..), wgpu::IndexFormat::Uint32);
                for ((tri_range, material), range) in scene.mesh.parts.iter().zip(ranges) {
                    bind(pass, *material);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(tri_range.end - tri_range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
            _ => {
                pass.set_index_buffer(scene.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                for (range, material) in &scene.mesh.parts {
                    bind(pass, *material);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(range.end - range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
        }
    }
}

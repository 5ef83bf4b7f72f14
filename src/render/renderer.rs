//! The long-lived renderer: the bind-group layouts, the samplers, the pipeline set, the
//! tessellation passes and the GPU timers, made once and kept across scenes and frames. A
//! scene's GPU data ([`GpuScene`]) and each frame's (`record::frame`) live apart from it.

use std::collections::HashMap;

use anyhow::Result;

use super::base::formats::DEPTH_FORMAT;
use super::base::mesh_gpu::GpuMesh;
use super::materials::feedback::{self, FeedbackFault};
use super::materials::upload::MaterialUploader;
use super::materials::virtual_texture::VtConfig;
use super::pipelines::pipeline_set::{
    DomainMode, Layouts, PipelineBuild, PipelineSet, RasterKey, Variant, WireframeMode,
};
use super::pipelines::shaders::{Composition, MaterialVariant, ShaderSource};
use super::pipelines::techniques;
use super::record::bindings::FrameBindings;
use super::record::compare::{self, Split};
use super::record::frame::FrameExtras;
use super::record::gpu_scene::{GpuScene, material_heights};
use super::record::raw;
use super::record::stats::{FrameStats, GpuTimes};
use super::record::targets::FrameTargets;
use super::record::upscale::{ScaledTarget, UPSCALE_SHADER, UpscalePass};
use super::tess::adaptive;
use super::tess::displacement::{DisplacePass, DisplaceScene};
use super::tess::general_pattern;
use super::tess::visibility;
use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::scene::camera::Camera;
use crate::settings::RenderSettings;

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
    pub(in crate::render) frame: FrameBindings,
    pub feedback: feedback::FeedbackPass,
    pub(in crate::render) feedback_fault: Option<FeedbackFault>,
    pub(in crate::render) pipelines: PipelineSet,
    pub(in crate::render) displace: DisplacePass,
    pub(in crate::render) adaptive: adaptive::AdaptivePass,
    compare: compare::ComparePass,
    pub(in crate::render) visibility: visibility::VisibilityPass,
    upscale: UpscalePass,
    /// Adaptive mode was refused for a budget this adapter cannot hold (logged once).
    pub(in crate::render) adaptive_refused: std::cell::Cell<bool>,
    /// The newest adaptive counters, for frames whose own have not come back yet.
    pub(in crate::render) last_adaptive: std::cell::Cell<Option<adaptive::AdaptiveStats>>,
    pub(in crate::render) profiler: Option<wgpu_profiler::GpuProfiler>,
    /// The newest GPU times the profiler has delivered (they arrive a few frames late).
    pub gpu_times: GpuTimes,
    /// What this adapter lacks and the renderer does instead, in words, for the panel (the
    /// log says each once, when the renderer is made).
    pub workarounds: Vec<String>,
}

/// The workarounds of [`Renderer::workarounds`] that the adapter's features and formats call for.
fn workarounds(
    config: &RendererConfig,
    samples: u32,
    wireframe: WireframeMode,
    feedback: feedback::FeedbackSource,
    timed: bool,
) -> Vec<String> {
    let mut out = Vec::new();
    if config.gpu_timers && !timed {
        out.push("no timestamp queries: GPU times are not measured".to_string());
    }
    if samples < config.msaa {
        out.push(format!("{}× MSAA is not supported on {:?}: {samples}×", config.msaa, config.color_format));
    }
    if wireframe == WireframeMode::LineList && !config.force_line_list_wireframe {
        out.push("no line polygon mode: the wireframe is drawn as a line list".to_string());
    }
    if feedback != config.feedback {
        out.push("no storage writes from fragment shaders: page requests come from a separate pass".to_string());
    }
    out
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
        let frame = FrameBindings::new(device, config.anisotropy, feedback_source);
        let materials = MaterialUploader::new(gpu, config.anisotropy, config.feedback_fault);
        let displace = DisplacePass::new(device, &config.shaders.load_validated(PATTERN_SHADER)?);
        let adaptive_source = config.shaders.load_validated(adaptive::ADAPTIVE_SHADER)?;
        let adaptive =
            adaptive::AdaptivePass::new(device, &frame.layout, &adaptive_source, config.adaptive_window_points);
        let compare =
            compare::ComparePass::new(device, &config.shaders.load_validated(COMPARE_SHADER)?, config.color_format);
        let visibility = visibility::VisibilityPass::new(gpu, samples);
        let upscale = UpscalePass::new(device, &config.shaders.load_validated(UPSCALE_SHADER)?, config.color_format);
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
            upscale,
            adaptive_refused: std::cell::Cell::new(false),
            last_adaptive: std::cell::Cell::new(None),
            workarounds: workarounds(&config, samples, wireframe_mode, feedback_source, profiler.is_some()),
            profiler,
            gpu_times: GpuTimes::default(),
        };
        for w in &renderer.workarounds {
            log::warn!("on {}: {w}", gpu.adapter_name());
        }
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
    pub(in crate::render) fn ensure_pipelines(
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

    /// The per-size targets of this renderer's frames at `width` × `height`.
    pub fn frame_targets(&self, device: &wgpu::Device, width: u32, height: u32) -> FrameTargets {
        FrameTargets::new(device, (self.color_format, self.samples), width, height)
    }

    /// A split frame into `view`: [`draw_frame`](Self::draw_frame) of the left side into it,
    /// of the right side into the compare texture, then the right side laid over the view from
    /// the divider on. `extras.before` goes with the left side, `extras.after` is recorded
    /// after the overlay (so the panel draws over both). Returns each side's stats.
    pub fn draw_split(
        &mut self,
        gpu: &GpuContext,
        scene: &mut GpuScene,
        (targets, view): (&FrameTargets, &wgpu::TextureView),
        camera: &Camera,
        split: Split,
        extras: FrameExtras,
    ) -> Result<[FrameStats; 2]> {
        let FrameExtras { before, after, wait } = extras;
        let left_extras = FrameExtras { before, after: None, wait };
        let left = self.draw_frame(gpu, scene, (targets, view), (camera, split.left), left_extras)?;
        let size = (targets.width, targets.height);
        let side = self.compare.side_view(&gpu.device, size, self.color_format);
        let right_extras = FrameExtras { wait, ..Default::default() };
        let right = self.draw_frame(gpu, scene, (targets, &side), (camera, split.right), right_extras)?;
        let divider_x = split.divider_x(targets.width);
        overlay_then_after(gpu, "compare", |encoder| self.compare.record(&gpu.queue, encoder, view, divider_x), after);
        Ok([left, right])
    }

    /// Targets for frames drawn at `size`, a fraction of the view's, for
    /// [`draw_frame_scaled`](Self::draw_frame_scaled).
    pub fn scaled_target(&self, device: &wgpu::Device, size: (u32, u32)) -> ScaledTarget {
        self.upscale.target(device, (self.color_format, self.samples), size)
    }

    /// [`draw_frame`](Self::draw_frame) into `scaled`, then stretched over `view` (the
    /// viewer's render scale). `extras.after` is recorded after the stretch, so the panel
    /// draws over it at the view's own resolution.
    pub fn draw_frame_scaled(
        &mut self,
        gpu: &GpuContext,
        scene: &mut GpuScene,
        (scaled, view): (&ScaledTarget, &wgpu::TextureView),
        (camera, settings): (&Camera, &RenderSettings),
        extras: FrameExtras,
    ) -> Result<FrameStats> {
        let FrameExtras { before, after, wait } = extras;
        let frame_extras = FrameExtras { before, after: None, wait };
        let stats = self.draw_frame(gpu, scene, (&scaled.targets, &scaled.view), (camera, settings), frame_extras)?;
        overlay_then_after(gpu, "upscale", |encoder| self.upscale.record(encoder, scaled, view), after);
        Ok(stats)
    }
}

/// One encoder, submitted: a pass over frames already drawn (compare mode's right side, the
/// scaled frame's stretch), then the caller's own passes (`FrameExtras::after`) over it.
fn overlay_then_after(
    gpu: &GpuContext,
    label: &str,
    overlay: impl FnOnce(&mut wgpu::CommandEncoder),
    after: Option<&mut dyn FnMut(&mut wgpu::CommandEncoder)>,
) {
    let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
    overlay(&mut encoder);
    if let Some(after) = after {
        after(&mut encoder);
    }
    gpu.queue.submit([encoder.finish()]);
}

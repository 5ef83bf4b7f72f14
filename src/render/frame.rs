//! One frame, in one order: [`Renderer::draw_frame`] writes the uniforms, runs the pre-passes,
//! the main pass and the virtual textures' feedback, lets the caller add its own passes (the
//! panel, a screenshot's copy), submits, ends the frame and updates the virtual textures. The
//! window, `tessera render`, the benchmark, the soak and the tests all draw through it.

use anyhow::Result;
use glam::Mat4;

use super::feedback::{self, FeedbackSource};
use super::pipeline::entry;
use super::pipeline_set::{DomainMode, FeedbackHeights};
use super::targets::PassPart;
use super::techniques::displacement::{Chunk, DisplaceScene};
use super::uniforms::FrameUniforms;
use super::{FeedbackFault, FrameStats, FrameTargets, GpuScene, GpuTimes, PassKind, Renderer, WireframeMode};
use crate::gpu::GpuContext;
use crate::render::adaptive::{AdaptiveScene, AdaptiveStats, Capacity};
use crate::scene::camera::Camera;
use crate::settings::{FLATNESS_PIXELS, RenderSettings, TessMode};

/// The timed compute passes' labels.
const PRE_PASS: &str = "tessellation pre-pass";
/// Uniform mode's domain passes, each before the draw of its chunk.
const DOMAIN_PASS: &str = "tessellation domain pass";
const LEVEL_PASS: &str = "adaptive level pass";
const PATTERN_PASS: &str = "adaptive pattern pass";
/// The separate feedback pass's label, under which it is timed too.
const FEEDBACK_PASS: &str = "vt feedback";
/// The visibility buffer's shading pass.
const SHADE_PASS: &str = "visibility shading";

/// What one frame draws: the scene, from where, and how.
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    pub scene: &'a GpuScene,
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
}

impl Frame<'_> {
    /// Fails where displacement is asked of a mesh that cannot have it. The window falls back
    /// to normal mapping and says so in the panel; a headless frame (a test, `tessera render`)
    /// must not pass off the fallback as displacement.
    pub fn require_displacement(&self) -> Result<()> {
        match &self.scene.displace {
            Err(why) if self.tessellated() => Err(anyhow::anyhow!("displacement is unavailable: {why}")),
            _ => Ok(()),
        }
    }

    /// Whether its technique tessellates (`Geometry::Tessellated` in the registry).
    fn tessellated(&self) -> bool {
        tessellated(self.settings)
    }
}

fn tessellated(settings: &RenderSettings) -> bool {
    super::techniques::info(settings.detail).geometry == super::techniques::Geometry::Tessellated
}

/// Whether `settings` ask for adaptive tessellation (a tessellated technique in adaptive mode).
fn adaptive_asked(settings: &RenderSettings) -> bool {
    settings.tess_mode == TessMode::Adaptive && tessellated(settings)
}

/// A frame with what the renderer decided for it before recording: whether it displaces, and
/// at which tessellation level (the requested one, lowered where the mesh would exceed the
/// triangle budget). Made by [`Renderer::prepare`]; the recording reads these, never the stats.
#[derive(Clone, Copy)]
pub struct PreparedFrame<'a> {
    pub frame: Frame<'a>,
    displaced: Option<&'a DisplaceScene>,
    /// The level the pre-pass builds and the draw uses; 0 without displacement.
    pub tess_level: u32,
    /// `tess_level` is below the requested level because of the triangle budget.
    pub tess_clamped: bool,
    /// Displacement was asked for but this mesh cannot have it: normal mapping instead.
    pub displacement_unavailable: bool,
    /// Adaptive tessellation was asked for but this adapter cannot hold its budget: uniform
    /// levels instead.
    pub adaptive_unavailable: bool,
    /// The wireframe is drawn as a line list (no POLYGON_MODE_LINE).
    line_list: bool,
    /// Levels from the screen (`TessMode::Adaptive`), where the scene's adaptive half exists.
    pub adaptive: bool,
    /// Shaded through the visibility buffer (set by [`Renderer::choose_shading`]).
    pub visibility: bool,
}

impl<'a> PreparedFrame<'a> {
    /// The displacement this frame draws, if it draws one.
    pub fn displaced(&self) -> Option<&'a DisplaceScene> {
        self.displaced
    }

    /// Whether its wireframe is drawn as a line list.
    pub fn line_list(&self) -> bool {
        self.line_list
    }
}

/// Group 0 of every surface shader: the frame uniforms, the material samplers and, where the
/// main pass writes the virtual textures' page requests, their buffer; once for the main pass
/// and once for the separate feedback pass (whose LOD offset differs).
pub(super) struct FrameBindings {
    pub layout: wgpu::BindGroupLayout,
    pub buffer: wgpu::Buffer,
    pub group: wgpu::BindGroup,
    pub feedback_buffer: wgpu::Buffer,
    pub feedback_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    probe_sampler: wgpu::Sampler,
    /// The main pass's page requests (binding 3), with `FeedbackSource::MainPass`.
    pub requests: Option<wgpu::Buffer>,
}

impl FrameBindings {
    pub fn new(device: &wgpu::Device, anisotropy: u16, source: FeedbackSource) -> Self {
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let mut entries =
            vec![entry::uniform(0, all), entry::filtering_sampler(1, all), entry::filtering_sampler(2, all)];
        if source == FeedbackSource::MainPass {
            entries.push(entry::storage(3, wgpu::ShaderStages::FRAGMENT, false));
        }
        let layout = super::pipeline::bind_group_layout(device, "frame", &entries);
        // Trilinear and anisotropic (8× by default): tiling materials are seen at grazing angles.
        // The probe sampler is trilinear only: its lookups filter anisotropically themselves.
        let sampler = material_sampler(device, "material", anisotropy.clamp(1, 16));
        let probe_sampler = material_sampler(device, "material probes", 1);
        let uniforms = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let (buffer, feedback_buffer) = (uniforms("frame uniforms"), uniforms("feedback frame uniforms"));
        let requests = (source == FeedbackSource::MainPass).then(|| request_buffer(device, 1));
        let samplers = [&sampler, &probe_sampler];
        let group = frame_group(device, &layout, (&buffer, samplers, requests.as_ref()));
        let feedback_group = frame_group(device, &layout, (&feedback_buffer, samplers, requests.as_ref()));
        Self { layout, buffer, group, feedback_buffer, feedback_group, sampler, probe_sampler, requests }
    }

    /// The page-request buffer, with room for `slots` requests (remade, and the groups with
    /// it, where it has less); `None` without `FeedbackSource::MainPass`.
    pub fn requests_for(&mut self, device: &wgpu::Device, slots: u64) -> Option<wgpu::Buffer> {
        let old = self.requests.as_ref()?;
        if old.size() < slots * u64::from(feedback::REQUEST_BYTES) {
            let requests = request_buffer(device, slots);
            let samplers = [&self.sampler, &self.probe_sampler];
            self.group = frame_group(device, &self.layout, (&self.buffer, samplers, Some(&requests)));
            self.feedback_group = frame_group(device, &self.layout, (&self.feedback_buffer, samplers, Some(&requests)));
            self.requests = Some(requests);
        }
        self.requests.clone()
    }
}

/// A repeating, trilinear sampler of the material maps, anisotropic up to `anisotropy`.
fn material_sampler(device: &wgpu::Device, label: &str, anisotropy: u16) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        anisotropy_clamp: anisotropy,
        ..Default::default()
    })
}

fn request_buffer(device: &wgpu::Device, slots: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("vt page requests"),
        size: slots.max(1) * u64::from(feedback::REQUEST_BYTES),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn frame_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    (uniforms, [sampler, probe_sampler], requests): (&wgpu::Buffer, [&wgpu::Sampler; 2], Option<&wgpu::Buffer>),
) -> wgpu::BindGroup {
    let mut resources = vec![
        uniforms.as_entire_binding(),
        wgpu::BindingResource::Sampler(sampler),
        wgpu::BindingResource::Sampler(probe_sampler),
    ];
    resources.extend(requests.map(wgpu::Buffer::as_entire_binding));
    super::pipeline::bind_group(device, "frame", layout, resources)
}

/// Says in the log when adaptive frames go over the triangle budget, and when they are back
/// within it.
fn log_budget_change(before: Option<AdaptiveStats>, now: Option<AdaptiveStats>) {
    let scaled = |s: Option<AdaptiveStats>| s.is_some_and(|s| s.budget_scaled);
    match (scaled(before), now) {
        (false, Some(s)) if s.budget_scaled => log::warn!(
            "adaptive tessellation: {} triangles wanted, over the budget of --tess-budget; every level lowered",
            s.wanted
        ),
        (true, Some(s)) if !s.budget_scaled => log::info!("adaptive tessellation: within the triangle budget again"),
        _ => {}
    }
}

/// The main pass's page requests this frame: `tiles` slots in `buffer`, each for a square
/// of `tile` pixels a side.
struct Requests {
    buffer: wgpu::Buffer,
    tiles: (u32, u32),
    tile: u32,
}

impl Requests {
    fn bytes(&self) -> u64 {
        u64::from(self.tiles.0) * u64::from(self.tiles.1) * u64::from(feedback::REQUEST_BYTES)
    }
}

/// What a frame's caller adds around the renderer's passes.
#[derive(Default)]
pub struct FrameExtras<'a> {
    /// Command buffers submitted before the frame's own (the panel's buffer uploads).
    pub before: Vec<wgpu::CommandBuffer>,
    /// Recorded after the renderer's passes, into the frame's encoder (the panel, a
    /// screenshot's copy of the frame).
    pub after: Option<&'a mut dyn FnMut(&mut wgpu::CommandEncoder)>,
    /// Wait for the feedback, and briefly for pages (headless settling); the window never
    /// waits.
    pub wait: bool,
}

impl Renderer {
    /// Decides what `frame` draws: displacement or not, and the tessellation level.
    pub fn prepare<'a>(&self, frame: &Frame<'a>) -> PreparedFrame<'a> {
        let settings = frame.settings;
        let asked = frame.tessellated();
        let displaced = frame.scene.displace.as_ref().ok().filter(|_| asked);
        let adaptive = adaptive_asked(settings) && displaced.is_some_and(|d| d.adaptive.is_some());
        let (tess_level, tess_clamped) = match displaced {
            Some(_) if adaptive => (0, false),
            Some(d) => Self::tess_level(d, settings),
            None => (0, false),
        };
        PreparedFrame {
            frame: *frame,
            displaced,
            tess_level,
            tess_clamped,
            displacement_unavailable: asked && displaced.is_none(),
            adaptive_unavailable: adaptive_asked(settings) && displaced.is_some_and(|d| d.adaptive.is_none()),
            line_list: settings.wireframe && self.wireframe_mode == WireframeMode::LineList,
            adaptive,
            visibility: false,
        }
    }

    /// Whether `prepared` is shaded through the visibility buffer on `targets`, and why not
    /// where it asked and cannot be (`VisibilityPass::choose`).
    pub fn choose_shading(
        &self,
        prepared: &PreparedFrame,
        targets: &FrameTargets,
    ) -> (bool, Option<super::visibility::Fallback>) {
        let Some(d) = prepared.displaced.filter(|d| !d.parts.is_empty()) else {
            return (false, None);
        };
        let per_patch = u64::from(crate::tess::triangle_count(prepared.tess_level));
        let triangles = (!prepared.adaptive).then(|| d.patches * per_patch);
        let budget = ((targets.width, targets.height), super::targets::MAX_TARGET_BYTES);
        self.visibility.choose(prepared.frame.settings, triangles, budget)
    }

    /// Fails where adaptive tessellation is asked of a displaced scene whose budget this
    /// adapter cannot hold. The window draws uniform levels instead and says so in the panel
    /// and the log; a headless frame (a test, `tessera render`) must not pass them off as
    /// adaptive.
    pub fn require_adaptive(&self, gpu: &GpuContext, scene: &GpuScene, settings: &RenderSettings) -> Result<()> {
        match &scene.displace {
            Ok(d) if adaptive_asked(settings) => self
                .adaptive_capacity(gpu, d, settings)
                .map(|_| ())
                .map_err(|e| anyhow::anyhow!("adaptive tessellation is unavailable: {e:#}")),
            _ => Ok(()),
        }
    }

    fn adaptive_capacity(&self, gpu: &GpuContext, d: &DisplaceScene, settings: &RenderSettings) -> Result<Capacity> {
        let line_list = settings.wireframe && self.wireframe_mode == WireframeMode::LineList;
        Capacity::new(gpu, settings.adaptive.budget, d.patches as u32, line_list)
    }

    /// Makes the scene's adaptive half for `settings` where an adaptive frame of a displaced
    /// scene needs it. A budget this adapter cannot hold is logged, and the frame falls back
    /// to uniform mode.
    fn ensure_adaptive(&self, gpu: &GpuContext, scene: &mut GpuScene, settings: &RenderSettings) {
        let Ok(d) = &mut scene.displace else { return };
        if !adaptive_asked(settings) {
            return;
        }
        match self.adaptive_capacity(gpu, d, settings) {
            Ok(capacity) => d.ensure_adaptive(gpu, &self.adaptive, &scene.mesh, capacity),
            Err(e) => {
                if d.adaptive.take().is_some() || !self.adaptive_refused.get() {
                    log::error!("adaptive tessellation: {e:#}; drawing uniform levels instead");
                }
                self.adaptive_refused.set(true);
            }
        }
    }

    /// The level a frame of `scene` tessellates at: the requested one, lowered where the mesh
    /// would exceed the triangle budget.
    pub fn tess_level(scene: &DisplaceScene, settings: &RenderSettings) -> (u32, bool) {
        let n = crate::tess::budgeted_level(settings.tess_level, scene.patches);
        (n, n < settings.tess_level.clamp(1, crate::tess::MAX_LEVEL))
    }

    /// The frame, in order: uniforms, pre-passes, main pass and feedback into `view` (which
    /// must have `color_format` and the targets' size), then `extras.after`, the submission,
    /// the end of the frame and the virtual textures' update.
    pub fn draw_frame(
        &mut self,
        gpu: &GpuContext,
        scene: &mut GpuScene,
        view: (&FrameTargets, &wgpu::TextureView),
        (camera, settings): (&Camera, &RenderSettings),
        extras: FrameExtras,
    ) -> Result<FrameStats> {
        self.ensure_adaptive(gpu, scene, settings);
        let mut prepared = self.prepare(&Frame { scene, camera, settings });
        let adaptive = prepared.adaptive;
        let (visible, fallback) = self.choose_shading(&prepared, view.0);
        prepared.visibility = visible;
        self.ensure_pipelines(gpu, prepared.frame.scene.variant(settings), settings, (adaptive, visible));
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let mut stats = self.record(gpu, &mut encoder, &prepared, view, extras.wait);
        stats.visibility_fallback = fallback;
        if adaptive
            && let Ok(d) = &mut scene.displace
            && let Some(a) = &mut d.adaptive
        {
            a.copy_counters(&gpu.device, &mut encoder);
        }
        if let Some(after) = extras.after {
            after(&mut encoder);
        }
        gpu.queue.submit(extras.before.into_iter().chain([encoder.finish()]));
        self.end_frame(&gpu.queue);
        if adaptive
            && let Ok(d) = &mut scene.displace
            && let Some(a) = &mut d.adaptive
        {
            a.after_submit();
            let previous = self.last_adaptive.get();
            stats.adaptive = a.stats(&gpu.device, extras.wait).or(previous);
            log_budget_change(previous, stats.adaptive);
            self.last_adaptive.set(stats.adaptive);
            stats.triangles = stats.adaptive.map_or(0, |s| s.triangles);
        }
        self.update_virtual_textures(gpu, scene, extras.wait)?;
        Ok(stats)
    }

    /// Records `prepared` into `view`. Uniforms are written through the queue, so each frame
    /// is submitted before the next is recorded ([`draw_frame`](Self::draw_frame) does).
    /// `every_pixel`: the main pass's page requests come from every pixel (headless settling).
    fn record(
        &mut self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        (targets, view): (&FrameTargets, &wgpu::TextureView),
        every_pixel: bool,
    ) -> FrameStats {
        let Frame { scene, camera, settings } = prepared.frame;
        let aspect = targets.width as f32 / targets.height.max(1) as f32;
        let bump = settings.bump_scale / scene.mesh.world_per_uv;
        let mut uniforms =
            FrameUniforms::new(camera, settings, Mat4::IDENTITY, aspect, self.color_format.is_srgb(), bump);
        uniforms.world_per_uv = scene.mesh.world_per_uv;
        if prepared.adaptive {
            // Pixels per world unit at distance 1, over the target pixels per segment.
            let pixels_per_length = targets.height as f32 / (2.0 * (camera.fov_y / 2.0).tan());
            uniforms.tess_per_length = pixels_per_length / settings.adaptive.pixels;
            uniforms.tess_max = settings.adaptive.max_level as f32;
            uniforms.tess_adaptive = 1;
            if settings.adaptive.flatness {
                uniforms.tess_flat_level = FLATNESS_PIXELS / settings.adaptive.pixels;
            }
        }
        let main_pass_feedback = self.frame.requests.is_some();
        let requests = match scene.is_virtual() && main_pass_feedback && self.feedback.has_room() {
            true => self.main_pass_requests(gpu, targets, every_pixel),
            false => None,
        };
        if let Some(r) = &requests {
            uniforms.feedback_tile = r.tile;
            uniforms.feedback_tiles_x = r.tiles.0;
            uniforms.feedback_frame = self.feedback.pattern_frame();
            uniforms.feedback_vertex_heights = u32::from(self.asks_vertex_heights(prepared));
        }
        gpu.queue.write_buffer(&self.frame.buffer, 0, bytemuck::bytes_of(&uniforms));
        let mut chunks = Vec::new();
        if let Some(d) = prepared.displaced {
            self.record_prepass(gpu, encoder, d, prepared);
            if !prepared.adaptive {
                chunks = self.displace.prepare_chunks(gpu, d, prepared.tess_level);
            }
        }
        if let Some(r) = &requests {
            encoder.clear_buffer(&r.buffer, 0, Some(r.bytes()));
        }
        let mut stats = FrameStats {
            tess_level: prepared.tess_level,
            tess_clamped: prepared.tess_clamped,
            displacement_unavailable: prepared.displacement_unavailable,
            adaptive_unavailable: prepared.adaptive_unavailable,
            tess_adaptive: prepared.adaptive,
            visibility: prepared.visibility,
            ..Default::default()
        };
        match prepared.displaced.filter(|_| !chunks.is_empty()) {
            Some(d) => self.record_uniform(gpu, encoder, prepared, (d, &chunks), (targets, view), &mut stats),
            None => self.record_main(gpu, encoder, prepared, (targets, view), &mut stats),
        }
        if let Some(d) = prepared.displaced.filter(|_| prepared.visibility) {
            self.record_shade(gpu, encoder, prepared, d, (targets, view));
        }
        if let Some(r) = &requests {
            self.feedback.copy_requests(&gpu.device, encoder, &r.buffer, r.tiles);
        }
        if scene.is_virtual() && !main_pass_feedback {
            self.record_feedback(gpu, encoder, prepared, uniforms, targets);
        }
        if let Some(p) = &mut self.profiler {
            p.resolve_queries(encoder);
        }
        stats
    }

    /// The tessellation pre-pass: the pattern's points and indices at the frame's level; in
    /// adaptive mode the level pass and the pattern pass, the draws' arguments, then the
    /// domain pass over the emitted points.
    fn record_prepass(
        &self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        d: &DisplaceScene,
        prepared: &PreparedFrame,
    ) {
        let settings = prepared.frame.settings;
        match d.adaptive.as_ref().filter(|_| prepared.adaptive) {
            Some(a) => {
                self.displace.write_part_uniforms(gpu, d, settings.watertight);
                a.write_params(
                    gpu,
                    &self.adaptive,
                    &settings.adaptive,
                    (settings.cull_back_faces, settings.watertight),
                );
                self.timed_compute(encoder, LEVEL_PASS, |pass| {
                    pass.set_bind_group(0, &self.frame.group, &[]);
                    a.record_levels(&self.adaptive, pass);
                });
                self.timed_compute(encoder, PATTERN_PASS, |pass| {
                    pass.set_bind_group(0, &self.frame.group, &[]);
                    a.record_patterns(&self.adaptive, pass);
                });
                a.copy_args(encoder);
                self.record_adaptive_domain(encoder, (d, a), prepared.frame);
            }
            None => self.timed_compute(encoder, PRE_PASS, |pass| {
                let level = prepared.tess_level;
                self.displace.record_prepass(gpu, pass, d, level, prepared.line_list, settings.watertight);
            }),
        }
    }

    /// Adaptive mode's domain pass, timed with uniform mode's: each part's emitted points
    /// evaluated with its material's heights.
    fn record_adaptive_domain(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        (d, a): (&DisplaceScene, &AdaptiveScene),
        frame: Frame,
    ) {
        let Frame { scene, settings, .. } = frame;
        self.timed_compute(encoder, DOMAIN_PASS, |pass| {
            pass.set_pipeline(self.pipelines.domain(scene.variant(settings), settings.detail, DomainMode::Adaptive));
            pass.set_bind_group(0, &self.frame.group, &[]);
            a.record_domain(&self.adaptive, pass, |pass, i| {
                pass.set_bind_group(1, scene.material_group(d.parts[i].2), &[]);
                pass.set_bind_group(2, &d.draw_group, &[self.displace.part_offset(i)]);
            });
        });
    }

    /// One compute pass, timed under `label` where the adapter has timestamp queries.
    fn timed_compute(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: &str,
        record: impl FnOnce(&mut wgpu::ComputePass<'_>),
    ) {
        let query = self.profiler.as_ref().map(|p| p.begin_pass_query(label, encoder));
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: query.as_ref().and_then(|q| q.compute_pass_timestamp_writes()),
            });
            record(&mut pass);
        }
        if let (Some(p), Some(q)) = (&self.profiler, query) {
            p.end_query(encoder, q);
        }
    }

    /// The main pass: the scene into the frame's view (or the visibility buffer), timed as
    /// "draw".
    fn record_main(
        &self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        (targets, view): (&FrameTargets, &wgpu::TextureView),
        stats: &mut FrameStats,
    ) {
        let query = self.profiler.as_ref().map(|p| p.begin_pass_query("draw", encoder));
        {
            let timestamps = query.as_ref().and_then(|q| q.render_pass_timestamp_writes());
            let mut pass =
                self.begin_surface_pass(gpu, encoder, prepared, (targets, view), PassPart::WHOLE, timestamps);
            pass.set_bind_group(0, &self.frame.group, &[]);
            self.draw_scene(&mut pass, prepared, stats);
        }
        if let (Some(p), Some(q)) = (&self.profiler, query) {
            p.end_query(encoder, q);
        }
    }

    /// Uniform displacement's main pass in turns: for each chunk of patches, the domain pass
    /// that evaluates its points and a render pass that draws them over what the chunks before
    /// it drew; the domain passes are timed together, and so are the draws.
    fn record_uniform(
        &self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        (d, chunks): (&DisplaceScene, &[Chunk]),
        (targets, view): (&FrameTargets, &wgpu::TextureView),
        stats: &mut FrameStats,
    ) {
        let Frame { scene, settings, .. } = prepared.frame;
        let variant = scene.variant(settings);
        let technique = self.displaced_pipeline(prepared);
        for (i, &chunk) in chunks.iter().enumerate() {
            let material = scene.material_group(d.parts[chunk.part].2);
            self.timed_compute(encoder, DOMAIN_PASS, |pass| {
                pass.set_pipeline(self.pipelines.domain(variant, settings.detail, DomainMode::Uniform));
                pass.set_bind_group(0, &self.frame.group, &[]);
                pass.set_bind_group(1, material, &[]);
                self.displace.record_domain(pass, d, (i, chunk));
            });
            let query = self.profiler.as_ref().map(|p| p.begin_pass_query("draw", encoder));
            {
                let timestamps = query.as_ref().and_then(|q| q.render_pass_timestamp_writes());
                let part = PassPart::of(i, chunks.len());
                let mut pass = self.begin_surface_pass(gpu, encoder, prepared, (targets, view), part, timestamps);
                pass.set_bind_group(0, &self.frame.group, &[]);
                pass.set_pipeline(technique);
                pass.set_bind_group(1, material, &[]);
                let (level, line_list) = (prepared.tess_level, prepared.line_list);
                stats.draw_calls += self.displace.record_chunk_draws(&mut pass, level, line_list, chunk);
            }
            if let (Some(p), Some(q)) = (&self.profiler, query) {
                p.end_query(encoder, q);
            }
        }
        let per_patch = u64::from(crate::tess::triangle_count(prepared.tess_level));
        stats.triangles = d.parts.iter().map(|p| u64::from(p.1) * per_patch).sum();
    }

    /// The displaced draws' pipeline: into the visibility buffer, or the technique's own.
    pub(super) fn displaced_pipeline(&self, prepared: &PreparedFrame) -> &wgpu::RenderPipeline {
        let Frame { scene, settings, .. } = prepared.frame;
        let variant = scene.variant(settings);
        match prepared.visibility {
            true => self.pipelines.visible(variant, settings.detail, settings.cull_back_faces),
            false => self.pipelines.technique(variant, settings.detail, super::pipeline_set::RasterKey::of(settings)),
        }
    }

    /// One of the passes that draw the surface in turns: into the frame's view, or into the
    /// visibility buffer where the frame is shaded through it.
    fn begin_surface_pass<'e>(
        &self,
        gpu: &GpuContext,
        encoder: &'e mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        (targets, view): (&FrameTargets, &wgpu::TextureView),
        part: PassPart,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> wgpu::RenderPass<'e> {
        if prepared.visibility {
            let vis = targets.visibility(&gpu.device, &self.visibility);
            return targets.begin_visible_part(encoder, vis, part, timestamps);
        }
        let [r, g, b, a] = prepared.frame.settings.clear_color;
        targets.begin_pass_part(encoder, (view, "surface"), part, wgpu::Color { r, g, b, a }, timestamps)
    }

    /// The visibility buffer's shading pass into `view`: one full-screen draw per mesh part,
    /// with the part's material, timed as "visibility shading".
    fn record_shade(
        &self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        d: &DisplaceScene,
        (targets, view): (&FrameTargets, &wgpu::TextureView),
    ) {
        let Frame { scene, settings, .. } = prepared.frame;
        let vis = targets.visibility(&gpu.device, &self.visibility);
        let query = self.profiler.as_ref().map(|p| p.begin_pass_query(SHADE_PASS, encoder));
        {
            let timestamps = query.as_ref().and_then(|q| q.render_pass_timestamp_writes());
            let mut pass = super::visibility::begin_shade_pass(encoder, view, timestamps);
            pass.set_pipeline(self.pipelines.shade(scene.variant(settings), settings.detail));
            pass.set_bind_group(0, &self.frame.group, &[]);
            pass.set_bind_group(3, &vis.group, &[]);
            for (i, part) in d.parts.iter().enumerate() {
                pass.set_bind_group(1, scene.material_group(part.2), &[]);
                pass.set_bind_group(2, &d.draw_group, &[self.displace.part_offset(i)]);
                pass.draw(0..3, 0..1);
            }
        }
        if let (Some(p), Some(q)) = (&self.profiler, query) {
            p.end_query(encoder, q);
        }
    }

    /// The main pass's page-request tiles for a frame of `targets`' size: one pixel in
    /// `feedback::TILE`² asks, or every pixel.
    fn main_pass_requests(&mut self, gpu: &GpuContext, targets: &FrameTargets, every_pixel: bool) -> Option<Requests> {
        let tile = if every_pixel { 1 } else { feedback::TILE };
        let tiles = (targets.width.div_ceil(tile), targets.height.div_ceil(tile));
        let buffer = self.frame.requests_for(&gpu.device, u64::from(tiles.0) * u64::from(tiles.1))?;
        Some(Requests { buffer, tiles, tile })
    }

    /// Whether the feedback asks for displacement's vertex-stage height pages too.
    fn asks_vertex_heights(&self, prepared: &PreparedFrame) -> bool {
        prepared.displaced.is_some() && self.feedback_fault != Some(FeedbackFault::NoVertexHeightRequests)
    }

    /// The separate feedback pass: which page each pixel wants, at a fraction of the frame's
    /// size, copied out for `update_virtual_textures` to read when it arrives.
    fn record_feedback(
        &mut self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        prepared: &PreparedFrame,
        mut uniforms: FrameUniforms,
        targets: &FrameTargets,
    ) {
        uniforms.lod_offset = self.feedback.lod_offset();
        if self.asks_vertex_heights(prepared) {
            uniforms.feedback_tess_log2 = (prepared.tess_level.max(1) as f32).log2();
            uniforms.feedback_vertex_heights = 1;
        }
        gpu.queue.write_buffer(&self.frame.feedback_buffer, 0, bytemuck::bytes_of(&uniforms));
        let Some((color, depth)) = self.feedback.begin(&gpu.device, targets.width, targets.height) else {
            return;
        };
        let query = self.profiler.as_ref().map(|p| p.begin_pass_query(FEEDBACK_PASS, encoder));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(FEEDBACK_PASS),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: query.as_ref().and_then(|q| q.render_pass_timestamp_writes()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.frame.feedback_group, &[]);
        // The undisplaced mesh, even for displacement: the feedback needs which pages the
        // surface shows, and a displaced surface shows nearly the same uvs at a fraction of
        // the vertex work. The weld records add the vertex stage's height mips.
        let mut ignored = FrameStats::default();
        let Frame { scene, settings, .. } = prepared.frame;
        let heights = match (prepared.displaced, prepared.adaptive) {
            (None, _) if super::techniques::info(settings.detail).marches_view_ray => FeedbackHeights::Ray,
            (None, _) => FeedbackHeights::None,
            (Some(_), false) => FeedbackHeights::Uniform,
            (Some(_), true) => FeedbackHeights::Adaptive,
        };
        let kind = PassKind::Feedback(prepared.displaced, heights);
        self.draw_mesh(&mut pass, scene, settings, false, kind, &mut ignored);
        drop(pass);
        if let (Some(p), Some(q)) = (&self.profiler, query) {
            p.end_query(encoder, q);
        }
        self.feedback.copy_out(&gpu.device, encoder);
    }

    /// After a frame's submission and [`end_frame`](Self::end_frame): reads feedback that has
    /// arrived, and lets each virtual texture request, receive and upload pages. With `wait`,
    /// waits for the feedback and (briefly) for pages, for headless settling.
    pub fn update_virtual_textures(&mut self, gpu: &GpuContext, scene: &mut GpuScene, wait: bool) -> Result<()> {
        if !scene.is_virtual() {
            return Ok(());
        }
        let poll =
            if wait && self.feedback.pending() { wgpu::PollType::wait_indefinitely() } else { wgpu::PollType::Poll };
        gpu.device.poll(poll).map_err(|e| anyhow::anyhow!("waiting for the feedback: {e}"))?;
        let wanted = self.feedback.take(scene.feedback_since);
        let pause = wait.then_some(std::time::Duration::from_millis(500));
        for vm in &mut scene.virtual_materials {
            let mine = wanted.as_ref().map(|w| w.get(&vm.id).cloned().unwrap_or_default());
            vm.update(&gpu.queue, mine.as_ref(), pause);
        }
        Ok(())
    }

    /// The newest adaptive counters of `scene`, waiting for the GPU to finish what it was
    /// given (for headless callers that want a frame's own).
    pub fn adaptive_stats(&self, gpu: &GpuContext, scene: &mut GpuScene) -> Option<super::adaptive::AdaptiveStats> {
        let a = scene.displace.as_mut().ok()?.adaptive.as_mut()?;
        let stats = a.stats(&gpu.device, true);
        if stats.is_some() {
            self.last_adaptive.set(stats);
        }
        stats
    }

    /// Closes the profiler's frame and picks up GPU times that have arrived (a few frames
    /// late; never waits for them).
    fn end_frame(&mut self, queue: &wgpu::Queue) {
        self.feedback.after_submit();
        let Some(p) = &mut self.profiler else { return };
        if p.end_frame().is_ok() {
            self.refresh_gpu_times(queue);
        }
    }

    /// Picks up GPU times that have arrived since the last frame ended: after a wait for the
    /// GPU, the last frame's own (benchmarks read them so).
    pub fn refresh_gpu_times(&mut self, queue: &wgpu::Queue) {
        let Some(p) = &mut self.profiler else { return };
        while let Some(results) = p.process_finished_frame(queue.get_timestamp_period()) {
            // Passes that run in turns (uniform mode's chunks) share a label: their sum.
            let ms = |label: &str| {
                results
                    .iter()
                    .filter(|r| r.label == label)
                    .filter_map(|r| r.time.as_ref())
                    .map(|t| (t.end - t.start) * 1000.0)
                    .reduce(|a, b| a + b)
            };
            self.gpu_times = GpuTimes {
                prepass_ms: ms(PRE_PASS),
                domain_ms: ms(DOMAIN_PASS),
                levels_ms: ms(LEVEL_PASS),
                patterns_ms: ms(PATTERN_PASS),
                draw_ms: ms("draw"),
                shade_ms: ms(SHADE_PASS),
                feedback_ms: ms(FEEDBACK_PASS),
            };
        }
    }
}

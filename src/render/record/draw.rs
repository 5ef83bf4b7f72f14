//! The frame driver, [`Renderer::draw_frame`]: it prepares the frame (displacement, its
//! level, the shading path), writes the uniforms, records the pre-passes, the main pass and
//! the feedback, lets the caller add its passes, submits, ends the frame and updates the
//! virtual textures; and the draws of one pass. The window, `tessera render`, the benchmark,
//! the soak and the tests all draw through it.

use anyhow::Result;
use glam::Mat4;

use super::frame::{DOMAIN_PASS, Frame, FrameExtras, PassKind, PreparedFrame, SHADE_PASS, adaptive_asked};
use super::gpu_scene::GpuScene;
use super::stats::FrameStats;
use super::targets::{FrameTargets, PassPart};
use crate::gpu::GpuContext;
use crate::render::base::uniforms::FrameUniforms;
use crate::render::pipelines::pipeline_set::{DomainMode, RasterKey, WireframeMode};
use crate::render::pipelines::techniques;
use crate::render::renderer::Renderer;
use crate::render::tess::adaptive::{AdaptiveStats, Capacity};
use crate::render::tess::displacement::{Chunk, DisplaceScene};
use crate::scene::camera::Camera;
use crate::settings::{FLATNESS_PIXELS, RenderSettings};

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
    ) -> (bool, Option<crate::render::tess::visibility::Fallback>) {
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

    pub(super) fn adaptive_capacity(
        &self,
        gpu: &GpuContext,
        d: &DisplaceScene,
        settings: &RenderSettings,
    ) -> Result<Capacity> {
        let line_list = settings.wireframe && self.wireframe_mode == WireframeMode::LineList;
        Capacity::new(gpu, settings.adaptive.budget, d.patches as u32, line_list)
    }

    /// Makes the scene's adaptive half for `settings` where an adaptive frame of a displaced
    /// scene needs it. A budget this adapter cannot hold is logged, and the frame falls back
    /// to uniform mode.
    pub(super) fn ensure_adaptive(&self, gpu: &GpuContext, scene: &mut GpuScene, settings: &RenderSettings) {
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
    pub(super) fn record(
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

    /// The main pass: the scene into the frame's view (or the visibility buffer), timed as
    /// "draw".
    pub(super) fn record_main(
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
    pub(super) fn record_uniform(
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
            false => self.pipelines.technique(
                variant,
                settings.detail,
                crate::render::pipelines::pipeline_set::RasterKey::of(settings),
            ),
        }
    }

    /// One of the passes that draw the surface in turns: into the frame's view, or into the
    /// visibility buffer where the frame is shaded through it.
    pub(super) fn begin_surface_pass<'e>(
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
    pub(super) fn record_shade(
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
            let mut pass = crate::render::tess::visibility::begin_shade_pass(encoder, view, timestamps);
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

    pub(super) fn draw_scene(&self, pass: &mut wgpu::RenderPass<'_>, prepared: &PreparedFrame, stats: &mut FrameStats) {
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

    pub(super) fn draw_mesh(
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

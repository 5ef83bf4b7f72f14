//! The frame's passes other than the main one: uniform mode's pre-pass, adaptive mode's domain
//! pass, the timed compute passes, the virtual textures' feedback and its update, and the GPU
//! timers' end of frame.

use anyhow::Result;

use super::frame::{
    DOMAIN_PASS, FEEDBACK_PASS, Frame, LEVEL_PASS, PATTERN_PASS, PRE_PASS, PassKind, PreparedFrame, Requests,
    SHADE_PASS,
};
use super::gpu_scene::GpuScene;
use super::stats::{FrameStats, GpuTimes};
use super::targets::FrameTargets;
use crate::gpu::GpuContext;
use crate::render::base::uniforms::FrameUniforms;
use crate::render::materials::feedback::{self, FeedbackFault};
use crate::render::pipelines::pipeline_set::{DomainMode, FeedbackHeights};
use crate::render::renderer::Renderer;
use crate::render::tess::adaptive_scene::AdaptiveScene;
use crate::render::tess::displacement::DisplaceScene;

impl Renderer {
    /// The tessellation pre-pass: the pattern's points and indices at the frame's level; in
    /// adaptive mode the level pass and the pattern pass, the draws' arguments, then the
    /// domain pass over the emitted points.
    pub(super) fn record_prepass(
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
    pub(super) fn record_adaptive_domain(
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
    pub(super) fn timed_compute(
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

    /// The main pass's page-request tiles for a frame of `targets`' size: one pixel in
    /// `feedback::TILE`² asks, or every pixel.
    pub(super) fn main_pass_requests(
        &mut self,
        gpu: &GpuContext,
        targets: &FrameTargets,
        every_pixel: bool,
    ) -> Option<Requests> {
        let tile = if every_pixel { 1 } else { feedback::TILE };
        let tiles = (targets.width.div_ceil(tile), targets.height.div_ceil(tile));
        let buffer = self.frame.requests_for(&gpu.device, u64::from(tiles.0) * u64::from(tiles.1))?;
        Some(Requests { buffer, tiles, tile })
    }

    /// Whether the feedback asks for displacement's vertex-stage height pages too.
    pub(super) fn asks_vertex_heights(&self, prepared: &PreparedFrame) -> bool {
        prepared.displaced.is_some() && self.feedback_fault != Some(FeedbackFault::NoVertexHeightRequests)
    }

    /// The separate feedback pass: which page each pixel wants, at a fraction of the frame's
    /// size, copied out for `update_virtual_textures` to read when it arrives.
    pub(super) fn record_feedback(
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
            (None, _) if crate::render::pipelines::techniques::info(settings.detail).marches_view_ray => {
                FeedbackHeights::Ray
            }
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
    pub fn adaptive_stats(
        &self,
        gpu: &GpuContext,
        scene: &mut GpuScene,
    ) -> Option<crate::render::tess::adaptive::AdaptiveStats> {
        let a = scene.displace.as_mut().ok()?.adaptive.as_mut()?;
        let stats = a.stats(&gpu.device, true);
        if stats.is_some() {
            self.last_adaptive.set(stats);
        }
        stats
    }

    /// Closes the profiler's frame and picks up GPU times that have arrived (a few frames
    /// late; never waits for them).
    pub(super) fn end_frame(&mut self, queue: &wgpu::Queue) {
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

//! One redraw of the viewer: the panel run, the frame drawn and presented, and the pause while
//! the window is hidden.

use super::*;

impl Viewer {
    pub(super) fn redraw(&mut self) -> Result<Flow> {
        // The next frame begins once the last one is presented.
        if !self.surface.try_present(&self.gpu) {
            return Ok(Flow::Continue);
        }
        let now = Instant::now();
        let frame_ms = (now - self.last_frame).as_secs_f32() * 1000.0;
        self.last_frame = now;
        log::debug!("frame time {frame_ms:.1} ms, {} triangles", self.last_stats.triangles);
        self.govern(frame_ms);
        self.panel.push_frame_time(frame_ms);
        self.input.fly(&mut self.camera, self.panel.speed, now);
        if let Some(r) = &mut self.recorder {
            r.record(&self.camera);
        }
        if now - self.last_shader_poll > SHADER_POLL {
            self.last_shader_poll = now;
            self.renderer.reload_shaders_if_changed(&self.gpu);
        }
        if self.pause_while_hidden() {
            return Ok(Flow::Continue);
        }
        let Some(frame) = self.surface.acquire(&self.gpu, self.schedule.frames())? else {
            return Ok(Flow::Continue);
        };
        self.update_error_view()?;
        // The panel runs before the scene is drawn so that this frame already shows its edits.
        let mut ui = self.run_panel(now);
        let last = self.schedule.is_last();
        let image = self.draw_and_present(frame, self.schedule.wants_capture(), &ui.paint_jobs, &ui.screen)?;
        for id in ui.textures.free.drain() {
            self.overlay.renderer.free_texture(&id);
        }
        self.schedule.frame_done(image)?;
        for a in ui.actions {
            self.apply(a);
        }
        if last {
            self.surface.finish(&self.gpu);
            self.gpu.check_errors()?;
            let ms = self.panel.mean_frame_ms();
            let gpu = self.renderer.gpu_times.describe();
            log::info!(
                "{} frames done, the last ones at {:.1} fps ({ms:.0} ms); GPU: {gpu}",
                self.schedule.frames(),
                1000.0 / ms
            );
            return Ok(Flow::Exit);
        }
        Ok(Flow::Continue)
    }

    /// Gives the governor the last frame's time (not while paused: a hidden window's wait is
    /// no frame's cost), with the panel's hold switch.
    fn govern(&mut self, frame_ms: f32) {
        let Some(g) = &mut self.governor else { return };
        g.hold = self.panel.hold_governor;
        let kind = governor::FrameKind {
            adaptive: self.last_stats.tess_adaptive,
            budget_full: self.last_stats.adaptive.is_some_and(|a| a.budget_scaled),
        };
        if !self.paused && g.observe(frame_ms, &self.settings, kind) {
            log::info!("governor: {} after a frame of {frame_ms:.0} ms", g.describe(&self.settings));
        }
    }

    /// The error view follows the camera, and makes its map once the camera has stopped.
    fn update_error_view(&mut self) -> Result<()> {
        let size = (self.surface.config.width, self.surface.config.height);
        let view = (self.camera, self.drawn_settings(), size);
        let frame = super::error_view::Frame {
            gpu: &self.gpu,
            renderer: &mut self.renderer,
            scene: &mut self.gpu_scene,
            ctx: &self.overlay.ctx,
        };
        if self.error_view.update(view, frame)? {
            // The truth's time is not a frame's: the governor does not see it.
            self.last_frame = Instant::now();
        }
        Ok(())
    }

    /// The settings this frame draws with: the user's, coarsened by the governor.
    fn drawn_settings(&self) -> RenderSettings {
        self.governor.as_ref().map_or(self.settings, |g| g.apply(&self.settings))
    }

    /// Logs the technique's fallback once, when it starts (a technique or scene change).
    pub(super) fn note_fallback(&mut self) {
        if self.fallback_for == Some(self.settings.detail) {
            return;
        }
        self.fallback_for = Some(self.settings.detail);
        let note = self.gpu_scene.fallback_note(self.settings.detail);
        if note != self.fallback {
            if let Some(n) = &note {
                log::warn!("{n}");
            }
            self.fallback = note;
        }
    }

    /// Runs the panel for this frame: what it asked for, and what egui will draw.
    pub(super) fn run_panel(&mut self, now: Instant) -> PanelFrame {
        self.overlay.follow_scale_factor(&self.window);
        let raw_input = self.overlay.state.take_egui_input(&self.window);
        let wireframe_by = match self.renderer.wireframe_mode {
            WireframeMode::PolygonLine => "polygon mode",
            WireframeMode::LineList => "line list",
        };
        let model = self.scene.spec.model.label();
        let material = self.scene.spec.material.clone();
        let vt_stats: Vec<_> = self.gpu_scene.virtual_materials.iter().map(|m| m.stats()).collect();
        let table_image = self.overlay.table_image(&self.gpu_scene, self.panel.visible, now);
        let governor = self.governor.as_ref().map(|g| g.describe(&self.settings));
        let governed = self.governor.as_ref().is_some_and(|g| g.coarsened(&self.settings));
        let info = PanelInfo {
            adapter: &self.facts.adapter,
            workarounds: &self.facts.workarounds,
            stats: self.last_stats,
            gpu_times: self.renderer.gpu_times,
            msaa: self.renderer.samples,
            wireframe_by,
            model: &model,
            material: material.as_deref(),
            bundled_materials: &self.facts.bundled_materials,
            notes: &self.facts.notes,
            fallback: self.fallback.as_deref(),
            vt: &vt_stats,
            cache_image: self.overlay.cache_image,
            table_image,
            governor: governor.as_deref(),
            governed,
            drawn_pixels: self.drawn_settings().adaptive.pixels,
            recording: self.recorder.as_ref().map(|r| r.frames()),
            error_flip: self.error_view.current().map(|(_, mean)| mean),
            error_view: self.error_view.on,
        };
        let mut actions = Vec::new();
        let (panel, settings, camera) = (&mut self.panel, &mut self.settings, &mut self.camera);
        let error_map = self.error_view.current();
        let full = self.overlay.ctx.run_ui(raw_input, |ui| {
            if let Some((map, mean)) = error_map {
                super::error_view::paint(ui, map, mean);
            }
            if panel.visible {
                actions = ui::panel(ui, panel, settings, camera, &info);
            } else {
                panel.area = None;
            }
        });
        self.overlay.state.handle_platform_output(&self.window, full.platform_output);
        self.overlay.note_scale(full.pixels_per_point);
        let paint_jobs = self.overlay.ctx.tessellate(full.shapes, full.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.surface.config.width, self.surface.config.height],
            pixels_per_point: full.pixels_per_point,
        };
        let mut textures = full.textures_delta;
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                self.overlay.renderer.update_texture(&self.gpu.device, &self.gpu.queue, id, &delta);
            }
        }
        PanelFrame { actions, paint_jobs, screen, textures }
    }

    /// Pauses rendering while the window is minimised or has no area, and resumes it when
    /// the window is back; returns whether it is paused.
    pub(super) fn pause_while_hidden(&mut self) -> bool {
        let hidden = self.window.is_minimized() == Some(true) || {
            let size = self.window.inner_size();
            size.width == 0 || size.height == 0
        };
        if hidden != self.paused {
            self.paused = hidden;
            log::info!(
                "{}",
                if hidden { "window hidden: rendering paused" } else { "window shown: rendering resumed" }
            );
        }
        hidden
    }

    /// Draws the frame, panel included, through the renderer's frame driver and presents it.
    /// With `capture`, the frame is also read back: copied from the surface where its
    /// textures allow it, or else drawn into an offscreen texture instead (that one frame is
    /// not presented, and the window keeps the one before).
    pub(super) fn draw_and_present(
        &mut self,
        frame: wgpu::SurfaceTexture,
        capture: bool,
        paint_jobs: &[egui::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) -> Result<Option<crate::gpu::ReadbackImage>> {
        let (width, height) = (self.surface.config.width, self.surface.config.height);
        let offscreen =
            (capture && !self.surface.copyable).then(|| Offscreen::new(&self.gpu, &self.renderer, width, height));
        let texture = offscreen.as_ref().map_or(&frame.texture, |o| &o.texture);
        let targets = offscreen.as_ref().map_or(&self.targets, |o| &o.targets);
        let view_as =
            |format| texture.create_view(&wgpu::TextureViewDescriptor { format: Some(format), ..Default::default() });
        // The scene through the sRGB view; the panel, which blends in gamma space, through the plain one.
        let (view, ui_view) = (view_as(self.renderer.color_format), view_as(self.surface.config.format));
        let readback = capture.then(|| PendingReadback::new(&self.gpu.device, texture)).transpose()?;

        let mut ui_encoder =
            self.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("panel uploads") });
        let mut before = self.overlay.renderer.update_buffers(
            &self.gpu.device,
            &self.gpu.queue,
            &mut ui_encoder,
            paint_jobs,
            screen,
        );
        before.push(ui_encoder.finish());
        let overlay = &self.overlay;
        let mut after = |encoder: &mut wgpu::CommandEncoder| {
            overlay.draw(encoder, &ui_view, paint_jobs, screen);
            if let Some(r) = &readback {
                r.record(encoder, texture);
            }
        };
        let extras = FrameExtras { before, after: Some(&mut after), wait: false };
        let drawn = self.drawn_settings();
        let (camera, settings) = (&self.camera, &drawn);
        let gpu_scene = &mut self.gpu_scene;
        let scale = self.governor.as_ref().map_or(1.0, |g| g.choice(&self.settings).scale);
        self.last_stats = if scale < 1.0 && !self.panel.compare.on && offscreen.is_none() {
            let size = ((width as f32 * scale).round() as u32, (height as f32 * scale).round() as u32);
            if self.scaled.as_ref().is_none_or(|s| s.size != size) {
                self.scaled = Some(self.renderer.scaled_target(&self.gpu.device, size));
            }
            let scaled = self.scaled.as_ref().expect("made above");
            self.renderer.draw_frame_scaled(&self.gpu, gpu_scene, (scaled, &view), (camera, settings), extras)?
        } else if self.panel.compare.on {
            let choice = self.panel.compare.choice;
            let right = choice.right.apply(settings);
            let split = Split { left: settings, right: &right, divider: choice.divider };
            self.renderer.draw_split(&self.gpu, gpu_scene, (targets, &view), camera, split, extras)?[0]
        } else {
            self.renderer.draw_frame(&self.gpu, gpu_scene, (targets, &view), (camera, settings), extras)?
        };
        self.note_fallback();
        if offscreen.is_none() {
            self.surface.present_when_done(&self.gpu, frame, (self.last_frame, self.last_stats.triangles));
        }
        readback.map(|r| r.finish(&self.gpu.device)).transpose()
    }
}

/// What the panel asked for in one frame, and what egui draws.
pub(super) struct PanelFrame {
    actions: Vec<PanelAction>,
    paint_jobs: Vec<egui::ClippedPrimitive>,
    screen: egui_wgpu::ScreenDescriptor,
    /// Its textures: those set were uploaded; those to free go after the frame.
    textures: egui::TexturesDelta,
}

/// What the panel shows that changes only with the scene.
pub(super) struct PanelFacts {
    adapter: String,
    /// What the renderer and the surface do for want of the adapter's features.
    workarounds: Vec<String>,
    bundled_materials: Vec<String>,
    /// The scene's warnings, made when it loads.
    pub(super) notes: Vec<String>,
}

impl PanelFacts {
    pub(super) fn new(gpu: &GpuContext, scene: &Scene, workarounds: Vec<String>) -> Self {
        let mut bundled_materials = crate::assets::bundled_material_names();
        bundled_materials.push(crate::scene::DEFAULT_SCENE_MATERIAL.to_string());
        bundled_materials.push(crate::scene::DEFAULT_TERRAIN_MATERIAL.to_string());
        Self { adapter: gpu.adapter_name(), workarounds, bundled_materials, notes: scene.notes() }
    }
}

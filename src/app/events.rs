//! The viewer's input: window events, the keys' actions and the compare divider's drag.

use super::*;

impl Viewer {
    pub(super) fn window_event(&mut self, event: WindowEvent) -> Result<Flow> {
        let egui_wants = self.overlay.state.on_window_event(&self.window, &event).consumed;
        match event {
            WindowEvent::CloseRequested => {
                log::info!("window closed");
                return Ok(Flow::Exit);
            }
            WindowEvent::Resized(size) => self.resize(size.width, size.height),
            // The window's new size follows as a Resized event.
            WindowEvent::ScaleFactorChanged { scale_factor, .. } => {
                self.overlay.scale_factor = scale_factor;
                log::info!("scale factor: {scale_factor}");
            }
            WindowEvent::Focused(false) => self.input.clear(),
            WindowEvent::DroppedFile(path) => self.load_path(&path),
            WindowEvent::KeyboardInput { event, .. } => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    let pressed = event.state == ElementState::Pressed;
                    if pressed
                        && !event.repeat
                        && !egui_wants
                        && let Some(flow) = self.key_action(code)
                    {
                        return Ok(flow);
                    }
                    // Releases always count, so a key let go over the panel does not stick.
                    if !pressed || !egui_wants {
                        self.input.key(code, pressed, Instant::now());
                    }
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Right, .. } => {
                let on = state == ElementState::Pressed && !self.pointer_on_ui();
                if on != self.input.looking {
                    self.input.set_looking(on);
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                let grab = state == ElementState::Pressed && !self.pointer_on_ui() && self.panel.compare.on;
                if self.dragging_divider && !grab {
                    log::info!("compare divider: {:.2}", self.panel.compare.choice.divider);
                }
                self.dragging_divider = grab;
                self.drag_divider();
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = (position.x, position.y);
                self.drag_divider();
                self.input.cursor(&mut self.camera, position.x, position.y);
            }
            WindowEvent::MouseWheel { delta, .. } if !self.pointer_on_ui() => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom(steps);
                log::info!("field of view: {:.1}°", self.camera.fov_y.to_degrees());
            }
            WindowEvent::RedrawRequested => return self.redraw(),
            _ => {}
        }
        Ok(Flow::Continue)
    }

    /// Whether the cursor is on the panel or on one of egui's popups, where the mouse's
    /// buttons and wheel are the panel's. Judged from where the cursor is now, not from where
    /// egui last saw it: under a slow frame, that is a frame old.
    fn pointer_on_ui(&self) -> bool {
        let (x, y) = (self.cursor.0 as f32, self.cursor.1 as f32);
        let ppp = self.overlay.ctx.pixels_per_point();
        let popup = self.overlay.ctx.layer_id_at(egui::pos2(x / ppp, y / ppp));
        self.panel.area.is_some_and(|a| a.contains(egui::pos2(x, y)))
            || popup.is_some_and(|l| l.order != egui::Order::Background)
    }

    /// While the left button is held in compare mode, the divider follows the cursor.
    pub(super) fn drag_divider(&mut self) {
        if self.dragging_divider {
            let width = f64::from(self.surface.config.width.max(1));
            self.panel.compare.choice.divider = (self.cursor.0 / width).clamp(0.0, 1.0) as f32;
        }
    }

    /// Keys that act once per press.
    pub(super) fn key_action(&mut self, code: KeyCode) -> Option<Flow> {
        let technique = digit(code).and_then(SurfaceDetail::by_key);
        if let Some(t) = technique {
            let info = techniques::info(t);
            if self.scene.mesh.has_uvs || !info.needs_uvs {
                self.settings.detail = t;
                log::info!("technique: {}", info.name);
            } else {
                log::warn!("technique {} needs texture coordinates, which this model lacks", info.name);
            }
        }
        match code {
            KeyCode::Escape => {
                log::info!("Esc: quit");
                return Some(Flow::Exit);
            }
            KeyCode::F1 => {
                self.panel.visible = !self.panel.visible;
                log::info!("panel: {}", if self.panel.visible { "shown" } else { "hidden" });
            }
            KeyCode::F12 => self.schedule.request_screenshot(),
            KeyCode::KeyT => self.error_view.toggle(),
            KeyCode::KeyR if self.recorder.is_some() => self.stop_recording(),
            KeyCode::KeyR => {
                self.recorder = Some(crate::scene::path::PathRecorder::start());
                log::info!("recording the camera path (R stops)");
            }
            KeyCode::KeyC => self.panel.compare.toggle(),
            KeyCode::KeyL => {
                self.settings.lighting = crate::render::pipelines::lighting::next(self.settings.lighting);
                log::info!(
                    "lighting: {}",
                    crate::render::pipelines::lighting::LightingInfo::of(self.settings.lighting).name
                );
            }
            _ => {}
        }
        None
    }
}

impl Viewer {
    /// Ends a recording, if one runs, into the first free `tessera-path-NNNN.json` of the
    /// working folder; a failure to write is logged, and the viewer goes on.
    pub(super) fn stop_recording(&mut self) {
        let Some(recorder) = self.recorder.take() else { return };
        let path = recorder.finish();
        if path.frames.is_empty() {
            log::info!("camera path: no frame was drawn while recording; nothing written");
            return;
        }
        match path.save_new(std::path::Path::new(".")) {
            Ok(file) => log::info!("camera path: {} frames written to {}", path.frames.len(), file.display()),
            Err(e) => log::error!("camera path not saved: {e:#}"),
        }
    }
}

/// The number a digit key (top row or keypad) stands for.
pub(super) fn digit(code: KeyCode) -> Option<u8> {
    use KeyCode::*;
    let keys = [Digit0, Digit1, Digit2, Digit3, Digit4, Digit5, Digit6, Digit7, Digit8, Digit9];
    let pad = [Numpad0, Numpad1, Numpad2, Numpad3, Numpad4, Numpad5, Numpad6, Numpad7, Numpad8, Numpad9];
    keys.iter().chain(&pad).position(|&k| k == code).map(|i| (i % 10) as u8)
}

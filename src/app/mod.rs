//! The viewer: a winit window, the egui panel and input. Drawing is the renderer's; this module
//! only turns events into camera moves and settings, and hands frames to the renderer.

pub mod drop;
pub mod input;
mod overlay;
mod schedule;
mod surface;
pub mod ui;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::gpu::{GpuContext, PendingReadback};
use crate::output::refuse_overwrite;
use crate::render::compare::Split;
use crate::render::load::SceneSetup;
use crate::render::techniques;
use crate::render::{FrameExtras, FrameStats, FrameTargets, GpuScene, Offscreen, Renderer, WireframeMode};
use crate::scene::camera::Camera;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail};
use input::FlyInput;
use overlay::Overlay;
use schedule::Schedule;
pub use schedule::next_screenshot_path;
use surface::WindowSurface;
use ui::{PanelAction, PanelInfo, PanelState};

const SHADER_POLL: Duration = Duration::from_millis(500);

/// What the viewer opens with.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    pub setup: SceneSetup,
    /// Run this many frames, then exit.
    pub frames: Option<u64>,
    /// With `frames`: save the last frame (panel included) to this PNG.
    pub screenshot: Option<PathBuf>,
    /// Overwrite an existing `screenshot`.
    pub force: bool,
    /// Start with the panel hidden.
    pub no_panel: bool,
}

pub fn run(args: ViewerOptions) -> Result<()> {
    if let Some(path) = &args.screenshot {
        refuse_overwrite(path, args.force)?;
    }
    // Load the scene before opening a window, so bad input fails fast and without one.
    let settings = args.setup.settings;
    let scene = Scene::load(&args.setup.spec)?;
    let faults = surface::faults_from_env()?;
    crate::render::check_scene_fits(&scene, Some(settings.detail), args.setup.vt.is_some())?;
    require_display()?;
    let event_loop = EventLoop::new().map_err(|e| anyhow!("cannot open a window: {}", without_source_location(&e)))?;
    let mut app = App { args, pending: Some((scene, settings, faults)), viewer: None, error: None };
    event_loop.run_app(&mut app).map_err(|e| anyhow!("the event loop failed: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    args: ViewerOptions,
    /// What the viewer opens with, until the event loop makes its window.
    pending: Option<(Scene, RenderSettings, surface::SurfaceFaults)>,
    viewer: Option<Viewer>,
    error: Option<anyhow::Error>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        let Some((scene, settings, faults)) = self.pending.take() else {
            return;
        };
        match Viewer::new(event_loop, &self.args, (scene, settings), faults) {
            Ok(v) => self.viewer = Some(v),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else {
            return;
        };
        match viewer.window_event(event) {
            Ok(Flow::Continue) => {}
            Ok(Flow::Exit) => event_loop.exit(),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        // While paused, the timer set below wakes the loop to look at the window again.
        if let (Some(v), winit::event::StartCause::ResumeTimeReached { .. }) = (&self.viewer, cause) {
            v.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(v) = &self.viewer else { return };
        if v.paused {
            // A minimised window is looked at ten times a second, not redrawn in a busy loop
            // (and never asked for a surface texture, which can block while it is unmapped).
            event_loop.set_control_flow(winit::event_loop::ControlFlow::wait_duration(PAUSED_POLL));
        } else {
            event_loop.set_control_flow(winit::event_loop::ControlFlow::Wait);
            v.window.request_redraw();
        }
    }
}

/// How often a paused (minimised) viewer checks whether its window is back.
const PAUSED_POLL: Duration = Duration::from_millis(100);

enum Flow {
    Continue,
    Exit,
}

struct Viewer {
    window: Arc<Window>,
    surface: WindowSurface,
    gpu: GpuContext,
    renderer: Renderer,
    scene: Scene,
    gpu_scene: GpuScene,
    targets: FrameTargets,
    overlay: Overlay,
    panel: PanelState,
    settings: RenderSettings,
    camera: Camera,
    input: FlyInput,
    last_frame: Instant,
    last_shader_poll: Instant,
    last_stats: FrameStats,
    /// The cursor's last column, in physical pixels.
    cursor_x: f64,
    /// The left button grabbed compare mode's divider.
    dragging_divider: bool,
    /// The technique's fallback on this scene, as last logged (`GpuScene::fallback_note`), and
    /// the technique it was found for (`None` once the scene changes).
    fallback: Option<String>,
    fallback_for: Option<SurfaceDetail>,
    schedule: Schedule,
    facts: PanelFacts,
    vt: VtChoice,
    /// Rendering is paused while the window is minimised (or has no area).
    paused: bool,
}

impl Viewer {
    fn new(
        event_loop: &ActiveEventLoop,
        args: &ViewerOptions,
        (scene, settings): (Scene, RenderSettings),
        faults: surface::SurfaceFaults,
    ) -> Result<Self> {
        let attrs = Window::default_attributes()
            .with_title("tessera")
            .with_inner_size(winit::dpi::PhysicalSize::new(args.setup.width, args.setup.height));
        let window = Arc::new(event_loop.create_window(attrs).context("cannot create the window")?);
        let (gpu, surface) = match Self::gpu_for_window(&window, false) {
            Err(_) if std::env::var_os("WGPU_BACKEND").is_none() => Self::gpu_for_window(&window, true)?,
            r => r?,
        };
        let surface = WindowSurface::new(window.clone(), surface, &gpu, args.setup.renderer.msaa, faults)?;
        let (scene_format, format) = (surface.scene_format, surface.config.format);
        let renderer = Renderer::new(&gpu, args.setup.renderer_config(scene_format))?;
        let vt = args.setup.vt;
        let gpu_scene = crate::render::upload_scene(&gpu, &renderer, &scene, vt)?;
        let targets = FrameTargets::new(&gpu.device, &renderer, surface.config.width, surface.config.height);

        let overlay = Overlay::new(&window, &gpu.device, format, &gpu_scene);
        log::info!(
            "viewer: {}×{} {:?}; screenshots {}",
            surface.config.width,
            surface.config.height,
            format,
            if surface.copyable { "copy the presented frame" } else { "draw their frame offscreen" }
        );
        gpu.check_errors()?;
        Ok(Self {
            window,
            surface,
            renderer,
            gpu_scene,
            targets,
            overlay,
            panel: PanelState::new(!args.no_panel, input::DEFAULT_SPEED, args.setup.compare),
            settings,
            camera: scene.spec.model.default_camera(),
            input: FlyInput::default(),
            last_frame: Instant::now(),
            last_shader_poll: Instant::now(),
            last_stats: FrameStats::default(),
            cursor_x: 0.0,
            dragging_divider: false,
            fallback: None,
            fallback_for: None,
            schedule: Schedule::new(args.frames, args.screenshot.clone()),
            facts: PanelFacts::new(&gpu, &scene),
            paused: false,
            vt: VtChoice { current: vt, default: vt.unwrap_or_default() },
            gpu,
            scene,
        })
    }

    fn gpu_for_window(window: &Arc<Window>, gl: bool) -> Result<(GpuContext, wgpu::Surface<'static>)> {
        let instance = GpuContext::instance(gl);
        let surface = instance.create_surface(window.clone()).context("cannot create a GPU surface for the window")?;
        let gpu = GpuContext::with_instance(instance, Some(&surface))?;
        Ok((gpu, surface))
    }

    fn window_event(&mut self, event: WindowEvent) -> Result<Flow> {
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
                        self.input.key(code, pressed);
                    }
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Right, .. } => {
                let on = state == ElementState::Pressed && !egui_wants;
                if on != self.input.looking {
                    self.input.set_looking(on);
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                let grab = state == ElementState::Pressed && !egui_wants && self.panel.compare.on;
                if self.dragging_divider && !grab {
                    log::info!("compare divider: {:.2}", self.panel.compare.choice.divider);
                }
                self.dragging_divider = grab;
                self.drag_divider();
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor_x = position.x;
                self.drag_divider();
                self.input.cursor(&mut self.camera, position.x, position.y);
            }
            WindowEvent::MouseWheel { delta, .. } if !egui_wants => {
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

    /// While the left button is held in compare mode, the divider follows the cursor.
    fn drag_divider(&mut self) {
        if self.dragging_divider {
            let width = f64::from(self.surface.config.width.max(1));
            self.panel.compare.choice.divider = (self.cursor_x / width).clamp(0.0, 1.0) as f32;
        }
    }

    /// Keys that act once per press.
    fn key_action(&mut self, code: KeyCode) -> Option<Flow> {
        let technique = match code {
            KeyCode::Digit1 => Some(SurfaceDetail::Flat),
            KeyCode::Digit2 => Some(SurfaceDetail::NormalMap),
            KeyCode::Digit3 => Some(SurfaceDetail::Displacement),
            KeyCode::Digit4 => Some(SurfaceDetail::Bump),
            KeyCode::Digit5 => Some(SurfaceDetail::Parallax),
            KeyCode::Digit6 => Some(SurfaceDetail::SteepParallax),
            KeyCode::Digit7 => Some(SurfaceDetail::Pom),
            KeyCode::Digit8 => Some(SurfaceDetail::PomShadow),
            _ => None,
        };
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
            KeyCode::KeyC => self.panel.compare.toggle(),
            KeyCode::KeyL => {
                self.settings.lighting = crate::render::lighting::next(self.settings.lighting);
                log::info!("lighting: {}", crate::render::lighting::LightingInfo::of(self.settings.lighting).name);
            }
            _ => {}
        }
        None
    }

    fn resize(&mut self, width: u32, height: u32) {
        if !self.surface.resize(&self.gpu.device, width, height) {
            return;
        }
        self.targets = FrameTargets::new(&self.gpu.device, &self.renderer, width, height);
        log::debug!("window resized to {width}×{height}");
    }

    fn apply(&mut self, action: PanelAction) {
        let mut spec = self.scene.spec.clone();
        let mut vt = self.vt.current;
        match action {
            PanelAction::ResetCamera => {
                let fov = self.camera.fov_y;
                self.camera = Camera { fov_y: fov, ..self.scene.spec.model.default_camera() };
                log::info!("camera reset");
                return;
            }
            PanelAction::LoadPath(path) => {
                self.load_path(std::path::Path::new(&path));
                return;
            }
            PanelAction::LoadModel(name) => spec.model = ModelChoice::parse(&name),
            PanelAction::LoadMaterial(m) => spec.material = m,
            PanelAction::VirtualTextures(on) => {
                vt = on.then_some(self.vt.default);
                log::info!("virtual texture: {}", if on { "on" } else { "off" });
            }
        }
        self.load_scene(spec, vt);
    }

    /// A path dropped on the window or typed into the panel (`drop::scene_with_path`): loaded
    /// as the panel's choices are, and kept in the panel's list of this run's paths.
    fn load_path(&mut self, path: &std::path::Path) {
        match drop::scene_with_path(&self.scene.spec, path) {
            Ok((spec, replaced)) => {
                log::info!("{}: loading it as the {}", path.display(), replaced.label());
                if self.load_scene(spec, self.vt.current) {
                    self.panel.remember_path(&path.display().to_string());
                }
            }
            Err(e) => {
                log::error!("{e:#}");
                self.panel.error = Some(format!("{e:#}"));
            }
        }
    }

    /// Replaces the scene, or keeps it and shows the error in the panel: nothing changes
    /// unless the new scene loads and uploads. Returns whether it loaded.
    fn load_scene(&mut self, spec: SceneSpec, vt: Option<crate::render::vt_gpu::VtConfig>) -> bool {
        log::info!(
            "loading model {} with material {}",
            spec.model.label(),
            spec.material.as_deref().unwrap_or("(from the MTL)")
        );
        let (scene, gpu_scene) = match crate::render::load_scene(&self.gpu, &self.renderer, &spec, vt, None) {
            Ok(loaded) => loaded,
            Err(e) => {
                log::error!("{e:#}");
                self.panel.error = Some(format!("{e:#}"));
                return false;
            }
        };
        if !scene.mesh.has_uvs && techniques::info(self.settings.detail).needs_uvs {
            self.settings.detail = SurfaceDetail::Flat;
            log::warn!("the model has no texture coordinates: switched to Blinn-Phong");
        }
        self.vt.current = vt;
        self.gpu_scene = gpu_scene;
        self.overlay.show_scene(&self.gpu.device, &self.gpu_scene);
        self.facts.notes = scene.notes();
        self.scene = scene;
        self.fallback_for = None;
        self.panel.error = None;
        true
    }

    fn redraw(&mut self) -> Result<Flow> {
        let now = Instant::now();
        let dt = (now - self.last_frame).as_secs_f32().min(0.25);
        self.last_frame = now;
        self.panel.push_frame_time(dt * 1000.0);
        self.input.fly(&mut self.camera, self.panel.speed, dt);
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
            self.gpu.check_errors()?;
            log::info!("{} frames done", self.schedule.frames());
            return Ok(Flow::Exit);
        }
        Ok(Flow::Continue)
    }

    /// Logs the technique's fallback once, when it starts (a technique or scene change).
    fn note_fallback(&mut self) {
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
    fn run_panel(&mut self, now: Instant) -> PanelFrame {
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
        let info = PanelInfo {
            adapter: &self.facts.adapter,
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
        };
        let mut actions = Vec::new();
        let (panel, settings, camera) = (&mut self.panel, &mut self.settings, &mut self.camera);
        let full = self.overlay.ctx.run_ui(raw_input, |ui| {
            if panel.visible {
                actions = ui::panel(ui, panel, settings, camera, &info);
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
    fn pause_while_hidden(&mut self) -> bool {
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
    fn draw_and_present(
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
        let (camera, settings) = (&self.camera, &self.settings);
        let gpu_scene = &mut self.gpu_scene;
        self.last_stats = if self.panel.compare.on {
            let choice = self.panel.compare.choice;
            let right = choice.right.apply(settings);
            let split = Split { left: settings, right: &right, divider: choice.divider };
            self.renderer.draw_split(&self.gpu, gpu_scene, (targets, &view), camera, split, extras)?[0]
        } else {
            self.renderer.draw_frame(&self.gpu, gpu_scene, (targets, &view), (camera, settings), extras)?
        };
        self.note_fallback();
        if offscreen.is_none() {
            self.surface.present(&self.gpu, frame);
        }
        readback.map(|r| r.finish(&self.gpu.device)).transpose()
    }
}

/// What the panel asked for in one frame, and what egui draws.
struct PanelFrame {
    actions: Vec<PanelAction>,
    paint_jobs: Vec<egui::ClippedPrimitive>,
    screen: egui_wgpu::ScreenDescriptor,
    /// Its textures: those set were uploaded; those to free go after the frame.
    textures: egui::TexturesDelta,
}

/// What the panel shows that changes only with the scene.
struct PanelFacts {
    adapter: String,
    bundled_materials: Vec<String>,
    /// The scene's warnings, made when it loads.
    notes: Vec<String>,
}

impl PanelFacts {
    fn new(gpu: &GpuContext, scene: &Scene) -> Self {
        let mut bundled_materials = crate::assets::bundled_material_names();
        bundled_materials.push(crate::scene::DEFAULT_SCENE_MATERIAL.to_string());
        bundled_materials.push(crate::scene::DEFAULT_TERRAIN_MATERIAL.to_string());
        Self { adapter: gpu.adapter_name(), bundled_materials, notes: scene.notes() }
    }
}

/// The virtual texture's settings, and those the panel's switch turns it on with.
struct VtChoice {
    /// `None` while materials are plain textures.
    current: Option<crate::render::vt_gpu::VtConfig>,
    default: crate::render::vt_gpu::VtConfig,
}

/// Fails in plain words where no display server is named, before winit tries one.
fn require_display() -> Result<()> {
    let set = |name| std::env::var_os(name).is_some_and(|v| !v.is_empty());
    if cfg!(all(unix, not(target_os = "macos"))) && !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
        anyhow::bail!(
            "no display: neither DISPLAY nor WAYLAND_DISPLAY is set; `tessera render` draws a frame without one"
        );
    }
    Ok(())
}

/// winit's OS errors begin with the source file and line that raised them (`os error at
/// PATH:LINE: ...`): the user gets what follows.
fn without_source_location(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let Some(at) = text.find(".rs:") else { return text };
    let rest = text[at + 4..].trim_start_matches(|c: char| c.is_ascii_digit());
    rest.trim_start_matches(':').trim().to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_winit_error_loses_its_source_location() {
        let e = "os error at /home/u/.cargo/registry/src/i/winit-0.30.13/src/platform_impl/linux/mod.rs:765: failed to open display";
        assert_eq!(super::without_source_location(&e), "failed to open display");
        assert_eq!(super::without_source_location(&"no location here"), "no location here");
    }
}

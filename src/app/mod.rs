//! The viewer: a winit window, the egui panel and input. Drawing is the renderer's; this module
//! only turns events into camera moves and settings, and hands frames to the renderer.

pub mod drop;
mod error_view;
mod events;
mod governor;
pub mod input;
mod overlay;
mod redraw;

use redraw::PanelFacts;
mod schedule;
mod slow;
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
use crate::render::load::SceneSetup;
use crate::render::pipelines::techniques;
use crate::render::record::compare::Split;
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
/// How often a frame in flight is looked at, to be presented once its work is done.
const IN_FLIGHT_POLL: Duration = Duration::from_millis(2);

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
    /// Start with the error view on.
    pub error_view: bool,
    /// The frame-time governor's target in milliseconds; 0: off.
    pub frame_target_ms: f32,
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
            Ok(Flow::Exit) => {
                // A flight being recorded is kept, however the viewer is left.
                viewer.stop_recording();
                event_loop.exit();
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        // While paused, the timer set below wakes the loop to look at the window again.
        if let (Some(v), winit::event::StartCause::ResumeTimeReached { .. }) = (&self.viewer, cause)
            && v.paused
        {
            v.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(v) = &mut self.viewer else { return };
        if v.paused {
            // A minimised window is looked at ten times a second, not redrawn in a busy loop
            // (and never asked for a surface texture, which can block while it is unmapped).
            event_loop.set_control_flow(winit::event_loop::ControlFlow::wait_duration(PAUSED_POLL));
        } else if v.surface.try_present(&v.gpu) {
            event_loop.set_control_flow(winit::event_loop::ControlFlow::Wait);
            v.window.request_redraw();
        } else {
            // The frame in flight is looked at again soon; events wake the loop before that.
            event_loop.set_control_flow(winit::event_loop::ControlFlow::wait_duration(IN_FLIGHT_POLL));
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
    /// The cursor's last position in the window, in physical pixels.
    cursor: (f64, f64),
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
    /// Coarsens the settings drawn when frames run over their target (`None`: off).
    governor: Option<governor::Governor>,
    /// The 3D view's targets at the governor's render scale, made when the scale changes.
    scaled: Option<crate::render::record::upscale::ScaledTarget>,
    /// The camera path being recorded (`R`), saved when it stops.
    recorder: Option<crate::scene::path::PathRecorder>,
    /// The FLIP map against the truth (`T`).
    error_view: error_view::ErrorView,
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
        let (gpu, surface) = GpuContext::first_that_serves(args.setup.backend, |backends| {
            Self::gpu_for_window(&window, Box::new(event_loop.owned_display_handle()), backends)
        })?;
        let surface = WindowSurface::new(window.clone(), surface, &gpu, args.setup.renderer.msaa, faults)?;
        let (scene_format, format) = (surface.scene_format, surface.config.format);
        let renderer = Renderer::new(&gpu, args.setup.renderer_config(scene_format))?;
        let vt = args.setup.vt;
        let gpu_scene = crate::render::upload_scene(&gpu, &renderer, &scene, vt)?;
        let targets = renderer.frame_targets(&gpu.device, surface.config.width, surface.config.height);

        let overlay = Overlay::new(&window, &gpu.device, format, &gpu_scene);
        log::info!(
            "viewer: {}×{} {:?}; screenshots {}",
            surface.config.width,
            surface.config.height,
            format,
            if surface.copyable { "copy the presented frame" } else { "draw their frame offscreen" }
        );
        gpu.check_errors()?;
        let workarounds = renderer.workarounds.iter().cloned().chain(surface.workaround.clone()).collect();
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
            cursor: (0.0, 0.0),
            dragging_divider: false,
            fallback: None,
            fallback_for: None,
            schedule: Schedule::new(args.frames, args.screenshot.clone()),
            facts: PanelFacts::new(&gpu, &scene, workarounds),
            paused: false,
            governor: governor::Governor::new(args.frame_target_ms),
            scaled: None,
            recorder: None,
            error_view: error_view::ErrorView::new(args.error_view),
            vt: VtChoice { current: vt, default: vt.unwrap_or_default() },
            gpu,
            scene,
        })
    }

    fn gpu_for_window(
        window: &Arc<Window>,
        display: Box<dyn wgpu::wgt::WgpuHasDisplayHandle>,
        backends: wgpu::Backends,
    ) -> Result<(GpuContext, wgpu::Surface<'static>)> {
        let instance = GpuContext::instance(backends, Some(display));
        let surface = instance.create_surface(window.clone()).context("cannot create a GPU surface for the window")?;
        let gpu = GpuContext::with_instance(instance, Some(&surface))?;
        Ok((gpu, surface))
    }

    fn resize(&mut self, width: u32, height: u32) {
        if !self.surface.resize(&self.gpu, width, height) {
            return;
        }
        self.targets = self.renderer.frame_targets(&self.gpu.device, width, height);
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
            PanelAction::ToggleErrorView => {
                self.error_view.toggle();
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
    fn load_scene(&mut self, spec: SceneSpec, vt: Option<crate::render::materials::virtual_texture::VtConfig>) -> bool {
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
            self.settings.detail = SurfaceDetail::BlinnPhong;
            log::warn!("the model has no texture coordinates: switched to Blinn-Phong");
        }
        self.vt.current = vt;
        self.gpu_scene = gpu_scene;
        self.overlay.show_scene(&self.gpu.device, &self.gpu_scene);
        self.facts.notes = scene.notes();
        self.scene = scene;
        self.fallback_for = None;
        self.panel.error = None;
        self.error_view.forget();
        true
    }
}

/// The virtual texture's settings, and those the panel's switch turns it on with.
struct VtChoice {
    /// `None` while materials are plain textures.
    current: Option<crate::render::materials::virtual_texture::VtConfig>,
    default: crate::render::materials::virtual_texture::VtConfig,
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

    #[test]
    fn digit_keys_select_the_table_s_techniques() {
        use crate::settings::SurfaceDetail;
        use winit::keyboard::KeyCode;
        assert_eq!(
            super::events::digit(KeyCode::Digit3).and_then(SurfaceDetail::by_key),
            Some(SurfaceDetail::Displacement)
        );
        assert_eq!(
            super::events::digit(KeyCode::Numpad8).and_then(SurfaceDetail::by_key),
            Some(SurfaceDetail::PomShadow)
        );
        assert_eq!(super::events::digit(KeyCode::Digit0), Some(0));
        assert_eq!(super::events::digit(KeyCode::KeyW), None);
    }
}

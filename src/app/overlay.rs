//! The egui panel's plumbing: its context, winit state and wgpu renderer, the scale it draws
//! at, and the pictures it shows of the first virtual material (its colour cache and its page
//! table).

use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::window::Window;

use crate::render::GpuScene;

/// How often the panel's page-table picture is redrawn (a 131072² texture has 1.4 M entries).
const TABLE_IMAGE_PERIOD: Duration = Duration::from_millis(250);
/// The widest the page-table picture is, in pixels; larger tables are shown in squares.
const TABLE_IMAGE_WIDTH: u32 = 512;

pub struct Overlay {
    pub ctx: egui::Context,
    pub state: egui_winit::State,
    pub renderer: egui_wgpu::Renderer,
    /// egui's pixels per point in the last frame, to log when the scale factor moves it.
    panel_scale: f32,
    /// The scale factor the last ScaleFactorChanged event gave.
    pub scale_factor: f64,
    /// The first virtual material's colour cache, registered with egui for the panel.
    pub cache_image: Option<egui::TextureId>,
    /// Its page table as a picture, redrawn every `TABLE_IMAGE_PERIOD` while the panel shows.
    table_image: Option<egui::TextureHandle>,
    table_image_at: Instant,
}

impl Overlay {
    /// The panel for a window whose surface has `format`, showing `scene`'s pictures.
    pub fn new(window: &Arc<Window>, device: &wgpu::Device, format: wgpu::TextureFormat, scene: &GpuScene) -> Self {
        let ctx = egui::Context::default();
        ctx.set_fonts(panel_fonts());
        // The zoom factor follows the window's scale factor (`follow_scale_factor`).
        ctx.options_mut(|o| o.zoom_with_keyboard = false);
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(device.limits().max_texture_dimension_2d as usize),
        );
        let renderer = egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
        let mut overlay = Self {
            ctx,
            state,
            renderer,
            panel_scale: 0.0,
            scale_factor: window.scale_factor(),
            cache_image: None,
            table_image: None,
            table_image_at: Instant::now(),
        };
        overlay.show_scene(device, scene);
        overlay
    }

    /// Registers the colour cache of `scene`'s first virtual material (freeing the last one's),
    /// and drops the page-table picture of the scene before.
    pub fn show_scene(&mut self, device: &wgpu::Device, scene: &GpuScene) {
        if let Some(id) = self.cache_image.take() {
            self.renderer.free_texture(&id);
        }
        self.table_image = None;
        self.cache_image = scene
            .virtual_materials
            .first()
            .map(|vm| self.renderer.register_native_texture(device, &vm.color_cache_view(), wgpu::FilterMode::Linear));
    }

    /// Redraws the page-table picture of the first virtual material when it is due; returns
    /// it for the panel.
    pub fn table_image(
        &mut self,
        scene: &GpuScene,
        panel_visible: bool,
        now: Instant,
    ) -> Option<(egui::TextureId, egui::Vec2)> {
        let Some(vm) = scene.virtual_materials.first() else {
            self.table_image = None;
            return None;
        };
        let due = self.table_image.is_none() || now - self.table_image_at >= TABLE_IMAGE_PERIOD;
        if panel_visible && due {
            self.table_image_at = now;
            let t = vm.table_image(TABLE_IMAGE_WIDTH);
            let image = egui::ColorImage::from_rgba_unmultiplied([t.width as usize, t.height as usize], &t.rgba);
            match &mut self.table_image {
                Some(handle) => handle.set(image, egui::TextureOptions::NEAREST),
                None => {
                    self.table_image =
                        Some(self.ctx.load_texture("vt page table", image, egui::TextureOptions::NEAREST))
                }
            }
        }
        self.table_image.as_ref().map(|t| (t.id(), t.resolution_vec2()))
    }

    /// winit's X11 backend announces a new scale factor (a changed Xft/DPI) in its event but
    /// keeps the old one in `Window::scale_factor` until the window next moves, and egui-winit
    /// reads the latter for the panel's scale and for pointer positions alike. egui's zoom
    /// factor makes up the difference, which keeps both right, and returns to 1 once winit
    /// catches up.
    pub fn follow_scale_factor(&self, window: &Window) {
        let zoom = (self.scale_factor / window.scale_factor()) as f32;
        if zoom.is_finite() && zoom > 0.0 && zoom != self.ctx.zoom_factor() {
            self.ctx.set_zoom_factor(zoom);
        }
    }

    /// Logs the panel's pixels per point when they change.
    pub fn note_scale(&mut self, pixels_per_point: f32) {
        if pixels_per_point != self.panel_scale {
            self.panel_scale = pixels_per_point;
            log::info!("panel scale: {pixels_per_point} pixels per point");
        }
    }

    /// The panel's pass: drawn over the scene, into the frame's plain (non-sRGB) view.
    pub fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        jobs: &[egui::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) {
        let mut pass = crate::render::base::pipeline::begin_overlay_pass(encoder, view, "egui").forget_lifetime();
        self.renderer.render(&mut pass, jobs, screen);
    }
}

/// egui's usual fonts (Ubuntu Light for text, Hack for numbers), taken from the font crate
/// directly because egui's own font feature does not resolve here.
fn panel_fonts() -> egui::FontDefinitions {
    let mut fonts = egui::FontDefinitions::empty();
    for (name, data) in
        [("Ubuntu-Light", epaint_default_fonts::UBUNTU_LIGHT), ("Hack", epaint_default_fonts::HACK_REGULAR)]
    {
        fonts.font_data.insert(name.to_string(), Arc::new(egui::FontData::from_static(data)));
    }
    fonts.families.insert(egui::FontFamily::Proportional, vec!["Ubuntu-Light".into()]);
    fonts.families.insert(egui::FontFamily::Monospace, vec!["Hack".into(), "Ubuntu-Light".into()]);
    fonts
}

//! The viewer's error view (`T`): the FLIP map of the frame against the geometric truth
//! (`quality`: displacement at uniform level 64, drawn at twice the size and box-filtered
//! down), drawn over the 3D view with its colour scale. The truth costs many frames' time on a
//! slow adapter, so it is drawn once the camera has stopped, and again only when the view or
//! the settings change.

use std::time::{Duration, Instant};

use anyhow::Result;

use crate::gpu::GpuContext;
use crate::render::{GpuScene, Offscreen, Renderer};
use crate::scene::camera::Camera;
use crate::settings::RenderSettings;

/// How long the camera must stay put before the truth is drawn.
const STILL: Duration = Duration::from_millis(400);

/// The colour scale's steps, from the magma table the map is coloured with: made once, not
/// in every frame that draws the legend.
static LEGEND: std::sync::LazyLock<Vec<egui::Color32>> = std::sync::LazyLock::new(|| {
    let lut = nv_flip::magma_lut().to_vec();
    let steps = 32;
    (0..steps)
        .map(|k| {
            let i = (k * 255 / (steps - 1)) * 3;
            egui::Color32::from_rgb(lut[i], lut[i + 1], lut[i + 2])
        })
        .collect()
});

/// What a map was made from: a view, its settings and the frame's size.
type Made = (Camera, RenderSettings, (u32, u32));

pub struct ErrorView {
    pub on: bool,
    /// The last view seen, and since when it has not moved.
    last: Option<Made>,
    still_since: Instant,
    /// The map on show, what it was made from, and its mean over the model.
    map: Option<(egui::TextureHandle, Made, f32)>,
}

/// What `ErrorView::update` draws with.
pub struct Frame<'a> {
    pub gpu: &'a GpuContext,
    pub renderer: &'a mut Renderer,
    pub scene: &'a mut GpuScene,
    pub ctx: &'a egui::Context,
}

impl ErrorView {
    pub fn new(on: bool) -> Self {
        Self { on, last: None, still_since: Instant::now(), map: None }
    }

    pub fn toggle(&mut self) {
        self.on = !self.on;
        log::info!(
            "error view: {}",
            if self.on { "on (the FLIP map against the truth, once the camera stops)" } else { "off" }
        );
    }

    /// Drops the map: the scene it was made of is gone.
    pub fn forget(&mut self) {
        self.map = None;
    }

    /// The map and its mean where it shows this view; `None` while the view has moved since.
    pub fn current(&self) -> Option<(&egui::TextureHandle, f32)> {
        let (texture, made, mean) = self.map.as_ref()?;
        (self.on && self.last.as_ref() == Some(made)).then_some((texture, *mean))
    }

    /// Follows the view; once it has been still for [`STILL`] and its map is missing, draws
    /// the frame and the truth offscreen and makes the map, and says so.
    pub fn update(&mut self, view: Made, frame: Frame) -> Result<bool> {
        if self.last.as_ref() != Some(&view) {
            self.last = Some(view);
            self.still_since = Instant::now();
        }
        let made = self.map.as_ref().is_some_and(|m| m.1 == view);
        if !self.on || made || self.still_since.elapsed() < STILL {
            return Ok(false);
        }
        let (camera, settings, (width, height)) = view;
        log::info!("error view: drawing the truth at {}×{}", 2 * width, 2 * height);
        let started = Instant::now();
        let (gpu, renderer, scene) = (frame.gpu, frame.renderer, frame.scene);
        let here = Offscreen::try_new(gpu, renderer, width, height)?;
        let (image, _) = here.render(gpu, renderer, scene, &camera, &settings)?;
        let twice = Offscreen::try_new(gpu, renderer, 2 * width, 2 * height)?;
        // No settling: the viewer's own frames stream the pages.
        let (truth, background) = crate::quality::draw_truth(gpu, renderer, scene, &twice, &camera, &settings, 0)?;
        gpu.check_errors()?;
        let errors = crate::quality::error_map(&truth, &image, background);
        let size = [width as usize, height as usize];
        let picture = egui::ColorImage::from_rgba_unmultiplied(size, &errors.map.rgba);
        let texture = frame.ctx.load_texture("FLIP map", picture, egui::TextureOptions::LINEAR);
        log::info!(
            "error view: mean FLIP {:.4} over the model against the truth ({:.1} s)",
            errors.mean,
            started.elapsed().as_secs_f64()
        );
        self.map = Some((texture, view, errors.mean));
        Ok(true)
    }
}

/// Draws `map` over the whole view with the colour scale and the mean in the bottom right
/// corner; called before the panel is shown, in the root's layer, so that the panel covers it.
pub fn paint(ui: &egui::Ui, map: &egui::TextureHandle, mean: f32) {
    let ctx = ui.ctx();
    let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    ui.painter().image(map.id(), ctx.content_rect(), uv, egui::Color32::WHITE);
    egui::Area::new(egui::Id::unique("FLIP legend")).anchor(egui::Align2::RIGHT_BOTTOM, [-12.0, -12.0]).show(
        ctx,
        |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.label(format!("FLIP against the truth: {mean:.4} mean over the model"));
                let (rect, _) = ui.allocate_exact_size(egui::vec2(220.0, 12.0), egui::Sense::hover());
                let x = |k: usize| rect.left() + rect.width() * k as f32 / LEGEND.len() as f32;
                for (k, &colour) in LEGEND.iter().enumerate() {
                    let cell =
                        egui::Rect::from_min_max(egui::pos2(x(k), rect.top()), egui::pos2(x(k + 1), rect.bottom()));
                    ui.painter().rect_filled(cell, 0.0, colour);
                }
                ui.horizontal(|ui| {
                    ui.small("0: the same");
                    ui.add_space(90.0);
                    ui.small("1: most different");
                });
            });
        },
    );
}

//! The egui side panel. It edits settings and the camera in place and returns the actions the
//! app must carry out (loading another model or material); every change is logged, as the
//! thesis echoed each action to its console.

use std::collections::VecDeque;

use egui::{Color32, Pos2, Stroke};

use crate::assets::models::BuiltinModel;
use crate::render::record::compare::{Side, SplitChoice};
use crate::scene::camera::{Camera, FOV_MAX_DEG, FOV_MIN_DEG};
use crate::settings::{Light, LightKind, MAX_LIGHTS, RenderSettings, SurfaceDetail, TessMode};
use crate::tess::MAX_LEVEL;

mod lights;
mod readouts;

use lights::light_section;
use readouts::{level_legend, stats_section, vt_section};

const HISTORY: usize = 240;

pub enum PanelAction {
    LoadModel(String),
    /// `None`: the OBJ's own MTL maps.
    LoadMaterial(Option<String>),
    ResetCamera,
    /// Reload the scene with its materials as virtual textures (true) or plain textures.
    VirtualTextures(bool),
    /// A model, material folder, page file or image to load (`app::drop::scene_with_path`).
    LoadPath(String),
    /// The error view (`T`) on or off.
    ToggleErrorView,
}

/// How many of this run's loaded paths the panel lists.
const RECENT_PATHS: usize = 8;

pub struct PanelState {
    pub visible: bool,
    /// Compare mode: the frame split, the right side drawn with its own choice.
    pub compare: CompareState,
    /// Recent frame times in milliseconds, oldest first.
    pub frame_times: VecDeque<f32>,
    pub speed: f32,
    pub error: Option<String>,
    /// The panel's path field.
    pub path: String,
    /// Paths loaded this run, newest first.
    pub recent: Vec<String>,
    /// Keep the frame-time governor's choice as it is.
    pub hold_governor: bool,
    /// Where the panel was drawn last, in physical pixels; `None` while it is hidden.
    pub area: Option<egui::Rect>,
}

impl PanelState {
    pub fn new(visible: bool, speed: f32, compare: Option<SplitChoice>) -> Self {
        let frame_times = VecDeque::with_capacity(HISTORY);
        let (path, recent) = (String::new(), Vec::new());
        let compare = CompareState::new(compare);
        Self { visible, compare, frame_times, speed, error: None, path, recent, hold_governor: false, area: None }
    }

    /// Puts `path` first in the list of this run's paths.
    pub fn remember_path(&mut self, path: &str) {
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_string());
        self.recent.truncate(RECENT_PATHS);
    }

    pub fn push_frame_time(&mut self, ms: f32) {
        if self.frame_times.len() == HISTORY {
            self.frame_times.pop_front();
        }
        self.frame_times.push_back(ms);
    }

    /// Mean over the last second or so of frames.
    pub fn mean_frame_ms(&self) -> f32 {
        let n = self.frame_times.len().min(60);
        if n == 0 {
            return 0.0;
        }
        self.frame_times.iter().rev().take(n).sum::<f32>() / n as f32
    }
}

/// Compare mode's switch, its right side and where the divider stands.
pub struct CompareState {
    pub on: bool,
    pub choice: SplitChoice,
}

impl CompareState {
    /// On with `choice`, or off with parallax occlusion mapping ready on the right.
    fn new(choice: Option<SplitChoice>) -> Self {
        let right = Side { lighting: Default::default(), detail: SurfaceDetail::Pom };
        Self { on: choice.is_some(), choice: choice.unwrap_or(SplitChoice { right, divider: 0.5 }) }
    }

    pub fn toggle(&mut self) {
        self.on = !self.on;
        log::info!("compare: {}", if self.on { "on" } else { "off" });
    }
}

/// What the panel shows but does not edit.
pub struct PanelInfo<'a> {
    pub adapter: &'a str,
    /// What the renderer and the surface do for want of the adapter's features.
    pub workarounds: &'a [String],
    pub stats: crate::render::FrameStats,
    pub gpu_times: crate::render::GpuTimes,
    pub msaa: u32,
    pub wireframe_by: &'a str,
    pub model: &'a str,
    /// `None` when the model's MTL maps are in use.
    pub material: Option<&'a str>,
    pub bundled_materials: &'a [String],
    pub notes: &'a [String],
    /// The technique is drawn as normal mapping on some material, and why.
    pub fallback: Option<&'a str>,
    /// Per material, when the scene reads them through virtual textures.
    pub vt: &'a [crate::render::materials::virtual_texture::VtStats],
    /// The first virtual material's colour cache as an egui image.
    pub cache_image: Option<egui::TextureId>,
    /// Its page table as a picture, with its size.
    pub table_image: Option<(egui::TextureId, egui::Vec2)>,
    /// The frame-time governor's choice in words, when it is on.
    pub governor: Option<&'a str>,
    /// Whether the governor has coarsened anything.
    pub governed: bool,
    /// The pixels a segment adaptive tessellation drew with (the governor's, where it chose).
    pub drawn_pixels: f32,
    /// While a camera path is recorded (`R`): its frames so far.
    pub recording: Option<usize>,
    /// The error view's mean FLIP over the model against the truth, while its map shows.
    pub error_flip: Option<f32>,
    /// Whether the error view is on (its map shows once the camera stops).
    pub error_view: bool,
}

pub fn panel(
    ui: &mut egui::Ui,
    state: &mut PanelState,
    settings: &mut RenderSettings,
    camera: &mut Camera,
    info: &PanelInfo,
) -> Vec<PanelAction> {
    let mut actions = Vec::new();
    let shown = egui::Panel::left("tessera-panel").resizable(false).default_size(250.0).show(ui, |ui| {
        // Above the scrolled sections, so that it stays in sight however far they scroll.
        ui.strong(status_line(state, settings, info));
        ui.separator();
        egui::ScrollArea::vertical().show(ui, |ui| {
            section(ui, "Technique", true, |ui| {
                technique_section(ui, settings);
                governor_row(ui, state, info);
            });
            section(ui, "Compare", false, |ui| {
                compare_section(ui, &mut state.compare);
                let mut on = info.error_view;
                let label = "Error view (T): FLIP against displacement at level 64";
                if ui.checkbox(&mut on, label).changed() {
                    actions.push(PanelAction::ToggleErrorView);
                }
            });
            section(ui, "Scene", true, |ui| scene_section(ui, state, info, &mut actions));
            section(ui, "Lights", false, |ui| light_section(ui, settings));
            section(ui, "Camera", false, |ui| camera_section(ui, state, camera, &mut actions));
            section(ui, "Virtual texture", false, |ui| vt_section(ui, info, settings, &mut actions));
            section(ui, "Stats", true, |ui| stats_section(ui, state, info));
            if let Some(e) = &state.error {
                ui.separator();
                ui.colored_label(Color32::from_rgb(255, 120, 100), e);
            }
        });
    });
    state.area = Some(shown.response.rect * ui.ctx().pixels_per_point());
    actions
}

/// One of the panel's sections, folded unless `open` (the common ones), so that the panel
/// fits a 720-pixel window with them open.
fn section(ui: &mut egui::Ui, title: &str, open: bool, body: impl FnOnce(&mut egui::Ui)) {
    egui::CollapsingHeader::new(title).default_open(open).show(ui, body);
}

/// The line the panel always shows on top: frame rate and time, triangles, technique and
/// lighting, the tessellation, and the virtual texture's LOD bias where it is raised.
pub fn status_line(state: &PanelState, settings: &RenderSettings, info: &PanelInfo) -> String {
    let ms = state.mean_frame_ms();
    let fps = if ms > 0.0 { 1000.0 / ms } else { 0.0 };
    let mut parts = vec![
        format!("{fps:.1} fps, {ms:.1} ms"),
        format!("{} triangles", info.stats.triangles),
        format!(
            "{}, {}",
            crate::render::pipelines::techniques::info(settings.detail).name,
            crate::render::pipelines::lighting::LightingInfo::of(settings.lighting).name
        ),
    ];
    match info.governor.filter(|_| info.governed) {
        // Its words name the pixels a segment it chose.
        Some(g) => parts.push(format!("governor: {g}")),
        None if info.stats.tess_adaptive => parts.push(format!("adaptive {:.2} px a segment", info.drawn_pixels)),
        None if info.stats.tess_level > 0 => parts.push(format!("level {}", info.stats.tess_level)),
        None => {}
    }
    let bias = info.vt.iter().map(|v| v.lod_bias).fold(0.0, f32::max);
    if bias > 0.0 {
        parts.push(format!("LOD bias {bias}"));
    }
    if let Some(flip) = info.error_flip {
        parts.push(format!("FLIP {flip:.4} against the truth"));
    }
    if let Some(n) = info.recording {
        parts.push(format!("recording path, {n} frames (R stops)"));
    }
    parts.join(" · ")
}

/// The frame-time governor's choice, and the switch that holds it.
fn governor_row(ui: &mut egui::Ui, state: &mut PanelState, info: &PanelInfo) {
    let Some(text) = info.governor else { return };
    ui.label(format!("Frame-time governor: {text}"));
    if ui.checkbox(&mut state.hold_governor, "hold the governor's choice").changed() {
        log::info!("governor held: {}", state.hold_governor);
    }
}

/// The sliders of the settings the current lighting model reads.
fn lighting_params(ui: &mut egui::Ui, settings: &mut RenderSettings) {
    use crate::render::pipelines::lighting::{LightingInfo, LightingParam};
    let r = &mut settings.reflectance;
    for param in LightingInfo::of(settings.lighting).params {
        let (value, range, label) = match param {
            LightingParam::SpecularPower => (&mut settings.specular_power, 1.0..=512.0, "specular power"),
            LightingParam::Roughness => (&mut r.roughness, crate::settings::MIN_ROUGHNESS..=1.0, "roughness"),
            LightingParam::FresnelF0 => (&mut r.fresnel_f0, 0.0..=1.0, "Fresnel f0"),
            LightingParam::DiffuseShare => (&mut r.diffuse_share, 0.0..=1.0, "diffuse share K"),
            LightingParam::Metallic => (&mut r.metallic, 0.0..=1.0, "metallic"),
        };
        let logarithmic = *param == LightingParam::SpecularPower;
        if ui.add(egui::Slider::new(value, range).logarithmic(logarithmic).text(label)).changed() {
            log::info!("{label}: {:.3}", *value);
        }
    }
}

fn technique_section(ui: &mut egui::Ui, settings: &mut RenderSettings) {
    ui.label(format!("Technique (keys {})", SurfaceDetail::key_range()));
    for t in SurfaceDetail::ALL {
        let info = crate::render::pipelines::techniques::info(t);
        if ui.radio_value(&mut settings.detail, t, info.label).changed() {
            log::info!("technique: {}", info.name);
        }
    }
    lighting_choice(ui, "lighting (L)", &mut settings.lighting, "lighting");
    for (value, label) in [
        (&mut settings.color_texture, "Colour texture"),
        (&mut settings.show_normals, "Show normals"),
        (&mut settings.wireframe, "Wireframe"),
    ] {
        if ui.checkbox(value, label).changed() {
            log::info!("{}: {}", label.to_lowercase(), if *value { "on" } else { "off" });
        }
    }
    lighting_params(ui, settings);
    let max_bias = crate::settings::MAX_LOD_BIAS;
    if ui.add(egui::Slider::new(&mut settings.lod_bias, -max_bias..=max_bias).text("texture LOD bias")).changed() {
        log::info!("texture LOD bias: {:.2}", settings.lod_bias);
    }
    let info = crate::render::pipelines::techniques::info(settings.detail);
    let tessellated = info.geometry == crate::render::pipelines::techniques::Geometry::Tessellated;
    ui.add_enabled_ui(tessellated, |ui| tessellation_controls(ui, settings));
    ui.add_enabled_ui(info.uses_height, |ui| {
        if ui.add(egui::Slider::new(&mut settings.displace_ratio, -0.5..=0.5).text("displace ratio")).changed() {
            log::info!("displace ratio: {:.3}", settings.displace_ratio);
        }
        if ui.add(egui::Slider::new(&mut settings.bump_scale, 0.0..=4.0).text("bump scale")).changed() {
            log::info!("bump scale: {:.2}", settings.bump_scale);
        }
    });
    ui.add_enabled_ui(tessellated, |ui| {
        if ui.checkbox(&mut settings.watertight, "Watertight (shared edges)").changed() {
            log::info!("watertight displacement: {}", if settings.watertight { "on" } else { "off (thesis: cracks)" });
        }
    });
}

/// A list of the lighting models; a choice is logged as `what: NAME`.
fn lighting_choice(ui: &mut egui::Ui, label: &str, model: &mut crate::settings::LightingModel, what: &str) {
    let current = crate::render::pipelines::lighting::LightingInfo::of(*model);
    egui::ComboBox::from_label(label).selected_text(current.label).show_ui(ui, |ui| {
        for m in crate::render::pipelines::lighting::all() {
            let info = crate::render::pipelines::lighting::LightingInfo::of(m);
            if ui.selectable_value(model, m, info.label).changed() {
                log::info!("{what}: {}", info.name);
            }
        }
    });
}

/// Compare mode: the right side's lighting model and technique (the left side is the
/// technique above), and the divider (also dragged with the left mouse button).
fn compare_section(ui: &mut egui::Ui, compare: &mut CompareState) {
    let mut on = compare.on;
    if ui.checkbox(&mut on, "Compare (C): split the frame").changed() {
        compare.toggle();
    }
    ui.add_enabled_ui(compare.on, |ui| {
        let right = &mut compare.choice.right;
        let technique = crate::render::pipelines::techniques::info(right.detail);
        egui::ComboBox::from_label("right: technique").selected_text(technique.label).show_ui(ui, |ui| {
            for t in SurfaceDetail::ALL {
                let info = crate::render::pipelines::techniques::info(t);
                if ui.selectable_value(&mut right.detail, t, info.label).changed() {
                    log::info!("compare, right side: {}", right.name());
                }
            }
        });
        lighting_choice(ui, "right: lighting", &mut right.lighting, "compare, right side's lighting");
        if ui.add(egui::Slider::new(&mut compare.choice.divider, 0.0..=1.0).text("divider")).changed() {
            log::info!("compare divider: {:.2}", compare.choice.divider);
        }
    });
}

/// Uniform or adaptive tessellation, and the chosen mode's controls.
fn tessellation_controls(ui: &mut egui::Ui, settings: &mut RenderSettings) {
    if ui.checkbox(&mut settings.show_tess_levels, "Show tessellation levels").changed() {
        log::info!("tessellation level view: {}", if settings.show_tess_levels { "on" } else { "off" });
    }
    if settings.show_tess_levels {
        level_legend(ui);
    }
    ui.horizontal(|ui| {
        for (mode, label) in [(TessMode::Uniform, "uniform level"), (TessMode::Adaptive, "adaptive")] {
            if ui.selectable_value(&mut settings.tess_mode, mode, label).changed() {
                log::info!("tessellation: {label}");
            }
        }
    });
    ui.horizontal(|ui| {
        ui.label("shading");
        for shading in crate::settings::Shading::ALL {
            if ui.selectable_value(&mut settings.shading, shading, shading.name()).changed() {
                log::info!("displacement shading: {}", shading.name());
            }
        }
    });
    match settings.tess_mode {
        TessMode::Uniform => {
            if ui.add(egui::Slider::new(&mut settings.tess_level, 1..=MAX_LEVEL).text("tessellation level")).changed() {
                log::info!("tessellation level: {}", settings.tess_level);
            }
        }
        TessMode::Adaptive => {
            let a = &mut settings.adaptive;
            let pixels = egui::Slider::new(&mut a.pixels, 0.25..=32.0).logarithmic(true).text("pixels a segment");
            if ui.add(pixels).changed() {
                log::info!("adaptive tessellation: {:.2} pixels a segment", a.pixels);
            }
            if ui.add(egui::Slider::new(&mut a.max_level, 1..=MAX_LEVEL).text("highest level")).changed() {
                log::info!("adaptive tessellation: highest level {}", a.max_level);
            }
            egui::ComboBox::from_label("spacing").selected_text(a.spacing.glsl()).show_ui(ui, |ui| {
                for spacing in crate::tess::general::Spacing::ALL {
                    if ui.selectable_value(&mut a.spacing, spacing, spacing.glsl()).changed() {
                        log::info!("adaptive tessellation: {}", spacing.glsl());
                    }
                }
            });
            let flat = ui.checkbox(&mut a.flatness, "level 1 where the height map is flat");
            if flat.on_hover_text("edges and patches whose heights span under ¼ pixel on screen").changed() {
                log::info!("adaptive tessellation: flatness rule {}", if a.flatness { "on" } else { "off" });
            }
        }
    }
}

fn scene_section(ui: &mut egui::Ui, state: &mut PanelState, info: &PanelInfo, actions: &mut Vec<PanelAction>) {
    egui::ComboBox::from_label("model").selected_text(info.model).show_ui(ui, |ui| {
        for m in BuiltinModel::ALL {
            if ui.selectable_label(info.model == m.name(), m.name()).clicked() && info.model != m.name() {
                actions.push(PanelAction::LoadModel(m.name().to_string()));
            }
        }
    });
    egui::ComboBox::from_label("material").selected_text(info.material.unwrap_or("(from the MTL)")).show_ui(ui, |ui| {
        if ui.selectable_label(info.material.is_none(), "(from the MTL)").clicked() && info.material.is_some() {
            actions.push(PanelAction::LoadMaterial(None));
        }
        for name in info.bundled_materials {
            if ui.selectable_label(info.material == Some(name.as_str()), name).clicked()
                && info.material != Some(name.as_str())
            {
                actions.push(PanelAction::LoadMaterial(Some(name.clone())));
            }
        }
    });
    path_field(ui, state, actions);
    for note in info.notes {
        ui.small(note);
    }
}

/// A path to load (a model, a material folder, a page file or an image; or drop one on the
/// window), and the paths loaded this run.
fn path_field(ui: &mut egui::Ui, state: &mut PanelState, actions: &mut Vec<PanelAction>) {
    ui.horizontal(|ui| {
        let field =
            ui.add(egui::TextEdit::singleline(&mut state.path).hint_text("path, or drop a file").desired_width(150.0));
        let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if (ui.button("Load").clicked() || entered) && !state.path.trim().is_empty() {
            actions.push(PanelAction::LoadPath(state.path.trim().to_string()));
        }
    });
    if !state.recent.is_empty() {
        egui::CollapsingHeader::new("loaded this run").show(ui, |ui| {
            for path in &state.recent {
                if ui.small_button(path).clicked() {
                    actions.push(PanelAction::LoadPath(path.clone()));
                }
            }
        });
    }
}

fn camera_section(ui: &mut egui::Ui, state: &mut PanelState, camera: &mut Camera, actions: &mut Vec<PanelAction>) {
    ui.label("Camera (WASD, Q/E, Shift; right drag looks; wheel zooms)");
    let mut fov = camera.fov_y.to_degrees();
    if ui.add(egui::Slider::new(&mut fov, FOV_MIN_DEG..=FOV_MAX_DEG).text("FOV °")).changed() {
        camera.set_fov_deg(fov);
        log::info!("field of view: {fov:.1}°");
    }
    if ui.add(egui::Slider::new(&mut state.speed, 0.1..=20.0).logarithmic(true).text("speed")).changed() {
        log::info!("camera speed: {:.2}", state.speed);
    }
    if ui.button("Reset camera").clicked() {
        actions.push(PanelAction::ResetCamera);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info_with(vt: &[crate::render::materials::virtual_texture::VtStats], triangles: u64) -> PanelInfo<'_> {
        let stats = crate::render::FrameStats { triangles, ..Default::default() };
        PanelInfo {
            adapter: "test",
            workarounds: &[],
            stats,
            gpu_times: Default::default(),
            msaa: 4,
            wireframe_by: "PolygonLine",
            model: "cube",
            material: None,
            bundled_materials: &[],
            notes: &[],
            fallback: None,
            vt,
            cache_image: None,
            table_image: None,
            governor: None,
            governed: false,
            drawn_pixels: 0.75,
            recording: None,
            error_flip: None,
            error_view: false,
        }
    }

    #[test]
    fn the_status_line_names_the_frame_and_a_raised_lod_bias() {
        let mut state = PanelState::new(true, 1.0, None);
        state.push_frame_time(100.0);
        let settings = RenderSettings::default();
        let line = status_line(&state, &settings, &info_with(&[], 5120));
        assert_eq!(line, "10.0 fps, 100.0 ms · 5120 triangles · normal-map, blinn-phong");
        let raised = [crate::render::materials::virtual_texture::VtStats { lod_bias: 2.0, ..Default::default() }];
        assert!(status_line(&state, &settings, &info_with(&raised, 5120)).ends_with(" · LOD bias 2"));
        let settled = [crate::render::materials::virtual_texture::VtStats::default()];
        assert!(!status_line(&state, &settings, &info_with(&settled, 5120)).contains("LOD bias"));
        let adaptive = crate::render::FrameStats { tess_adaptive: true, ..Default::default() };
        let info = PanelInfo { stats: adaptive, ..info_with(&[], 0) };
        assert!(status_line(&state, &settings, &info).ends_with(" · adaptive 0.75 px a segment"));
        let choice = "adaptive 16.0 px a segment, scale 0.25 (target 100 ms)";
        let governed = PanelInfo { governor: Some(choice), governed: true, ..info };
        assert!(status_line(&state, &settings, &governed).ends_with(&format!(" · governor: {choice}")));
        let recording = PanelInfo { recording: Some(12), ..info_with(&[], 5120) };
        assert!(status_line(&state, &settings, &recording).ends_with(" · recording path, 12 frames (R stops)"));
        let error = PanelInfo { error_flip: Some(0.0123), ..info_with(&[], 5120) };
        assert!(status_line(&state, &settings, &error).ends_with(" · FLIP 0.0123 against the truth"));
    }
}

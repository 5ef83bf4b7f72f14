//! The egui side panel. It edits settings and the camera in place and returns the actions the
//! app must carry out (loading another model or material); every change is logged, as the
//! thesis echoed each action to its console.

use std::collections::VecDeque;

use egui::{Color32, Pos2, Stroke};

use crate::assets::models::BuiltinModel;
use crate::render::compare::{Side, SplitChoice};
use crate::scene::camera::{Camera, FOV_MAX_DEG, FOV_MIN_DEG};
use crate::settings::{Light, LightKind, MAX_LIGHTS, RenderSettings, SurfaceDetail, TessMode};
use crate::tess::MAX_LEVEL;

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
}

impl PanelState {
    pub fn new(visible: bool, speed: f32, compare: Option<SplitChoice>) -> Self {
        let frame_times = VecDeque::with_capacity(HISTORY);
        let (path, recent) = (String::new(), Vec::new());
        Self { visible, compare: CompareState::new(compare), frame_times, speed, error: None, path, recent }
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
    pub vt: &'a [crate::render::vt_gpu::VtStats],
    /// The first virtual material's colour cache as an egui image.
    pub cache_image: Option<egui::TextureId>,
    /// Its page table as a picture, with its size.
    pub table_image: Option<(egui::TextureId, egui::Vec2)>,
}

pub fn panel(
    ui: &mut egui::Ui,
    state: &mut PanelState,
    settings: &mut RenderSettings,
    camera: &mut Camera,
    info: &PanelInfo,
) -> Vec<PanelAction> {
    let mut actions = Vec::new();
    egui::Panel::left("tessera-panel").resizable(false).default_size(250.0).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("tessera");
            technique_section(ui, settings);
            ui.separator();
            compare_section(ui, &mut state.compare);
            ui.separator();
            scene_section(ui, state, info, &mut actions);
            ui.separator();
            ui.label("Light");
            light_section(ui, settings);
            ui.separator();
            camera_section(ui, state, camera, &mut actions);
            ui.separator();
            vt_section(ui, info, settings, &mut actions);
            ui.separator();
            stats_section(ui, state, info);
            if let Some(e) = &state.error {
                ui.separator();
                ui.colored_label(Color32::from_rgb(255, 120, 100), e);
            }
        });
    });
    actions
}

/// The sliders of the settings the current lighting model reads.
fn lighting_params(ui: &mut egui::Ui, settings: &mut RenderSettings) {
    use crate::render::lighting::{LightingInfo, LightingParam};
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
    ui.label("Technique (keys 1 to 8)");
    for t in SurfaceDetail::ALL {
        let info = crate::render::techniques::info(t);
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
    let info = crate::render::techniques::info(settings.detail);
    let tessellated = info.geometry == crate::render::techniques::Geometry::Tessellated;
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
    let current = crate::render::lighting::LightingInfo::of(*model);
    egui::ComboBox::from_label(label).selected_text(current.label).show_ui(ui, |ui| {
        for m in crate::render::lighting::all() {
            let info = crate::render::lighting::LightingInfo::of(m);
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
        let technique = crate::render::techniques::info(right.detail);
        egui::ComboBox::from_label("right: technique").selected_text(technique.label).show_ui(ui, |ui| {
            for t in SurfaceDetail::ALL {
                let info = crate::render::techniques::info(t);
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

fn light_section(ui: &mut egui::Ui, settings: &mut RenderSettings) {
    let lights = &mut settings.lights;
    let mut remove = None;
    for (i, light) in lights.lights_mut().iter_mut().enumerate() {
        ui.push_id(i, |ui| {
            ui.horizontal(|ui| {
                ui.label(format!("light {}", i + 1));
                light_kind_choice(ui, i, light);
                if ui.small_button("remove").clicked() {
                    remove = Some(i);
                }
            });
            light_editor(ui, i, light);
        });
    }
    if let Some(i) = remove {
        lights.remove(i);
        log::info!("light {} removed", i + 1);
    }
    if lights.lights().len() < MAX_LIGHTS && ui.button("Add light").clicked() {
        lights.push(Light::point(glam::Vec3::new(1.0, 1.5, 1.5), 2.0));
        log::info!("light {} added (point)", lights.lights().len());
    }
    if ui.add(egui::Slider::new(&mut lights.ambient, 0.0..=1.0).text("ambient")).changed() {
        log::info!("ambient: {:.2}", lights.ambient);
    }
}

/// Directional or point; switching keeps the light where it appears to come from.
fn light_kind_choice(ui: &mut egui::Ui, i: usize, light: &mut Light) {
    let before = light.kind;
    egui::ComboBox::from_id_salt("kind").selected_text(light.kind.label()).show_ui(ui, |ui| {
        for kind in LightKind::ALL {
            ui.selectable_value(&mut light.kind, kind, kind.label());
        }
    });
    if light.kind != before {
        let distance = 2.0;
        *light = match light.kind {
            LightKind::Point => Light { color: light.color, ..Light::point(light.vector * distance, distance) },
            LightKind::Directional => Light { color: light.color, ..Light::sun(0.0, 0.0) }.towards(light.vector),
        };
        log::info!("light {}: {}", i + 1, light.kind.label());
    }
}

/// A light's direction or position, colour and intensity.
fn light_editor(ui: &mut egui::Ui, i: usize, light: &mut Light) {
    match light.kind {
        LightKind::Directional => {
            let (mut az, mut el) = Light::angles_of(light.vector);
            let a = ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth °"));
            let e = ui.add(egui::Slider::new(&mut el, -89.0..=89.0).text("elevation °"));
            if a.changed() || e.changed() {
                light.vector = Light::direction_from_angles(az, el);
                log::info!("light {}: azimuth {az:.0}°, elevation {el:.0}°", i + 1);
            }
        }
        LightKind::Point => {
            let mut changed = false;
            ui.horizontal(|ui| {
                for (axis, v) in ["x", "y", "z"].iter().zip(light.vector.as_mut()) {
                    changed |= ui.add(egui::DragValue::new(v).speed(0.02).prefix(format!("{axis} "))).changed();
                }
                ui.label("position");
            });
            if changed {
                log::info!("light {}: at {:.2}", i + 1, light.vector);
            }
        }
    }
    ui.horizontal(|ui| {
        let mut rgb = light.color.to_array();
        if ui.color_edit_button_rgb(&mut rgb).changed() {
            light.color = rgb.into();
            log::info!("light {}: colour {:.2} {:.2} {:.2}", i + 1, rgb[0], rgb[1], rgb[2]);
        }
        let slider = egui::Slider::new(&mut light.intensity, 0.0..=16.0).logarithmic(true).text("intensity");
        if ui.add(slider).changed() {
            log::info!("light {}: intensity {:.2}", i + 1, light.intensity);
        }
    });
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

fn vt_section(ui: &mut egui::Ui, info: &PanelInfo, settings: &mut RenderSettings, actions: &mut Vec<PanelAction>) {
    let mut on = !info.vt.is_empty();
    if ui.checkbox(&mut on, "Virtual texture").changed() {
        actions.push(PanelAction::VirtualTextures(on));
    }
    if on {
        ui.horizontal(|ui| {
            ui.label("debug view");
            for d in crate::settings::VtDebug::ALL {
                ui.radio_value(&mut settings.vt_debug, d, d.label());
            }
        });
    }
    for (i, s) in info.vt.iter().enumerate() {
        ui.label(format!("material {i}: {} / {} pages resident", s.resident_pages, s.capacity));
        ui.label(format!(
            "faults {} and uploads {} this frame; hit rate {:.1} %",
            s.faults_last_frame,
            s.uploads_last_frame,
            s.hit_rate * 100.0
        ));
        ui.label(format!(
            "LOD bias {}, {} in flight, {:.0} MiB on the GPU",
            s.lod_bias,
            s.in_flight,
            s.gpu_bytes as f64 / f64::from(1u32 << 20)
        ));
    }
    if let Some(id) = info.cache_image {
        egui::CollapsingHeader::new("colour cache").show(ui, |ui| {
            let side = ui.available_width();
            ui.image((id, egui::vec2(side, side)));
        });
    }
    if let Some((id, size)) = info.table_image {
        egui::CollapsingHeader::new("page table").show(ui, |ui| {
            ui.small("level 0 on top, coarser levels in the row below; colour: the level an entry leads to (as in the mip view), bright where its own page is resident, dark where it falls back");
            let width = ui.available_width();
            ui.image((id, egui::vec2(width, width * size.y / size.x.max(1.0))));
        });
    }
}

fn stats_section(ui: &mut egui::Ui, state: &PanelState, info: &PanelInfo) {
    let ms = state.mean_frame_ms();
    ui.label(format!("{:.1} fps, {:.2} ms a frame", if ms > 0.0 { 1000.0 / ms } else { 0.0 }, ms));
    frame_time_graph(ui, &state.frame_times);
    ui.label(format!("triangles drawn: {}", info.stats.triangles));
    if info.stats.tess_level > 0 {
        ui.label(format!("tessellation level {}", info.stats.tess_level));
    }
    if let Some(a) = &info.stats.adaptive {
        adaptive_stats(ui, a);
    }
    if info.stats.tess_clamped {
        ui.colored_label(Color32::from_rgb(255, 190, 90), "level clamped: the mesh would exceed the triangle budget");
    }
    if let Some(note) = info.fallback {
        ui.colored_label(Color32::from_rgb(255, 190, 90), note);
    }
    if info.stats.displacement_unavailable {
        ui.colored_label(
            Color32::from_rgb(255, 190, 90),
            "displacement unavailable for this mesh: drawing normal mapping",
        );
    }
    if info.stats.adaptive_unavailable {
        ui.colored_label(
            Color32::from_rgb(255, 190, 90),
            "adaptive tessellation unavailable at this budget (see the log): drawing uniform levels",
        );
    }
    if info.stats.tess_level > 0 || info.stats.tess_adaptive {
        ui.label(if info.stats.visibility { "shaded through the visibility buffer" } else { "shaded forward" });
    }
    if let Some(why) = info.stats.visibility_fallback {
        ui.colored_label(Color32::from_rgb(255, 190, 90), format!("visibility buffer off: {}", why.describe()));
    }
    let ms = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.3} ms"));
    let t = &info.gpu_times;
    if info.stats.tess_adaptive {
        let passes = format!("levels {}, patterns {}, domain {}", ms(t.levels_ms), ms(t.patterns_ms), ms(t.domain_ms));
        ui.label(format!("GPU: {passes}, draw {}", ms(t.draw_ms)));
    } else {
        ui.label(format!("GPU: pre-pass {}, domain {}, draw {}", ms(t.prepass_ms), ms(t.domain_ms), ms(t.draw_ms)));
    }
    if info.stats.visibility {
        ui.label(format!("GPU: visibility shading {}", ms(t.shade_ms)));
    }
    if t.feedback_ms.is_some() {
        ui.label(format!("GPU: feedback pass {}", ms(t.feedback_ms)));
    }
    ui.label(format!("MSAA {}×, wireframe by {}", info.msaa, info.wireframe_by));
    ui.label(format!("GPU: {}", info.adapter));
    ui.small("F1 panel, F12 screenshot, Esc quit");
}

/// The level view's colours and the levels each stands for.
fn level_legend(ui: &mut egui::Ui) {
    use crate::render::adaptive::{BUCKET_LABELS, LEVEL_COLOURS};
    ui.horizontal_wrapped(|ui| {
        for (label, [r, g, b]) in BUCKET_LABELS.iter().zip(LEVEL_COLOURS) {
            let byte = |v: f32| (v * 255.0).round() as u8;
            let c = Color32::from_rgb(byte(r), byte(g), byte(b));
            ui.label(egui::RichText::new(format!("■ {label}")).color(c));
        }
    });
    ui.small("patch interiors by inner level, edges by their own level");
}

/// What adaptive tessellation made of the last frame whose counters came back.
fn adaptive_stats(ui: &mut egui::Ui, a: &crate::render::adaptive::AdaptiveStats) {
    ui.label(format!("adaptive: {} patches culled, {} drawn flat", a.patches_culled, a.patches_flat));
    if a.budget_scaled {
        ui.colored_label(
            Color32::from_rgb(255, 190, 90),
            format!("over the triangle budget: {} wanted, every level lowered", a.wanted),
        );
    }
    if a.patches_dropped > 0 {
        ui.colored_label(
            Color32::from_rgb(255, 120, 90),
            format!("{} patches did not fit the budget", a.patches_dropped),
        );
    }
    let labels = crate::render::adaptive::BUCKET_LABELS;
    let histogram: Vec<String> = labels.iter().zip(a.histogram).map(|(l, n)| format!("{l}: {n}")).collect();
    ui.small(format!("patches by inner level: {}", histogram.join(", ")));
}

/// Frame times as a line over the last few seconds, scaled to the slowest frame shown.
fn frame_time_graph(ui: &mut egui::Ui, times: &VecDeque<f32>) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width(), 60.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(24));
    let max = times.iter().copied().fold(1.0f32, f32::max);
    let points: Vec<Pos2> = times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let x = rect.left() + rect.width() * i as f32 / (HISTORY - 1) as f32;
            Pos2::new(x, rect.bottom() - rect.height() * (t / max).min(1.0))
        })
        .collect();
    painter.add(egui::Shape::line(points, Stroke::new(1.5, Color32::from_rgb(120, 200, 255))));
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{max:.1} ms"),
        egui::FontId::monospace(10.0),
        Color32::GRAY,
    );
}

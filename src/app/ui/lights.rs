//! The panel's lights: the list, each light's kind and its editor.

use super::*;

pub(super) fn light_section(ui: &mut egui::Ui, settings: &mut RenderSettings) {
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
pub(super) fn light_kind_choice(ui: &mut egui::Ui, i: usize, light: &mut Light) {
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
pub(super) fn light_editor(ui: &mut egui::Ui, i: usize, light: &mut Light) {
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

//! The panel's readouts: the stats section with its frame-time graph and the adaptive
//! counters' histogram and level legend, and the virtual texture's section.

use super::*;

pub(super) fn stats_section(ui: &mut egui::Ui, state: &PanelState, info: &PanelInfo) {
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
    for w in info.workarounds {
        ui.colored_label(Color32::from_rgb(255, 190, 90), w);
    }
    ui.small("F1 panel, F12 screenshot, Esc quit");
}

/// The level view's colours and the levels each stands for.
pub(super) fn level_legend(ui: &mut egui::Ui) {
    use crate::render::tess::adaptive::{BUCKET_LABELS, LEVEL_COLOURS};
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
pub(super) fn adaptive_stats(ui: &mut egui::Ui, a: &crate::render::tess::adaptive::AdaptiveStats) {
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
    let labels = crate::render::tess::adaptive::BUCKET_LABELS;
    let histogram: Vec<String> = labels.iter().zip(a.histogram).map(|(l, n)| format!("{l}: {n}")).collect();
    ui.small(format!("patches by inner level: {}", histogram.join(", ")));
}

/// Frame times as a line over the last few seconds, scaled to the slowest frame shown.
pub(super) fn frame_time_graph(ui: &mut egui::Ui, times: &VecDeque<f32>) {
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

pub(super) fn vt_section(
    ui: &mut egui::Ui,
    info: &PanelInfo,
    settings: &mut RenderSettings,
    actions: &mut Vec<PanelAction>,
) {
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

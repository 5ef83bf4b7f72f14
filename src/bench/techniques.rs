//! `tessera bench --techniques`: what each surface-detail technique buys, for what (thesis
//! ch. 7's question). Every technique with Blinn-Phong lighting on the sphere and the cylinder
//! (or `--models`), from plain textures at Table 7.1's camera and size, timed as Table 7.1:
//! ms per frame, fps relative to normal mapping, and the mean FLIP over the model's pixels
//! against the geometric truth, displacement at uniform level 64 rendered at twice the size
//! and box-filtered down.

use anyhow::Result;
use serde::Serialize;

use super::{BenchOptions, Bencher, significant};
use crate::assets::models::BuiltinModel;
use crate::chart::{Scatter, ScatterPoint, ScatterSeries};
use crate::quality::flip_over_model;
use crate::render::Offscreen;
use crate::render::pipelines::techniques;
use crate::scene::camera::Camera;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail, TessMode};

#[derive(Serialize, Debug, Clone)]
pub struct TechniqueRow {
    pub model: String,
    /// The technique's `--technique` name (displacement: "displacement, adaptive" at the
    /// default target, or "displacement, level 64", the truth at 1×).
    pub technique: String,
    pub triangles_per_frame: u64,
    pub ms_per_frame: f64,
    pub fps: f64,
    pub ratio_to_normal_mapping: f64,
    /// Mean FLIP over the model's pixels against uniform level 64 at twice the size.
    pub flip: f32,
}

#[derive(Serialize, Debug)]
pub struct TechniquesReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub msaa: u32,
    pub frames: u32,
    pub runs: u32,
    pub rows: Vec<TechniqueRow>,
}

/// Each technique's settings and its name in the report: every mesh technique, displacement
/// adaptive at its defaults, and displacement at uniform 64 (the truth at 1×, its own
/// aliasing floor).
fn cases() -> Vec<(String, RenderSettings)> {
    let mut out: Vec<(String, RenderSettings)> = SurfaceDetail::ALL
        .into_iter()
        .map(|detail| {
            let settings = RenderSettings { detail, tess_mode: TessMode::Adaptive, ..Default::default() };
            let name = techniques::info(detail).name;
            let name = if detail == SurfaceDetail::Displacement { format!("{name}, adaptive") } else { name.into() };
            (name, settings)
        })
        .collect();
    out.push(("displacement, level 64".into(), super::truth_settings()));
    out
}

pub(super) fn run(args: &BenchOptions, bench: &mut Bencher, reference: &Offscreen) -> Result<TechniquesReport> {
    let models: Vec<BuiltinModel> =
        if args.models.is_empty() { vec![BuiltinModel::Sphere, BuiltinModel::Cylinder] } else { args.models.clone() };
    let mut rows = Vec::new();
    for model in models {
        rows.extend(model_rows(bench, reference, model)?);
    }
    let (width, height) = (bench.offscreen.targets.width, bench.offscreen.targets.height);
    Ok(TechniquesReport {
        adapter: bench.gpu.adapter_name(),
        width,
        height,
        msaa: bench.renderer.samples,
        frames: bench.frames,
        runs: bench.runs,
        rows,
    })
}

fn model_rows(bench: &mut Bencher, reference: &Offscreen, model: BuiltinModel) -> Result<Vec<TechniqueRow>> {
    let gpu = bench.gpu;
    let scene = Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() })?;
    let mut gpu_scene = bench.renderer.upload_scene(gpu, &scene);
    let camera = Camera::default();
    let (truth, background) = bench.truth(reference, &mut gpu_scene)?;
    let mut measured = Vec::new();
    for (name, settings) in cases() {
        let (ms, _, _) = bench.case(&mut gpu_scene, &settings)?;
        let (image, stats) = bench.offscreen.render(gpu, &mut bench.renderer, &mut gpu_scene, &camera, &settings)?;
        eprintln!("  {} {name}: {ms:.1} ms a frame, {} triangles", model.name(), stats.triangles);
        measured.push((name, ms, stats.triangles, flip_over_model(&truth, &image, background)));
    }
    let normal_ms =
        measured.iter().find(|m| m.0 == techniques::info(SurfaceDetail::NormalMap).name).map_or(f64::NAN, |m| m.1);
    Ok(measured
        .into_iter()
        .map(|(technique, ms, triangles, flip)| TechniqueRow {
            model: model.name().into(),
            technique,
            triangles_per_frame: triangles,
            ms_per_frame: ms,
            fps: 1000.0 / ms,
            ratio_to_normal_mapping: normal_ms / ms,
            flip,
        })
        .collect())
}

/// Quality against cost: one point per technique and model, ms per frame (log) across, FLIP
/// against the truth up, so the best buys sit low and left.
pub fn scatter_plot(r: &TechniquesReport) -> Result<image::RgbImage> {
    let mut series: Vec<ScatterSeries> = Vec::new();
    for row in &r.rows {
        let point = ScatterPoint { x: row.ms_per_frame, y: f64::from(row.flip), label: row.technique.clone() };
        match series.iter_mut().find(|s| s.name == row.model) {
            Some(s) => s.points.push(point),
            None => series.push(ScatterSeries { name: row.model.clone(), points: vec![point] }),
        }
    }
    let title = format!("Cost against quality on {}, {}×{}, Blinn-Phong", r.adapter, r.width, r.height);
    let chart = Scatter {
        title: &title,
        x_label: "ms per frame (log scale)",
        y_label: "FLIP against the truth (lower is nearer)",
        series: &series,
    };
    chart.draw((960, 600))
}

pub fn markdown(r: &TechniquesReport) -> String {
    let mut out = format!(
        "Adapter: {}, {}×{}, {}× MSAA, Blinn-Phong lighting, plain textures, {} frames × {} runs per case. {}\n\n\
         | model | technique | triangles/frame | ms/frame | fps | vs normal mapping | FLIP against the truth |\n\
         |---|---|---:|---:|---:|---:|---:|\n",
        r.adapter,
        r.width,
        r.height,
        r.msaa,
        r.frames,
        r.runs,
        super::truth_caption(r.width, r.height)
    );
    for c in &r.rows {
        out += &format!(
            "| {} | {} | {} | {} | {} | {} % | {:.4} |\n",
            c.model,
            c.technique,
            c.triangles_per_frame,
            significant(c.ms_per_frame),
            significant(c.fps),
            significant(c.ratio_to_normal_mapping * 100.0),
            c.flip
        );
    }
    out
}

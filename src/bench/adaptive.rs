//! `tessera bench --adaptive`: adaptive tessellation against uniform levels and normal
//! mapping at Table 7.1's camera and size: triangles, time, the share of normal mapping's
//! frame rate, and quality as mean FLIP over the model's pixels against uniform level 64
//! rendered at twice the size and box-filtered down (its aliasing averaged out), beside the
//! same FLIP for uniform 64 at 1×. Plain textures, so that no frame waits for pages.

use anyhow::Result;
use serde::Serialize;

use super::{BenchOptions, Bencher, significant};
use crate::assets::models::BuiltinModel;
use crate::gpu::{GpuContext, ReadbackImage};
use crate::quality::flip_over_model;
use crate::render::{GpuScene, GpuTimes, Offscreen};
use crate::scene::camera::Camera;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{AdaptiveTess, InnerLevel, RenderSettings, Shading, SurfaceDetail, TessMode};

/// The target pixels per segment the report tries.
const PIXELS: [f32; 7] = [0.5, 0.75, 1.0, 2.0, 4.0, 8.0, 16.0];
/// The targets also measured with the finest-outer inner level, through the visibility
/// buffer, so that the table shows what the area rule buys at each look.
const FINEST_PIXELS: [f32; 2] = [1.0, 2.0];
/// Each shading path is measured up to this target (past it, triangles are large and the
/// visibility buffer only adds its pass).
const VISIBILITY_PIXELS: f32 = 4.0;
const SHADINGS: [Shading; 2] = [Shading::Forward, Shading::Visibility];

#[derive(Serialize, Debug, Clone)]
pub struct AdaptiveRow {
    pub model: String,
    /// "normal mapping", "uniform" (at `level`) or "adaptive" (at `pixels`).
    pub test: String,
    pub level: Option<u32>,
    pub pixels: Option<f32>,
    /// How displacement's pixels were shaded: "forward" or "visibility" (`settings::Shading`).
    pub shading: String,
    /// Adaptive mode's inner-level rule (`settings::InnerLevel`): "area" or "finest".
    pub inner: Option<String>,
    pub triangles_per_frame: u64,
    /// Triangles over uniform 64's.
    pub share_of_level_64: f64,
    pub ms_per_frame: f64,
    pub fps: f64,
    pub ratio_to_normal_mapping: f64,
    /// Mean FLIP over the model's pixels against the reference.
    pub flip: f32,
    /// `flip` less uniform 64's at 1× (its own aliasing floor).
    pub flip_over_level_64: f32,
    /// GPU time (timestamp queries, where the adapter has them) of uniform mode's pre-pass,
    /// adaptive mode's level pass and pattern pass, either mode's domain passes, and the draw.
    pub gpu_prepass_ms: Option<f64>,
    pub gpu_domain_ms: Option<f64>,
    pub gpu_level_pass_ms: Option<f64>,
    pub gpu_pattern_pass_ms: Option<f64>,
    pub gpu_draw_ms: Option<f64>,
    /// The visibility buffer's shading pass.
    pub gpu_shade_ms: Option<f64>,
    /// CPU time a frame of the driver's queue thread and of its rasteriser threads
    /// (`cpu_time::CpuSplit`; on lavapipe the vertex stage and setup, and rasterisation and
    /// the fragment stage). `None` where the threads cannot be read.
    pub cpu_queue_ms: Option<f64>,
    pub cpu_raster_ms: Option<f64>,
    pub patches_culled: Option<u32>,
}

#[derive(Serialize, Debug)]
pub struct AdaptiveReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub msaa: u32,
    pub frames: u32,
    pub runs: u32,
    pub rows: Vec<AdaptiveRow>,
    /// What the flatness rule saves, per model and material.
    pub flatness: Vec<super::flatness::FlatnessRow>,
    /// Over the default scene, frame by frame.
    pub fly_through: super::fly_through::Flight,
}

/// One measured case before it is compared.
struct Measured {
    test: &'static str,
    level: Option<u32>,
    pixels: Option<f32>,
    shading: Shading,
    inner: Option<InnerLevel>,
    ms: f64,
    image: ReadbackImage,
    triangles: u64,
    gpu: GpuTimes,
    cpu: Option<super::cpu_time::CpuSplit>,
    culled: Option<u32>,
}

pub(super) fn run(args: &BenchOptions, bench: &mut Bencher, reference: &Offscreen) -> Result<AdaptiveReport> {
    let models: Vec<BuiltinModel> =
        if args.models.is_empty() { vec![BuiltinModel::Sphere, BuiltinModel::Cylinder] } else { args.models.clone() };
    let mut rows = Vec::new();
    for model in models {
        rows.extend(model_rows(bench, reference, model)?);
    }
    let flatness = super::flatness::flatness(bench)?;
    let cameras = super::fly_through::fly_through_cameras(args.quick.then_some(8))?;
    let fly_through = super::fly_through::fly(bench, &cameras, SurfaceDetail::Displacement)?;
    let (width, height) = (bench.offscreen.targets.width, bench.offscreen.targets.height);
    let (frames, runs, msaa) = (bench.frames, bench.runs, bench.renderer.samples);
    Ok(AdaptiveReport {
        adapter: bench.gpu.adapter_name(),
        width,
        height,
        msaa,
        frames,
        runs,
        rows,
        flatness,
        fly_through,
    })
}

fn displaced(tess_mode: TessMode, level: u32, pixels: f32, shading: Shading) -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode,
        tess_level: level,
        adaptive: AdaptiveTess { pixels, ..Default::default() },
        shading,
        ..Default::default()
    }
}

fn model_rows(bench: &mut Bencher, reference: &Offscreen, model: BuiltinModel) -> Result<Vec<AdaptiveRow>> {
    let gpu = bench.gpu;
    let scene = Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() })?;
    let mut gpu_scene = bench.renderer.upload_scene(gpu, &scene);
    let uniform = |level, shading| displaced(TessMode::Uniform, level, 1.0, shading);
    let (truth, background) = bench.truth(reference, &mut gpu_scene)?;
    let normal = RenderSettings { detail: SurfaceDetail::NormalMap, ..Default::default() };
    let (forward, visibility) = (Shading::Forward, Shading::Visibility);
    let mut cases = vec![
        measure(bench, gpu, &mut gpu_scene, ("normal mapping", None, None), &normal)?,
        measure(bench, gpu, &mut gpu_scene, ("uniform", Some(16), None), &uniform(16, forward))?,
        measure(bench, gpu, &mut gpu_scene, ("uniform", Some(64), None), &uniform(64, forward))?,
        measure(bench, gpu, &mut gpu_scene, ("uniform", Some(64), None), &uniform(64, visibility))?,
    ];
    for p in PIXELS {
        for shading in SHADINGS.iter().copied().filter(|&s| s == forward || p <= VISIBILITY_PIXELS) {
            let settings = displaced(TessMode::Adaptive, 16, p, shading);
            cases.push(measure(bench, gpu, &mut gpu_scene, ("adaptive", None, Some(p)), &settings)?);
        }
    }
    for p in FINEST_PIXELS {
        let mut settings = displaced(TessMode::Adaptive, 16, p, visibility);
        settings.adaptive.inner = InnerLevel::Finest;
        cases.push(measure(bench, gpu, &mut gpu_scene, ("adaptive", None, Some(p)), &settings)?);
    }
    let normal_ms = cases[0].ms;
    let level64 = &cases[2];
    let floor = flip_over_model(&truth, &level64.image, background);
    let level64_triangles = level64.triangles as f64;
    Ok(cases
        .iter()
        .map(|c| {
            let flip = flip_over_model(&truth, &c.image, background);
            AdaptiveRow {
                model: model.name().to_string(),
                test: c.test.to_string(),
                level: c.level,
                pixels: c.pixels,
                shading: c.shading.name().to_string(),
                inner: c.inner.map(|i| i.name().to_string()),
                triangles_per_frame: c.triangles,
                share_of_level_64: c.triangles as f64 / level64_triangles,
                ms_per_frame: c.ms,
                fps: 1000.0 / c.ms,
                ratio_to_normal_mapping: normal_ms / c.ms,
                flip,
                flip_over_level_64: flip - floor,
                gpu_prepass_ms: c.gpu.prepass_ms.filter(|_| c.test == "uniform"),
                gpu_domain_ms: c.gpu.domain_ms.filter(|_| c.test != "normal mapping"),
                gpu_level_pass_ms: c.gpu.levels_ms.filter(|_| c.test == "adaptive"),
                gpu_pattern_pass_ms: c.gpu.patterns_ms.filter(|_| c.test == "adaptive"),
                gpu_draw_ms: c.gpu.draw_ms,
                gpu_shade_ms: c.gpu.shade_ms,
                cpu_queue_ms: c.cpu.map(|t| t.queue_ns as f64 / 1e6),
                cpu_raster_ms: c.cpu.map(|t| t.raster_ns as f64 / 1e6),
                patches_culled: c.culled,
            }
        })
        .collect())
}

/// Times one case as Table 7.1 does, then draws it once more for its picture and counters.
fn measure(
    bench: &mut Bencher,
    gpu: &GpuContext,
    scene: &mut GpuScene,
    (test, level, pixels): (&'static str, Option<u32>, Option<f32>),
    settings: &RenderSettings,
) -> Result<Measured> {
    let (ms, _, _) = bench.case(scene, settings)?;
    let cpu = bench.cpu_per_frame;
    let (image, stats) = bench.offscreen.render(gpu, &mut bench.renderer, scene, &Camera::default(), settings)?;
    let times = bench.renderer.gpu_times;
    let shading = if stats.visibility { Shading::Visibility } else { Shading::Forward };
    let inner = (settings.tess_mode == TessMode::Adaptive).then_some(settings.adaptive.inner);
    eprintln!(
        "  {test} {level:?} {pixels:?} {inner:?} {}: {ms:.1} ms a frame, {} triangles",
        shading.name(),
        stats.triangles
    );
    Ok(Measured {
        test,
        level,
        pixels,
        shading,
        inner,
        ms,
        image,
        triangles: stats.triangles,
        gpu: times,
        cpu,
        culled: stats.adaptive.map(|a| a.patches_culled),
    })
}

pub fn markdown(r: &AdaptiveReport) -> String {
    let mut out = format!(
        "Adapter: {}, {}×{}, {}× MSAA, plain textures, {} frames × {} runs per case. {}\n\n\
         | model | test | shading | triangles/frame | of level 64's | ms/frame | fps | vs normal mapping | FLIP | FLIP − level 64's | GPU pre-pass + domain / level pass + pattern pass + domain ms | GPU draw ms | GPU shading ms | CPU ms: queue thread / rasteriser threads | patches culled |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        r.adapter,
        r.width,
        r.height,
        r.msaa,
        r.frames,
        r.runs,
        super::truth_caption(r.width, r.height)
    );
    let opt = |v: Option<f64>| v.map_or("–".to_string(), significant);
    for c in &r.rows {
        let test = match (c.level, c.pixels) {
            (Some(l), _) => format!("uniform {l}"),
            (_, Some(p)) if c.inner.as_deref() == Some(InnerLevel::Finest.name()) => {
                format!("adaptive, {p} px a segment, finest inner")
            }
            (_, Some(p)) => format!("adaptive, {p} px a segment"),
            _ => c.test.clone(),
        };
        out += &format!(
            "| {} | {test} | {} | {} | {} % | {} | {} | {} % | {:.4} | {:+.4} | {} | {} | {} | {} | {} |\n",
            c.model,
            c.shading,
            c.triangles_per_frame,
            significant(c.share_of_level_64 * 100.0),
            significant(c.ms_per_frame),
            significant(c.fps),
            significant(c.ratio_to_normal_mapping * 100.0),
            c.flip,
            c.flip_over_level_64,
            match (c.gpu_prepass_ms, c.gpu_level_pass_ms, c.gpu_pattern_pass_ms) {
                (Some(p), _, _) => format!("{} + {}", significant(p), opt(c.gpu_domain_ms)),
                (_, Some(l), Some(p)) => format!("{} + {} + {}", significant(l), significant(p), opt(c.gpu_domain_ms)),
                _ => "–".to_string(),
            },
            opt(c.gpu_draw_ms),
            opt(c.gpu_shade_ms),
            match (c.cpu_queue_ms, c.cpu_raster_ms) {
                (Some(q), Some(r)) => format!("{} / {}", significant(q), significant(r)),
                _ => "–".to_string(),
            },
            c.patches_culled.map_or("–".to_string(), |n| n.to_string()),
        );
    }
    out + &super::flatness::markdown(&r.flatness) + &super::fly_through::markdown(&r.fly_through)
}

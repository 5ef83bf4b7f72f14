//! `tessera bench`: the thesis' Table 7.1, headless. Each model is drawn with normal mapping and
//! with displacement at levels 1, 32 and 64, a fixed number of frames per run, several runs
//! averaged, timed at GPU completion. A raw draw of the same number of flat-shaded triangles
//! measures how close the displaced draw runs to the rasteriser's own limit.

pub mod adaptive;
pub mod cpu_time;
pub mod flatness;
pub mod fly_through;
pub mod report;
pub mod techniques;
pub mod vt;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use serde::Serialize;

use crate::assets::models::BuiltinModel;
use crate::gpu::GpuContext;
use crate::output::refuse_overwrite;
use crate::render::materials::virtual_texture::VtConfig;
use crate::render::record::raw::RawPass;
use crate::render::{FrameExtras, GpuScene, Offscreen, Renderer, RendererConfig};
use crate::scene::camera::Camera;
use crate::scene::path::CameraPath;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, Shading, SurfaceDetail, TessMode};

/// What `tessera bench` runs (the command line's `bench` options).
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Frames per run (the thesis: 10240).
    pub frames: Option<u32>,
    /// Runs per case, averaged (the thesis: 10).
    pub runs: Option<u32>,
    /// A fast pass: 1 frame, 1 run, 320×180.
    pub quick: bool,
    /// Frame width (default 640, or 320 with --quick).
    pub width: Option<u32>,
    /// Frame height (default 360, or 180 with --quick).
    pub height: Option<u32>,
    /// MSAA samples wanted.
    pub msaa: u32,
    /// Most anisotropic filtering taps (1: trilinear only), for both direct and virtual
    /// textures.
    pub anisotropy: u16,
    /// Write the results as JSON here.
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json file.
    pub force: bool,
    /// Table 7.1 through the virtual texture (`on`, the default) or plain textures (`off`);
    /// `--vt` alone (or `compare`) instead runs virtual against direct textures on the same
    /// scenes, and a fly-through over the procedural rock (fault latency, uploads, hit rate).
    pub vt: BenchVt,
    /// Only these models' rows of Table 7.1 (comma-separated; default: all three).
    pub models: Vec<BuiltinModel>,
    /// How Table 7.1's displaced rows are shaded; `Auto`, as the viewer and `render` choose.
    pub shading: Shading,
    /// Instead of Table 7.1, adaptive tessellation against uniform levels, with quality
    /// (`adaptive::run`).
    pub adaptive: bool,
    /// Instead of Table 7.1, every surface-detail technique's cost and quality
    /// (`techniques::run`).
    pub techniques: bool,
    /// With `techniques`: the scatter plot of quality against cost, as a PNG here.
    pub plot: Option<PathBuf>,
    /// Instead of one mode: every mode in turn, written into this folder (`report::run`).
    pub report: Option<PathBuf>,
    /// Instead of Table 7.1, a flight over the default scene along this camera path (a file,
    /// or `scene::path::BUNDLED_FLY_THROUGH`), drawn with `path_technique`.
    pub path: Option<String>,
    pub path_technique: SurfaceDetail,
}

impl Default for BenchOptions {
    /// What `tessera bench` runs without options: Table 7.1, 4× MSAA, anisotropy 8, through the
    /// virtual texture.
    fn default() -> Self {
        Self {
            frames: None,
            runs: None,
            quick: false,
            width: None,
            height: None,
            msaa: 4,
            anisotropy: 8,
            json: None,
            force: false,
            vt: BenchVt::On,
            models: Vec::new(),
            shading: Shading::Auto,
            adaptive: false,
            techniques: false,
            plot: None,
            report: None,
            path: None,
            path_technique: SurfaceDetail::Displacement,
        }
    }
}

impl BenchOptions {
    /// Whether `--models` keeps this model's rows.
    pub fn includes(&self, model: BuiltinModel) -> bool {
        self.models.is_empty() || self.models.contains(&model)
    }
}

/// Which table: through the virtual texture, through plain textures, or the two compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchVt {
    On,
    Off,
    Compare,
}

/// Table 7.1 of the thesis: fps on a GTX 660 Ti and a GTX 970, per model and test.
const THESIS: [(BuiltinModel, [(f64, f64); 4]); 3] = [
    (BuiltinModel::Cube, [(2536.0, 2026.0), (2522.0, 2064.0), (2255.0, 2067.0), (1944.0, 2053.0)]),
    (BuiltinModel::Cylinder, [(2536.0, 2074.0), (2584.0, 2079.0), (810.0, 1511.0), (270.0, 548.0)]),
    (BuiltinModel::Sphere, [(2578.0, 2077.0), (2579.0, 2073.0), (310.0, 627.0), (82.0, 203.0)]),
];
/// The tests of each row: normal mapping (level 0 here), then displacement at these levels.
const LEVELS: [u32; 4] = [0, 1, 32, 64];

#[derive(Serialize, Debug, Clone)]
pub struct CaseResult {
    pub model: String,
    pub technique: String,
    /// How displacement picks its levels: "uniform" (at `level`), "adaptive" (`level` 0, the
    /// default target pixels per segment) or, for normal mapping, "none".
    pub tessellation: String,
    pub level: u32,
    /// The path that shaded the case: "forward" or "visibility" (`Shading::name`).
    pub shading: String,
    pub triangles_per_frame: u64,
    pub ms_per_frame: f64,
    pub fps: f64,
    /// fps over this model's normal-mapping fps.
    pub ratio_to_normal_mapping: f64,
    /// The thesis measured no adaptive row: `null` there.
    pub thesis_fps_gtx660ti: Option<f64>,
    pub thesis_fps_gtx970: Option<f64>,
    /// The raw draw of the same number of flat-shaded triangles (displaced cases only), the
    /// case's triangles a second, and its share of the raw draw's rate.
    pub raw_ms_per_frame: Option<f64>,
    pub mtri_per_s: f64,
    pub share_of_raw_rate: Option<f64>,
}

#[derive(Serialize, Debug)]
pub struct BenchReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub msaa: u32,
    /// Whether materials went through the virtual texture.
    pub virtual_textures: bool,
    pub frames: u32,
    pub runs: u32,
    pub cases: Vec<CaseResult>,
}

struct Bencher<'a> {
    gpu: &'a GpuContext,
    renderer: Renderer,
    offscreen: Offscreen,
    frames: u32,
    runs: u32,
    /// The last `time` call's CPU time a frame by thread role, where it could be read.
    cpu_per_frame: Option<cpu_time::CpuSplit>,
}

impl Bencher<'_> {
    /// The geometric truth the quality columns compare with: displacement at uniform level 64
    /// from Table 7.1's camera, drawn into `reference` (twice the bench's size) and
    /// box-filtered down, which averages out the aliasing of relief finer than a pixel; and
    /// the clear colour, which the comparison leaves out.
    fn truth(&mut self, reference: &Offscreen, scene: &mut GpuScene) -> Result<(crate::gpu::ReadbackImage, [u8; 4])> {
        let (renderer, camera) = (&mut self.renderer, &Camera::default());
        crate::quality::draw_truth(self.gpu, renderer, scene, reference, camera, &RenderSettings::default(), 0)
    }

    /// Mean milliseconds per frame over the runs, each run timed from its first submission to
    /// the GPU finishing its last frame. `frame` draws and submits one frame.
    fn time(&mut self, mut frame: impl FnMut(&mut Renderer, &Offscreen) -> Result<()>) -> Result<f64> {
        let mut cpu = None;
        let mut run = |renderer: &mut Renderer, frames: u32| -> Result<f64> {
            // The last run's split is the one kept: it is over the same frames as its time.
            let cpu_start = cpu_time::cpu_split();
            let start = Instant::now();
            for _ in 0..frames {
                frame(renderer, &self.offscreen)?;
            }
            self.gpu
                .device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| anyhow!("waiting for the GPU: {e}"))?;
            cpu = cpu_start.zip(cpu_time::cpu_split()).map(|(a, b)| b.since(a).divided_by(u64::from(frames)));
            Ok(start.elapsed().as_secs_f64() * 1000.0 / f64::from(frames))
        };
        // One frame first: pipeline and upload costs stay out of the timing.
        run(&mut self.renderer, 1)?;
        let mut total = 0.0;
        for _ in 0..self.runs {
            total += run(&mut self.renderer, self.frames)?;
        }
        self.cpu_per_frame = cpu;
        self.gpu.check_errors()?;
        Ok(total / f64::from(self.runs))
    }

    /// With virtual textures, the scene settles first and then updates every frame as the
    /// viewer's does (feedback read, nothing left to stream).
    /// Returns the mean time a frame, the triangles a frame and the path that shaded them.
    fn case(&mut self, scene: &mut GpuScene, settings: &RenderSettings) -> Result<(f64, u64, Shading)> {
        let camera = Camera::default();
        if scene.is_virtual() {
            self.offscreen.settle(self.gpu, &mut self.renderer, scene, &camera, settings, 64)?;
        }
        let (mut triangles, mut visibility) = (0, false);
        let gpu = self.gpu;
        let ms = self.time(|renderer, off| {
            let view = (&off.targets, &off.view);
            let stats = renderer.draw_frame(gpu, scene, view, (&camera, settings), FrameExtras::default())?;
            (triangles, visibility) = (stats.triangles, stats.visibility);
            Ok(())
        })?;
        Ok((ms, triangles, if visibility { Shading::Visibility } else { Shading::Forward }))
    }
}

/// What one bench mode made: its tables as Markdown, and its report as JSON.
pub struct ModeOutput {
    pub markdown: String,
    pub json: serde_json::Value,
}

impl ModeOutput {
    fn of(markdown: String, report: &impl Serialize) -> Result<Self> {
        Ok(Self { markdown, json: serde_json::to_value(report)? })
    }
}

/// Runs the benchmark: the mode `args` name, printed and written where `--json` says, or with
/// `--report`, every mode into its folder.
pub fn run(args: &BenchOptions) -> Result<()> {
    if let Some(dir) = &args.report {
        return report::run(args, dir);
    }
    for p in args.json.iter().chain(&args.plot) {
        refuse_overwrite(p, args.force)?;
    }
    let out = run_mode(args)?;
    println!("{}", out.markdown);
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&out.json)? + "\n")
            .with_context(|| format!("{}: cannot write", p.display()))?;
    }
    Ok(())
}

/// Runs the one mode `args` name (Table 7.1, `--vt`, `--adaptive` or `--techniques`).
fn run_mode(args: &BenchOptions) -> Result<ModeOutput> {
    let frames = args.frames.unwrap_or(if args.quick { 1 } else { 2 });
    let runs = args.runs.unwrap_or(if args.quick { 1 } else { 2 });
    let width = args.width.unwrap_or(if args.quick { 320 } else { 640 });
    let height = args.height.unwrap_or(if args.quick { 180 } else { 360 });
    let gpu = GpuContext::headless()?;
    let mut config = RendererConfig::new(crate::render::HEADLESS_FORMAT);
    config.msaa = args.msaa;
    config.anisotropy = args.anisotropy;
    let renderer = Renderer::new(&gpu, config.clone())?;
    let raw = renderer.raw_pass(&gpu)?;
    let offscreen = Offscreen::new(&gpu, &renderer, width, height);
    if args.vt == BenchVt::Compare {
        eprintln!(
            "tessera bench --vt (virtual against direct) on {}: {width}×{height}, {runs} runs of {frames} frames a case",
            gpu.adapter_name()
        );
        // The same virtual textures with their page requests from a separate pass, beside.
        config.feedback = crate::render::materials::feedback::FeedbackSource::SeparatePass;
        let separate = Renderer::new(&gpu, config)?;
        let report = vt::run(args, &gpu, (renderer, separate), offscreen, (frames, runs))?;
        return ModeOutput::of(vt::markdown(&report), &report);
    }
    let mut bench = Bencher { gpu: &gpu, renderer, offscreen, frames, runs, cpu_per_frame: None };
    // --adaptive and --techniques measure quality against the truth at twice the size.
    let against_truth = |what: &str, bench: &Bencher| {
        let samples = bench.renderer.samples;
        let adapter = gpu.adapter_name();
        eprintln!(
            "tessera bench {what} on {adapter}: {width}×{height}, {samples} MSAA, {frames} frames × {runs} runs per case"
        );
        Offscreen::new(&gpu, &bench.renderer, 2 * width, 2 * height)
    };
    if args.adaptive {
        let reference = against_truth("--adaptive", &bench);
        let report = adaptive::run(args, &mut bench, &reference)?;
        return ModeOutput::of(adaptive::markdown(&report), &report);
    }
    if let Some(path) = &args.path {
        let cameras = CameraPath::load(path)?.cameras(None);
        eprintln!("tessera bench --path {path} on {}: {width}×{height}, {} frames", gpu.adapter_name(), cameras.len());
        let flight = fly_through::fly(&mut bench, &cameras, args.path_technique)?;
        return ModeOutput::of(fly_through::markdown(&flight), &flight);
    }
    if args.techniques {
        let reference = against_truth("--techniques", &bench);
        let report = techniques::run(args, &mut bench, &reference)?;
        if let Some(p) = &args.plot {
            techniques::scatter_plot(&report)?.save(p).with_context(|| format!("{}: cannot write", p.display()))?;
        }
        return ModeOutput::of(techniques::markdown(&report), &report);
    }
    let virtual_textures = args.vt == BenchVt::On;
    eprintln!(
        "tessera bench on {}: {width}×{height}, {} MSAA, {frames} frames × {runs} runs per case, {} textures",
        gpu.adapter_name(),
        bench.renderer.samples,
        if virtual_textures { "virtual" } else { "plain" }
    );
    let mut cases = Vec::new();
    for (model, thesis) in THESIS.into_iter().filter(|(m, _)| args.includes(*m)) {
        cases.extend(bench.model_cases(&raw, (model, &thesis), (virtual_textures, args.shading))?);
    }
    let adapter = gpu.adapter_name();
    let report =
        BenchReport { adapter, width, height, msaa: bench.renderer.samples, virtual_textures, frames, runs, cases };
    ModeOutput::of(markdown(&report), &report)
}

/// The median of `v` (the mean of the middle two for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// The value at share `p` (0..1) of `sorted`, nearest rank; 0 for none.
fn percentile(sorted: &[u32], p: f64) -> u32 {
    if sorted.is_empty() {
        return 0;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Displacement at uniform level 64: the geometric truth of the quality columns.
fn truth_settings() -> RenderSettings {
    crate::quality::truth_settings(&RenderSettings::default())
}

/// What the quality columns of a report at `width`×`height` compare with.
fn truth_caption(width: u32, height: u32) -> String {
    format!(
        "FLIP: mean over the model's pixels against displacement at uniform level 64 at {}×{}, box-filtered to {width}×{height}.",
        2 * width,
        2 * height
    )
}

impl Bencher<'_> {
    /// One model's row of Table 7.1: normal mapping, then displacement at every level (at 64,
    /// also the raw triangles of the same count) shaded as `shading` says, against the thesis'
    /// fps.
    fn model_cases(
        &mut self,
        raw: &RawPass,
        (model, thesis): (BuiltinModel, &[(f64, f64)]),
        (virtual_textures, shading): (bool, Shading),
    ) -> Result<Vec<CaseResult>> {
        let gpu = self.gpu;
        let scene = Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() })?;
        let mut gpu_scene = if virtual_textures {
            self.renderer.upload_scene_virtual(gpu, &scene, VtConfig::default())?
        } else {
            self.renderer.upload_scene(gpu, &scene)
        };
        if let Err(e) = &gpu_scene.displace {
            return Err(anyhow!("{e}"));
        }
        let (mut cases, mut normal_fps) = (Vec::new(), 0.0);
        let rows = LEVELS.iter().zip(thesis).map(|(&level, &fps)| (level, Some(fps))).chain([(0, None)]);
        for (i, (level, thesis_fps)) in rows.enumerate() {
            let (settings, technique, tessellation) = match (i, level) {
                (0, _) => (
                    RenderSettings { detail: SurfaceDetail::NormalMap, ..Default::default() },
                    "normal mapping",
                    "none",
                ),
                (_, 0) => (RenderSettings { shading, ..adaptive_settings() }, "displacement", "adaptive"),
                _ => (
                    RenderSettings {
                        detail: SurfaceDetail::Displacement,
                        tess_level: level,
                        shading,
                        ..Default::default()
                    },
                    "displacement",
                    "uniform",
                ),
            };
            let (ms, triangles, shaded) = self.case(&mut gpu_scene, &settings)?;
            let fps = 1000.0 / ms;
            if i == 0 {
                normal_fps = fps;
            }
            let raw_ms = (i > 0).then(|| self.raw_triangles(raw, triangles)).transpose()?;
            eprintln!(
                "  {} {technique} {tessellation} {level} {}: {ms:.2} ms a frame, {triangles} triangles",
                model.name(),
                shaded.name()
            );
            cases.push(CaseResult {
                model: model.name().to_string(),
                technique: technique.to_string(),
                tessellation: tessellation.to_string(),
                level,
                shading: shaded.name().to_string(),
                triangles_per_frame: triangles,
                ms_per_frame: ms,
                fps,
                ratio_to_normal_mapping: fps / normal_fps,
                thesis_fps_gtx660ti: thesis_fps.map(|t| t.0),
                thesis_fps_gtx970: thesis_fps.map(|t| t.1),
                raw_ms_per_frame: raw_ms,
                mtri_per_s: triangles as f64 / ms / 1000.0,
                share_of_raw_rate: raw_ms.map(|r| r / ms),
            });
        }
        Ok(cases)
    }

    /// Milliseconds a frame of `triangles` raw triangles take: the adapter's yardstick.
    fn raw_triangles(&mut self, raw: &RawPass, triangles: u64) -> Result<f64> {
        let gpu = self.gpu;
        let draw = raw.prepare(&gpu.device, triangles, 0.45);
        self.time(|_, off| {
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            raw.record(&mut encoder, &off.targets, &off.view, &draw);
            gpu.queue.submit([encoder.finish()]);
            Ok(())
        })
    }
}

/// Displacement in adaptive mode with every default (`--tess auto`).
fn adaptive_settings() -> RenderSettings {
    RenderSettings { detail: SurfaceDetail::Displacement, tess_mode: TessMode::Adaptive, ..Default::default() }
}

/// Three significant digits, so that 0.031 fps and 2500 fps both read well.
fn significant(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// The report as Markdown: the table, then the sphere's summary lines.
pub fn markdown(r: &BenchReport) -> String {
    let mut out = format!(
        "Adapter: {}, {}×{}, {}× MSAA, {} textures, {} frames × {} runs per case.\n\n\
         | model | test | shading | triangles/frame | ms/frame | fps | vs normal mapping | M triangles/s | of the raw draw's rate | thesis fps GTX 660 Ti (vs NM) | thesis fps GTX 970 (vs NM) |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        r.adapter,
        r.width,
        r.height,
        r.msaa,
        if r.virtual_textures { "virtual" } else { "plain" },
        r.frames,
        r.runs
    );
    for c in &r.cases {
        let thesis_nm = r.cases.iter().find(|n| n.model == c.model && n.tessellation == "none");
        let thesis = |fps: Option<f64>, nm: Option<f64>| match (fps, nm) {
            (Some(f), Some(n)) => format!("{f:.0} ({:.1} %)", f / n * 100.0),
            _ => "–".to_string(),
        };
        let test = match c.tessellation.as_str() {
            "none" => "normal mapping".to_string(),
            "adaptive" => format!("displacement, adaptive ({} px a segment)", crate::settings::DEFAULT_TESS_PIXELS),
            _ => format!("displacement, level {}", c.level),
        };
        out += &format!(
            "| {} | {test} | {} | {} | {} | {} | {} % | {} | {} | {} | {} |\n",
            c.model,
            c.shading,
            c.triangles_per_frame,
            significant(c.ms_per_frame),
            significant(c.fps),
            significant(c.ratio_to_normal_mapping * 100.0),
            significant(c.mtri_per_s),
            c.share_of_raw_rate.map_or("–".to_string(), |r| format!("{} %", significant(r * 100.0))),
            thesis(c.thesis_fps_gtx660ti, thesis_nm.and_then(|n| n.thesis_fps_gtx660ti)),
            thesis(c.thesis_fps_gtx970, thesis_nm.and_then(|n| n.thesis_fps_gtx970)),
        );
    }
    out.push('\n');
    for c in r.cases.iter().filter(|c| c.tessellation == "adaptive") {
        if let Some(u) = r.cases.iter().find(|u| u.model == c.model && u.tessellation == "uniform" && u.level == 64) {
            out += &format!(
                "- {} adaptive: {} % of level 64's triangles at {} % of normal mapping's frame rate (level 64: {} %).\n",
                c.model,
                significant(c.triangles_per_frame as f64 / u.triangles_per_frame as f64 * 100.0),
                significant(c.ratio_to_normal_mapping * 100.0),
                significant(u.ratio_to_normal_mapping * 100.0),
            );
        }
    }
    for c in r.cases.iter().filter(|c| c.tessellation == "uniform" && c.level == 64) {
        let thesis_nm = r.cases.iter().find(|n| n.model == c.model && n.tessellation == "none");
        if let Some(n) = thesis_nm {
            let share = |f: Option<f64>, n: Option<f64>| f.zip(n).map_or(f64::NAN, |(f, n)| f / n * 100.0);
            out += &format!(
                "- {} at level 64 keeps {} % of normal mapping's frame rate (the thesis: {:.1} % on the GTX 660 Ti, {:.1} % on the GTX 970).\n",
                c.model,
                significant(c.ratio_to_normal_mapping * 100.0),
                share(c.thesis_fps_gtx660ti, n.thesis_fps_gtx660ti),
                share(c.thesis_fps_gtx970, n.thesis_fps_gtx970),
            );
        }
        let raw = c.raw_ms_per_frame.unwrap_or(f64::NAN);
        let rate = |ms: f64| c.triangles_per_frame as f64 / (ms / 1000.0) / 1e6;
        out += &format!(
            "- {} at level 64: {} M tessellated triangles/s against {} M/s for a raw flat-shaded draw of the same {} triangles ({} % of the raw rate).\n",
            c.model,
            significant(rate(c.ms_per_frame)),
            significant(rate(raw)),
            c.triangles_per_frame,
            significant(raw / c.ms_per_frame * 100.0)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn figures_keep_three_significant_digits() {
        assert_eq!(significant(0.031_18), "0.0312");
        assert_eq!(significant(12.345), "12.3");
        assert_eq!(significant(2536.4), "2536");
        assert_eq!(significant(0.0), "0");
    }
}

//! `tessera bench --vt`: virtual against direct textures on the same scenes, and a scripted
//! fly-through over the procedural rock that measures streaming: page-fault latency in frames,
//! uploads per second and hit rate. The virtual side runs twice: with its page requests from
//! the main pass (the renderer's default) and from a separate feedback pass.

use std::time::Instant;

use anyhow::{Result, anyhow};
use glam::Vec3;
use serde::Serialize;

use super::cpu_time::process_cpu_ns;
use super::{BenchOptions, median, percentile};
use crate::assets::models::BuiltinModel;
use crate::gpu::GpuContext;
use crate::render::materials::virtual_texture::VtConfig;
use crate::render::pipelines::techniques::{self, Geometry};
use crate::render::{FrameExtras, GpuScene, GpuTimes, Offscreen, Renderer};
use crate::scene::camera::Camera;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail};

#[derive(Serialize, Debug)]
pub struct VtCase {
    pub model: String,
    pub technique: String,
    /// Medians over the runs; direct and virtual runs alternate, so drift on a noisy machine
    /// falls on both alike.
    pub direct_ms: f64,
    pub virtual_ms: f64,
    /// Virtual, the page requests from a separate feedback pass.
    pub separate_ms: f64,
    pub direct_runs_ms: Vec<f64>,
    pub virtual_runs_ms: Vec<f64>,
    pub separate_runs_ms: Vec<f64>,
    /// Virtual fps over direct fps.
    pub fps_ratio: f64,
    /// The same runs' CPU time a frame, every thread of the process (`cpu_time`): on a CPU
    /// adapter the frame's cost without the time the machine's other work took from it.
    /// Medians; `None` where the platform does not say.
    pub cpu: Option<CpuTimes>,
    /// The GPU timers of each run's last frame, per pass; medians. `None` where the adapter
    /// has no timestamp queries.
    pub gpu: Option<GpuPassTimes>,
}

/// Medians of GPU milliseconds, per pass: the main pass each way, and the separate feedback
/// pass where the requests come from it.
#[derive(Serialize, Debug)]
pub struct GpuPassTimes {
    pub direct_draw_ms: f64,
    pub virtual_draw_ms: f64,
    pub separate_draw_ms: f64,
    pub separate_feedback_ms: f64,
}

/// Medians of CPU milliseconds a frame, each way.
#[derive(Serialize, Debug)]
pub struct CpuTimes {
    pub direct_ms: f64,
    pub virtual_ms: f64,
    pub separate_ms: f64,
}

#[derive(Serialize, Debug)]
pub struct FlyThrough {
    pub material: String,
    pub frames: u32,
    pub seconds: f64,
    pub faults: u64,
    pub uploads: u64,
    pub uploads_per_second: f64,
    /// Frames from the feedback that asked for a page until it was resident.
    pub latency_p50: u32,
    pub latency_p95: u32,
    pub latency_p99: u32,
    pub mean_hit_rate: f64,
    pub final_lod_bias: f32,
    /// Frames, drawn as the viewer draws them (never waiting), until the texture settled at
    /// the flight's last view from its pinned levels and stayed so for `SETTLED_FOR` frames.
    pub frames_to_settle: u32,
    /// Texels of the virtual texture over texels of one cache.
    pub virtual_to_cache: f64,
    pub gpu_bytes: u64,
}

#[derive(Serialize, Debug)]
pub struct VtReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    /// Most anisotropic taps, on both paths.
    pub anisotropy: u16,
    /// Frames a run, and runs a case.
    pub frames: u32,
    pub runs: u32,
    pub cases: Vec<VtCase>,
    pub fly_through: FlyThrough,
    /// The same, the page requests from a separate feedback pass.
    pub fly_through_separate: FlyThrough,
}

/// One timed run: wall and CPU milliseconds a frame, and its last frame's GPU timers.
#[derive(Clone, Copy)]
struct RunTime {
    wall_ms: f64,
    cpu_ms: Option<f64>,
    gpu: GpuTimes,
}

/// Milliseconds a frame over `frames` frames, the virtual textures updated (never waiting)
/// after each, timed to GPU completion.
#[allow(clippy::too_many_arguments)]
fn run_frames(
    gpu: &GpuContext,
    renderer: &mut Renderer,
    off: &Offscreen,
    scene: &mut GpuScene,
    settings: &RenderSettings,
    frames: u32,
    camera: impl Fn(u32) -> Camera,
    mut after: impl FnMut(&GpuScene),
) -> Result<RunTime> {
    let cpu_start = process_cpu_ns();
    let start = Instant::now();
    for i in 0..frames {
        let cam = camera(i);
        renderer.draw_frame(gpu, scene, (&off.targets, &off.view), (&cam, settings), FrameExtras::default())?;
        after(scene);
    }
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("waiting for the GPU: {e}"))?;
    gpu.check_errors()?;
    let per_frame = |ns: f64| ns / 1e6 / f64::from(frames);
    let cpu_ms = cpu_start.zip(process_cpu_ns()).map(|(a, b)| per_frame(b.saturating_sub(a) as f64));
    let wall_ms = per_frame(start.elapsed().as_nanos() as f64);
    renderer.refresh_gpu_times(&gpu.queue);
    Ok(RunTime { wall_ms, cpu_ms, gpu: renderer.gpu_times })
}

/// `renderers`: the main pass asking for pages, and a separate pass asking.
pub fn run(
    args: &BenchOptions,
    gpu: &GpuContext,
    (mut renderer, mut separate): (Renderer, Renderer),
    off: Offscreen,
    (frames, runs): (u32, u32),
) -> Result<VtReport> {
    let config = VtConfig::default();
    let mut cases = Vec::new();
    for model in BuiltinModel::THESIS.into_iter().filter(|m| args.includes(*m)) {
        let scene = Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() })?;
        for (detail, level) in [(SurfaceDetail::NormalMap, 1), (SurfaceDetail::Displacement, 16)] {
            let case = Case { model, scene: &scene, detail, level };
            cases.push(time_case(gpu, (&mut renderer, &mut separate), &off, case, (frames, runs, config))?);
        }
    }
    let fly_through_separate = fly_through(args, gpu, &mut separate, &off, config)?;
    let fly_through = fly_through(args, gpu, &mut renderer, &off, config)?;
    Ok(VtReport {
        adapter: gpu.adapter_name(),
        width: off.targets.width,
        height: off.targets.height,
        anisotropy: args.anisotropy,
        frames,
        runs,
        cases,
        fly_through,
        fly_through_separate,
    })
}

/// One case of virtual against direct: a model under a technique at a level.
struct Case<'a> {
    model: BuiltinModel,
    scene: &'a Scene,
    detail: SurfaceDetail,
    level: u32,
}

impl Case<'_> {
    /// The technique as the table names it.
    fn name(&self) -> String {
        let info = techniques::info(self.detail);
        let label = info.label.to_lowercase();
        match info.geometry {
            Geometry::Mesh => label,
            Geometry::Tessellated => format!("{label}, level {}", self.level),
        }
    }
}

/// The median of `value` over `runs`, where every run has one.
fn median_of(runs: &[RunTime], value: impl Fn(&RunTime) -> Option<f64>) -> Option<f64> {
    runs.iter().map(value).collect::<Option<Vec<_>>>().map(median)
}

impl GpuPassTimes {
    /// The medians of direct, virtual and separate-pass runs, where every run has its timers.
    fn of(runs: &[Vec<RunTime>; 3]) -> Option<Self> {
        Some(Self {
            direct_draw_ms: median_of(&runs[0], |t| t.gpu.draw_ms)?,
            virtual_draw_ms: median_of(&runs[1], |t| t.gpu.draw_ms)?,
            separate_draw_ms: median_of(&runs[2], |t| t.gpu.draw_ms)?,
            separate_feedback_ms: median_of(&runs[2], |t| t.gpu.feedback_ms)?,
        })
    }
}

impl CpuTimes {
    /// The medians of direct, virtual and separate-pass runs, where every run has a CPU time.
    fn of(runs: &[Vec<RunTime>; 3]) -> Option<Self> {
        Some(Self {
            direct_ms: median_of(&runs[0], |t| t.cpu_ms)?,
            virtual_ms: median_of(&runs[1], |t| t.cpu_ms)?,
            separate_ms: median_of(&runs[2], |t| t.cpu_ms)?,
        })
    }
}

/// `runs` runs of `frames` frames each way, direct, virtual and virtual with the separate
/// feedback pass alternating, each virtual texture settled first.
fn time_case(
    gpu: &GpuContext,
    (renderer, separate): (&mut Renderer, &mut Renderer),
    off: &Offscreen,
    case: Case,
    (frames, runs, config): (u32, u32, VtConfig),
) -> Result<VtCase> {
    let settings = RenderSettings { detail: case.detail, tess_level: case.level, ..Default::default() };
    let camera = |_| Camera::default();
    let mut direct = renderer.upload_scene(gpu, case.scene);
    run_frames(gpu, renderer, off, &mut direct, &settings, 1, camera, |_| {})?;
    let mut paged = renderer.upload_scene_virtual(gpu, case.scene, config)?;
    off.settle(gpu, renderer, &mut paged, &Camera::default(), &settings, 64)?;
    let mut paged_separate = separate.upload_scene_virtual(gpu, case.scene, config)?;
    off.settle(gpu, separate, &mut paged_separate, &Camera::default(), &settings, 64)?;
    let timed = |renderer: &mut Renderer, scene: &mut GpuScene| {
        run_frames(gpu, renderer, off, scene, &settings, frames, camera, |_| {})
    };
    let mut runs_of = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..runs.max(1) {
        runs_of[0].push(timed(renderer, &mut direct)?);
        runs_of[1].push(timed(renderer, &mut paged)?);
        runs_of[2].push(timed(separate, &mut paged_separate)?);
    }
    let [direct_runs_ms, virtual_runs_ms, separate_runs_ms] =
        runs_of.each_ref().map(|r| r.iter().map(|t| t.wall_ms).collect::<Vec<_>>());
    let [direct_ms, virtual_ms, separate_ms] =
        [&direct_runs_ms, &virtual_runs_ms, &separate_runs_ms].map(|r| median(r.clone()));
    let cpu = CpuTimes::of(&runs_of);
    let gpu_times = GpuPassTimes::of(&runs_of);
    let name = case.name();
    eprintln!(
        "  {} {name}: direct {direct_ms:.2} ms, virtual {virtual_ms:.2} ms, with the separate pass {separate_ms:.2} ms{}",
        case.model.name(),
        cpu.as_ref().map_or(String::new(), |c| format!(
            "; CPU {:.2}, {:.2}, {:.2} ms",
            c.direct_ms, c.virtual_ms, c.separate_ms
        ))
    );
    Ok(VtCase {
        model: case.model.name().into(),
        technique: name,
        direct_ms,
        virtual_ms,
        separate_ms,
        direct_runs_ms,
        virtual_runs_ms,
        separate_runs_ms,
        fps_ratio: direct_ms / virtual_ms,
        cpu,
        gpu: gpu_times,
    })
}

/// The fly-through: the sphere under the procedural rock, approached from afar to a few
/// hundredths of a unit above the surface while orbiting, so pages of every level stream.
fn fly_through(
    args: &BenchOptions,
    gpu: &GpuContext,
    renderer: &mut Renderer,
    off: &Offscreen,
    config: VtConfig,
) -> Result<FlyThrough> {
    let fly_frames = if args.quick { 40 } else { 160 };
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Sphere),
        material: Some("procedural".into()),
        ..Default::default()
    };
    let scene = Scene::load(&spec)?;
    let mut paged = renderer.upload_scene_virtual(gpu, &scene, config)?;
    let settings = RenderSettings::default();
    let path = |i: u32| {
        let t = i as f32 / fly_frames as f32;
        let angle = t * std::f32::consts::PI;
        let distance = 3.5 - 2.4 * t.min(0.8) / 0.8;
        let eye = Vec3::new(angle.sin() * distance, 0.4 - 0.3 * t, angle.cos() * distance);
        let target = eye.normalize() * 0.9 + Vec3::new(angle.cos(), 0.0, -angle.sin()) * 0.3 * t;
        Camera::looking_at(eye, target, 50f32.to_radians())
    };
    let mut hit_sum = 0.0;
    let start = Instant::now();
    run_frames(gpu, renderer, off, &mut paged, &settings, fly_frames, path, |s| {
        hit_sum += s.virtual_materials[0].stats().hit_rate;
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let vm = &paged.virtual_materials[0];
    let mut latencies = vm.latencies().to_vec();
    latencies.sort_unstable();
    let layout = vm.layout();
    let virtual_texels = f64::from(layout.width) * f64::from(layout.height);
    let cache_texels = f64::from(config.slots) * 128.0 * 128.0;
    let stats = vm.stats();
    Ok(FlyThrough {
        material: vm.name.clone(),
        frames: fly_frames,
        seconds,
        faults: stats.faults_total,
        uploads: stats.uploads_total,
        uploads_per_second: stats.uploads_total as f64 / seconds,
        latency_p50: percentile(&latencies, 0.5),
        latency_p95: percentile(&latencies, 0.95),
        latency_p99: percentile(&latencies, 0.99),
        mean_hit_rate: hit_sum / f64::from(fly_frames),
        final_lod_bias: stats.lod_bias,
        frames_to_settle: frames_to_settle(gpu, renderer, off, &scene, config, &path(fly_frames))?,
        virtual_to_cache: virtual_texels / cache_texels,
        gpu_bytes: stats.gpu_bytes,
    })
}

/// Frames a settled texture must stay settled: the main pass's requests come from one pixel
/// of each tile a frame, so one frame without a miss says little until every pixel has asked.
const SETTLED_FOR: u32 = crate::render::materials::feedback::TILE * crate::render::materials::feedback::TILE;

/// Frames from a fresh upload of `scene` (its pinned levels only) until its texture settles
/// at `camera` and stays settled for `SETTLED_FOR` frames (at most 300).
fn frames_to_settle(
    gpu: &GpuContext,
    renderer: &mut Renderer,
    off: &Offscreen,
    scene: &Scene,
    config: VtConfig,
    camera: &Camera,
) -> Result<u32> {
    let mut paged = renderer.upload_scene_virtual(gpu, scene, config)?;
    let settings = RenderSettings::default();
    let (mut since, mut frame) = (None, 0);
    while frame < 300 {
        frame += 1;
        run_frames(gpu, renderer, off, &mut paged, &settings, 1, |_| *camera, |_| {})?;
        since = match (paged.virtual_textures_settled(), since) {
            (true, None) => Some(frame),
            (true, s) => s,
            (false, _) => None,
        };
        if let Some(s) = since.filter(|s| frame - s + 1 >= SETTLED_FOR) {
            return Ok(s);
        }
    }
    Ok(frame)
}

pub fn markdown(r: &VtReport) -> String {
    let mut out = format!(
        "Adapter: {}, {}×{}, anisotropy {}; {} runs of {} frames a case, direct and virtual runs alternating; medians. The virtual texture's page requests come from the main pass; the separate-pass columns ask from a separate feedback pass instead. CPU: the process's CPU time a frame, all threads (on a CPU adapter, the frame's cost without the time other work took from it). GPU: the timestamp queries of each run's last frame, per pass: the main pass, and for the separate-pass runs the main pass + the feedback pass.\n\n| model | test | direct ms/frame | virtual ms/frame | virtual fps / direct fps | separate pass: ms/frame | fps / direct fps | CPU ms/frame: direct / virtual / separate | direct CPU / virtual CPU | GPU ms: direct / virtual / separate + feedback pass |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        r.adapter, r.width, r.height, r.anisotropy, r.runs, r.frames
    );
    let pct = |x: f64| super::significant(x * 100.0);
    for c in &r.cases {
        let (cpu, cpu_ratio) = c.cpu.as_ref().map_or(("–".into(), "–".into()), |t| {
            let ms = [t.direct_ms, t.virtual_ms, t.separate_ms].map(super::significant);
            (ms.join(" / "), format!("{} %", pct(t.direct_ms / t.virtual_ms)))
        });
        let gpu = c.gpu.as_ref().map_or("–".into(), |t| {
            let [d, v, s, f] = [t.direct_draw_ms, t.virtual_draw_ms, t.separate_draw_ms, t.separate_feedback_ms]
                .map(super::significant);
            format!("{d} / {v} / {s} + {f}")
        });
        out += &format!(
            "| {} | {} | {} | {} | {} % | {} | {} % | {cpu} | {cpu_ratio} | {gpu} |\n",
            c.model,
            c.technique,
            super::significant(c.direct_ms),
            super::significant(c.virtual_ms),
            pct(c.fps_ratio),
            super::significant(c.separate_ms),
            pct(c.direct_ms / c.separate_ms),
        );
    }
    out += &fly_through_line(&r.fly_through, "");
    out += &fly_through_line(&r.fly_through_separate, ", the page requests from a separate pass");
    out
}

fn fly_through_line(f: &FlyThrough, how: &str) -> String {
    format!(
        "\nFly-through over the {} on the sphere{how}, {} frames in {:.1} s: {} faults, {} uploads ({} a second), fault latency p50 {} / p95 {} / p99 {} frames, mean hit rate {:.1} %, final LOD bias {}, settled at the last view from the pinned levels in {} frames, virtual texture {}× the cache, {:.0} MiB of GPU texture memory.\n",
        f.material,
        f.frames,
        f.seconds,
        f.faults,
        f.uploads,
        super::significant(f.uploads_per_second),
        f.latency_p50,
        f.latency_p95,
        f.latency_p99,
        f.mean_hit_rate * 100.0,
        f.final_lod_bias,
        f.frames_to_settle,
        super::significant(f.virtual_to_cache),
        f.gpu_bytes as f64 / f64::from(1u32 << 20)
    )
}

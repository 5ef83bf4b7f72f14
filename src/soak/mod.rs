//! `tessera soak`: the renderer offscreen along a seeded random path, counting what a long
//! session does to it. Every frame moves the camera; every few frames the technique, the
//! tessellation level or the target size changes; every so often another model or material
//! is loaded and uploaded as the viewer does it; every scene reads its material through a
//! 16-slot virtual texture, which the view overfills (pages miss, a full cache refuses them or
//! evicts others, and the LOD bias rises); and halfway through, a broken edit lands in a
//! working copy of the shaders (`--shader-dir`), whose reload must be refused while frames go
//! on with the old shaders. The report counts wgpu validation errors, memory from frame
//! [`RSS_FRAME`] on, every [`READING_EVERY`] frames and at the end, GPU bytes, frame times and
//! page faults.
//!
//! The path is made up front from the seed alone ([`plan`]), so two runs with one seed do the
//! same things in the same order, and its checksum says so. Nothing here knows of clap: the
//! CLI fills a [`SoakConfig`] and prints the [`SoakReport`].

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, Result, anyhow, bail};
use glam::Vec3;
use serde::Serialize;

use crate::assets::models::BuiltinModel;
use crate::gpu::GpuContext;
use crate::render::materials::virtual_texture::VtConfig;
use crate::render::pipelines::shaders::{Composition, embedded};
use crate::render::{GpuScene, HEADLESS_FORMAT, Offscreen, Renderer, RendererConfig, ShaderSource};
use crate::scene::camera::Camera;
use crate::scene::material::MapOverrides;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail};
use crate::tess::triangle_count;

mod memory;
mod path;
mod report;
mod shader_copy;

pub use memory::*;
pub use path::*;
pub use report::*;
use shader_copy::*;

/// The frame after which the first memory reading is taken.
pub const RSS_FRAME: u64 = 100;
/// Runs this long or longer fail when memory grows by more than [`GROWTH_LIMIT_PERCENT`]
/// from the first readings to the last ([`MemoryGrowth`]); shorter runs report the growth
/// without judging it (frame 100 is too close to the end to tell growth from noise).
pub const RSS_CHECK_MIN_FRAMES: u64 = 200;
/// The growth judged is that of what tessera holds, floor to floor (see [`MemoryGrowth`]).
pub const GROWTH_LIMIT_PERCENT: f64 = 5.0;
/// After frame [`RSS_FRAME`], memory is read every this many frames, so that the growth can
/// be judged on the lowest readings rather than on two (see [`MemoryGrowth`]).
pub const READING_EVERY: u64 = 50;
/// Before each memory reading the path goes back to its starting scene, size and technique,
/// and changes nothing but the camera for this many frames, so that the readings compare like
/// with like.
pub const QUIET_FRAMES: u64 = 8;
/// Frames rendered between the broken shader edit and the restoring one.
pub const FRAMES_ON_OLD_SHADERS: u64 = 4;

/// The models and materials the path loads.
pub const MODELS: [BuiltinModel; 3] = BuiltinModel::THESIS;
pub const MATERIALS: [&str; 3] = ["bricks", "cobblestone", "procedural"];
/// The path's starting scene, to which it returns before each memory reading.
const BASE_MODEL: BuiltinModel = BuiltinModel::Sphere;
const BASE_MATERIAL: &str = "procedural";
const BASE_TECHNIQUE: SurfaceDetail = SurfaceDetail::NormalMap;
/// Shader files the broken edit may land in: each reaches an entry shader whose change the
/// renderer's reload check sees (a technique's file, feedback.wgsl or tess_pattern.wgsl).
const BREAKABLE: [&str; 8] = [
    "mesh_vertex.wgsl",
    "techniques/displacement.wgsl",
    "tess_pattern.wgsl",
    "shading.wgsl",
    "lighting/blinn_phong.wgsl",
    "frame.wgsl",
    "material_vt.wgsl",
    "tess_common.wgsl",
];
/// The entry shaders that the reload builds: the pipelines' and the pattern pre-pass's.
fn reloaded_entries() -> impl Iterator<Item = &'static str> {
    crate::render::pipelines::shaders::material_shaders().chain(["tess_pattern.wgsl"])
}
/// Broken WGSL appended to the file: (what is wrong, the text).
const BREAKAGES: [(&str, &str); 3] = [
    ("syntax error", "fn soak_broken( {\n"),
    ("type error", "fn soak_broken() -> f32 { return 1u; }\n"),
    ("unknown name", "const soak_broken: f32 = soak_no_such_value;\n"),
];
const DISPLACE_RATIOS: [f32; 5] = [0.0, 0.06, 0.15, 0.3, -0.06];

/// What a soak run does. [`Default`] is what `tessera soak` runs without options.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakConfig {
    pub frames: u64,
    pub seed: u64,
    /// Shortest and longest side of the offscreen target, in pixels; it is resized every few
    /// frames to a random size in this range.
    pub min_size: u32,
    pub max_size: u32,
    /// Virtual texture cache slots of every scene (one material each).
    pub vt_slots: u32,
    /// MSAA samples wanted.
    pub msaa: u32,
    /// The most triangles a displaced frame may generate: the path lowers the tessellation
    /// level on the meshes where a level would exceed it (the sphere has 5120 patches).
    pub max_triangles: u64,
    /// The shaders to start from (`None`: the built-in ones). They are copied into a temporary
    /// folder, and the broken edit is made there, never here.
    pub shader_dir: Option<PathBuf>,
    /// A leak made on purpose every frame, so that a test can show the memory check fails.
    pub leak: Option<Leak>,
}

/// What [`SoakConfig::leak`] leaks each frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leak {
    /// 64 KiB of Rust heap.
    Bytes,
    /// One sampler: a few hundred bytes of heap, one more live object on the device.
    Objects,
}

impl Default for SoakConfig {
    fn default() -> Self {
        Self {
            frames: 300,
            seed: 1,
            min_size: 64,
            max_size: 256,
            vt_slots: 16,
            msaa: 4,
            max_triangles: 500_000,
            shader_dir: None,
            leak: None,
        }
    }
}

impl SoakConfig {
    fn check(&self) -> Result<()> {
        if self.frames == 0 {
            bail!("a soak needs at least one frame");
        }
        if self.min_size > self.max_size {
            bail!(
                "the target sizes {}..={} are an empty range (--min-size is above --max-size)",
                self.min_size,
                self.max_size
            );
        }
        if self.min_size == 0 || self.max_size > 16384 {
            bail!("the target sizes {}..={} are not within 1..=16384", self.min_size, self.max_size);
        }
        if self.vt_slots < 2 {
            bail!("{} virtual texture slots: at least 2 are needed", self.vt_slots);
        }
        Ok(())
    }

    fn base_size(&self) -> (u32, u32) {
        let s = (self.min_size + self.max_size) / 2;
        (s, s)
    }

    /// The highest level at or below `level` whose displaced `model` stays within
    /// `max_triangles`, or an eighth of it in wireframe (llvmpipe draws lines slowly: the
    /// sphere at level 8 in wireframe takes seconds a frame).
    fn capped_level(&self, model: BuiltinModel, level: u32, wireframe: bool) -> u32 {
        let patches = model.triangle_count() as u64;
        let budget = if wireframe { self.max_triangles / 8 } else { self.max_triangles };
        let mut n = level.clamp(1, crate::tess::MAX_LEVEL);
        while n > 1 && patches * u64::from(triangle_count(n)) > budget {
            n -= 1;
        }
        n
    }
}

/// The scene's virtual texture counters, added to `totals` when the scene goes.
struct SceneVt {
    /// Resident pages of each material right after upload (the pinned levels).
    initial_resident: Vec<usize>,
}

impl SceneVt {
    fn new(scene: &GpuScene) -> Self {
        Self { initial_resident: scene.virtual_materials.iter().map(|m| m.stats().resident_pages).collect() }
    }

    fn add_to(&self, scene: &GpuScene, totals: &mut VtTotals) {
        for (m, initial) in scene.virtual_materials.iter().zip(&self.initial_resident) {
            totals.page_faults += m.stats().faults_total;
            totals.uploads += m.stats().uploads_total;
            totals.evictions +=
                (*initial as u64 + m.stats().uploads_total).saturating_sub(m.stats().resident_pages as u64);
        }
    }

    fn lod_bias(scene: &GpuScene) -> f32 {
        scene.virtual_materials.iter().map(|m| m.stats().lod_bias).fold(0.0, f32::max)
    }
}

fn load_scene(
    gpu: &GpuContext,
    renderer: &Renderer,
    step: &Step,
    settings: &RenderSettings,
    vt: VtConfig,
) -> Result<(Scene, GpuScene)> {
    let spec = SceneSpec {
        model: ModelChoice::Builtin(step.model),
        material: Some(step.material.to_string()),
        overrides: MapOverrides::default(),
    };
    crate::render::load_scene(gpu, renderer, &spec, Some(vt), Some(settings.detail))
}

fn settings_of(step: &Step) -> RenderSettings {
    RenderSettings {
        detail: step.detail,
        tess_level: step.tess_level,
        displace_ratio: step.displace_ratio,
        wireframe: step.wireframe,
        ..Default::default()
    }
}

/// Runs the soak. Validation errors, memory growth and a shader edit that was not refused do
/// not stop the run: they are counted, and [`SoakReport::failures`] names them. Errors that
/// stop it (no adapter, a bundled asset that does not load) are returned.
pub fn run(config: &SoakConfig) -> Result<SoakReport> {
    config.check()?;
    let start = Instant::now();
    let steps = plan(config);
    let mut run = SoakRun::start(config, &steps[0])?;
    let setup_s = start.elapsed().as_secs_f64();
    let memory = memory_frames(config.frames);
    let run_start = Instant::now();
    for (i, step) in steps.iter().enumerate() {
        let frame_no = i as u64 + 1;
        let t = Instant::now();
        if let Some(prev) = i.checked_sub(1).map(|p| &steps[p]) {
            run.change(step, prev)?;
        }
        run.edit_shaders(step, frame_no)?;
        run.draw(step, frame_no)?;
        run.leak(config.leak);
        if memory.contains(&frame_no) {
            run.sample_memory(step, frame_no);
        }
        run.tally.path.extend(step.changes.iter().map(|c| PathEvent { frame: frame_no, change: c.clone() }));
        run.tally.times.push(t.elapsed().as_secs_f64() * 1000.0);
        if frame_no.is_multiple_of(100) {
            let (s, errors) = (run_start.elapsed().as_secs_f64(), run.tally.error_count);
            log::info!("soak: frame {frame_no}/{}, {s:.1} s, {errors} error(s)", config.frames);
        }
    }
    Ok(run.report(config, path_checksum(&steps), (setup_s, run_start.elapsed().as_secs_f64())))
}

/// What a run counts as it goes.
#[derive(Default)]
struct Tally {
    /// The first few wgpu errors, and how many there were.
    errors: Vec<String>,
    error_count: u64,
    totals: VtTotals,
    counts: PathCounts,
    samples: Vec<MemorySample>,
    /// Milliseconds per frame.
    times: Vec<f64>,
    blank_frames: Vec<u64>,
    max_triangles: u64,
    clamped: u64,
    allocated_peak: Option<u64>,
    edit: Option<ShaderEditReport>,
    /// The broken file's text, until it is put back.
    original: Option<String>,
    path: Vec<PathEvent>,
}

impl Tally {
    fn add_errors(&mut self, new_errors: Vec<String>) {
        self.error_count += new_errors.len() as u64;
        let room = 10usize.saturating_sub(self.errors.len());
        self.errors.extend(new_errors.into_iter().take(room));
    }
}

/// A soak run between its frames: the renderer, the scene on it, the target and the tally.
struct SoakRun {
    gpu: GpuContext,
    renderer: Renderer,
    vt: VtConfig,
    shaders: ShaderCopy,
    /// Held as the viewer holds its scene, though only the GPU side is drawn.
    scene: Scene,
    gpu_scene: GpuScene,
    scene_vt: SceneVt,
    offscreen: Offscreen,
    tally: Tally,
}

impl SoakRun {
    /// The shader copy, the GPU, the renderer and the first step's scene and target.
    fn start(config: &SoakConfig, first: &Step) -> Result<Self> {
        let shaders = ShaderCopy::new(config.shader_dir.as_deref())?;
        if sources_invalid(&shaders.dir) {
            bail!("the shaders to start from do not validate");
        }
        let gpu = GpuContext::headless()?;
        let mut renderer_config = RendererConfig::new(HEADLESS_FORMAT);
        renderer_config.msaa = config.msaa;
        renderer_config.shaders = ShaderSource::from_dir(&shaders.dir);
        let mut renderer = Renderer::new(&gpu, renderer_config)?;
        // Frames build pipelines as they first draw with them, a bounded set that would fill
        // in over the path and read as growth; built up front, what grows is what leaks.
        renderer.build_every_default_pipeline(&gpu);
        let vt = VtConfig { slots: config.vt_slots, ..Default::default() };
        let (scene, gpu_scene) = load_scene(&gpu, &renderer, first, &settings_of(first), vt)?;
        let scene_vt = SceneVt::new(&gpu_scene);
        let offscreen = Offscreen::try_new(&gpu, &renderer, first.size.0, first.size.1)?;
        let mut tally = Tally {
            totals: VtTotals { slots: vt.slots, ..Default::default() },
            counts: PathCounts { scene_loads: 1, ..Default::default() },
            ..Default::default()
        };
        tally.add_errors(gpu.take_errors());
        Ok(Self { gpu, renderer, vt, shaders, scene, gpu_scene, scene_vt, offscreen, tally })
    }

    /// The step's switches, resize and reload, counted.
    fn change(&mut self, step: &Step, prev: &Step) -> Result<()> {
        let counts = &mut self.tally.counts;
        if step.detail != prev.detail || step.wireframe != prev.wireframe {
            counts.technique_switches += 1;
        }
        if step.detail == SurfaceDetail::Displacement && step.tess_level != prev.tess_level {
            counts.level_changes += 1;
        }
        if step.resize {
            counts.resizes += 1;
            self.offscreen = Offscreen::try_new(&self.gpu, &self.renderer, step.size.0, step.size.1)?;
        }
        if step.reload {
            counts.model_reloads += u64::from(step.model != prev.model);
            counts.material_reloads += u64::from(step.material != prev.material);
            counts.scene_loads += 1;
            self.scene_vt.add_to(&self.gpu_scene, &mut self.tally.totals);
            // As the viewer does: the new scene is loaded and uploaded, then replaces the old.
            (self.scene, self.gpu_scene) = load_scene(&self.gpu, &self.renderer, step, &settings_of(step), self.vt)?;
            self.scene_vt = SceneVt::new(&self.gpu_scene);
        }
        Ok(())
    }

    /// The step's shader edit: a broken file written, or the original put back, each followed
    /// by the renderer's reload check.
    fn edit_shaders(&mut self, step: &Step, frame_no: u64) -> Result<()> {
        let shaders = &self.shaders;
        match &step.shader {
            Some(ShaderEdit::Break { file, kind }) => {
                let text = shaders.read(file)?;
                let snippet = BREAKAGES.iter().find(|b| b.0 == *kind).map_or("", |b| b.1);
                shaders.write(file, &format!("{text}\n{snippet}"), shaders.base_time + Duration::from_secs(60))?;
                self.tally.original = Some(text);
                let edit_invalid = sources_invalid(&shaders.dir);
                let reloaded = self.renderer.reload_shaders_if_changed(&self.gpu);
                log::info!("soak: broke {file} ({kind}); reload {}", if reloaded { "TAKEN" } else { "refused" });
                self.tally.edit = Some(ShaderEditReport {
                    frame: frame_no,
                    file: file.to_string(),
                    breakage: kind.to_string(),
                    edit_invalid,
                    reload_refused: !reloaded,
                    frames_on_old_shaders: 0,
                    blank_frames_on_old_shaders: 0,
                    restored_frame: None,
                    restored_reload_ok: false,
                });
            }
            Some(ShaderEdit::Restore { file }) => {
                let text =
                    self.tally.original.take().ok_or_else(|| anyhow!("{file}: restored before it was broken"))?;
                shaders.write(file, &text, shaders.base_time + Duration::from_secs(120))?;
                let reloaded = self.renderer.reload_shaders_if_changed(&self.gpu);
                self.tally.counts.shader_reloads += u64::from(reloaded);
                if let Some(e) = &mut self.tally.edit {
                    e.restored_frame = Some(frame_no);
                    e.restored_reload_ok = reloaded;
                }
            }
            None => {}
        }
        Ok(())
    }

    /// One frame of the step, read back and judged: wgpu errors, a blank frame, what it drew.
    fn draw(&mut self, step: &Step, frame_no: u64) -> Result<()> {
        let settings = settings_of(step);
        let (image, stats) =
            self.offscreen.render(&self.gpu, &mut self.renderer, &mut self.gpu_scene, &step.camera, &settings)?;
        let new_errors = self.gpu.take_errors();
        if !new_errors.is_empty() {
            log::error!("soak: frame {frame_no}: {} wgpu error(s)", new_errors.len());
        }
        let t = &mut self.tally;
        t.add_errors(new_errors);
        // A filled surface is never one colour; a wireframe seen from close up may be.
        let first_pixel = &image.rgba[..4];
        let blank = !step.wireframe && image.rgba.chunks_exact(4).all(|p| p == first_pixel);
        if blank {
            log::error!("soak: frame {frame_no} came out blank");
            t.blank_frames.push(frame_no);
        }
        if let Some(e) = &mut t.edit
            && e.restored_frame.is_none()
        {
            e.frames_on_old_shaders += 1;
            e.blank_frames_on_old_shaders += u64::from(blank);
        }
        t.max_triangles = t.max_triangles.max(stats.triangles);
        t.clamped += u64::from(stats.tess_clamped);
        t.totals.max_lod_bias = t.totals.max_lod_bias.max(SceneVt::lod_bias(&self.gpu_scene));
        if let Some((bytes, _)) = allocator(&self.gpu) {
            t.allocated_peak = Some(t.allocated_peak.unwrap_or(0).max(bytes));
        }
        Ok(())
    }

    /// The leak a test asked for, if any.
    fn leak(&self, leak: Option<Leak>) {
        match leak {
            Some(Leak::Bytes) => std::mem::forget(std::hint::black_box(vec![1u8; 64 << 10])),
            Some(Leak::Objects) => std::mem::forget(self.gpu.device.create_sampler(&Default::default())),
            None => {}
        }
    }

    /// A memory reading after the step's frame.
    fn sample_memory(&mut self, step: &Step, frame_no: u64) {
        let alloc = allocator(&self.gpu);
        let r = &self.renderer;
        self.tally.samples.push(MemorySample {
            frame: frame_no,
            rss_bytes: proc_status_bytes("VmRSS:"),
            rss_trimmed_bytes: trimmed_rss(),
            heap_bytes: heap_in_use(),
            rust_heap_bytes: rust_heap_in_use(),
            gpu_objects: GpuObjects::of(&self.gpu.device),
            scene_texture_bytes: self.gpu_scene.texture_bytes(),
            target_texture_bytes: crate::render::record::targets::target_bytes(
                r.color_format,
                r.samples,
                step.size.0,
                step.size.1,
                false,
            ),
            scene_buffer_bytes: scene_buffer_bytes(&self.gpu_scene),
            gpu_allocated_bytes: alloc.map(|a| a.0),
            gpu_allocations: alloc.map(|a| a.1),
        });
    }

    /// The report, once the last frame is drawn and the last scene dropped.
    fn report(mut self, config: &SoakConfig, checksum: u64, (setup_s, run_s): (f64, f64)) -> SoakReport {
        self.scene_vt.add_to(&self.gpu_scene, &mut self.tally.totals);
        drop(self.scene);
        let late = self.gpu.take_errors();
        let mut t = self.tally;
        t.add_errors(late);
        let memory_end = *t.samples.last().expect("the last frame is always sampled");
        let memory_at_rss_frame = t.samples.iter().copied().find(|s| s.frame == RSS_FRAME && config.frames > RSS_FRAME);
        SoakReport {
            frames: config.frames,
            seed: config.seed,
            adapter: self.gpu.adapter_name(),
            min_size: config.min_size,
            max_size: config.max_size,
            msaa: self.renderer.samples,
            max_triangles: config.max_triangles,
            setup_s,
            run_s,
            fps: config.frames as f64 / run_s.max(1e-9),
            frame_times: FrameTimes::of(&t.times),
            validation_errors: t.error_count,
            error_samples: t.errors,
            memory_growth: MemoryGrowth::new(&t.samples, config.frames),
            memory_at_rss_frame,
            memory_end,
            memory_readings: t.samples.clone(),
            rss_peak_bytes: proc_status_bytes("VmHWM:"),
            gpu_allocated_peak_bytes: t.allocated_peak,
            vt: t.totals,
            os_page_faults: os_page_faults(),
            counts: t.counts,
            max_triangles_drawn: t.max_triangles,
            tess_clamped_frames: t.clamped,
            blank_frames: t.blank_frames,
            shader_edit: t.edit,
            path_checksum: format!("{checksum:016x}"),
            path: t.path,
        }
    }
}

#[cfg(test)]
mod tests;

//! `tessera soak`: the renderer offscreen along a seeded random path, counting what a long
//! session does to it. Every frame moves the camera; every few frames the technique, the
//! tessellation level or the target size changes; every so often another model or material
//! is loaded and uploaded as the viewer does it; every scene reads its material through a
//! 16-slot virtual texture, which the view overfills (pages miss, a full cache refuses them or
//! evicts others, and the LOD bias rises); and halfway through, a broken edit lands in a
//! working copy of the shaders (`--shader-dir`), whose reload must be refused while frames go
//! on with the old shaders. The report counts wgpu validation errors, memory at frame
//! [`RSS_FRAME`] and at the end, GPU bytes, frame times and page faults.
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
use crate::render::shaders::{Composition, embedded};
use crate::render::vt_gpu::VtConfig;
use crate::render::{GpuScene, HEADLESS_FORMAT, Offscreen, Renderer, RendererConfig, ShaderSource};
use crate::scene::camera::Camera;
use crate::scene::material::MapOverrides;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, Technique};
use crate::tess::triangle_count;

/// The frame after which the first memory reading is taken.
pub const RSS_FRAME: u64 = 100;
/// Runs this long or longer fail when memory grows by more than [`GROWTH_LIMIT_PERCENT`]
/// from frame [`RSS_FRAME`] to the end; shorter runs report the growth without judging it
/// (frame 100 is too close to the end to tell growth from noise).
pub const RSS_CHECK_MIN_FRAMES: u64 = 200;
/// The growth judged is the C heap's bytes in use where glibc tells them, and resident
/// memory elsewhere (see [`MemoryGrowth`]).
pub const GROWTH_LIMIT_PERCENT: f64 = 5.0;
/// Before each memory reading the path goes back to its starting scene, size and technique,
/// and changes nothing but the camera for this many frames, so that the two readings compare
/// like with like.
pub const QUIET_FRAMES: u64 = 8;
/// Frames rendered between the broken shader edit and the restoring one.
pub const FRAMES_ON_OLD_SHADERS: u64 = 4;

/// The models and materials the path loads.
pub const MODELS: [BuiltinModel; 3] = BuiltinModel::ALL;
pub const MATERIALS: [&str; 3] = ["bricks", "cobblestone", "procedural"];
/// The path's starting scene, to which it returns before each memory reading.
const BASE_MODEL: BuiltinModel = BuiltinModel::Sphere;
const BASE_MATERIAL: &str = "procedural";
const BASE_TECHNIQUE: Technique = Technique::NormalMap;
/// Shader files the broken edit may land in: each reaches an entry shader whose change the
/// renderer's reload check sees (`surface.wgsl`, `displace.wgsl` or `tess_pattern.wgsl`).
const BREAKABLE: [&str; 8] = [
    "surface.wgsl",
    "displace.wgsl",
    "tess_pattern.wgsl",
    "shading.wgsl",
    "lighting/blinn_phong.wgsl",
    "frame.wgsl",
    "material_vt.wgsl",
    "tess_common.wgsl",
];
/// The entry shaders that the reload builds.
const RELOADED_ENTRIES: [&str; 3] = ["surface.wgsl", "displace.wgsl", "tess_pattern.wgsl"];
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

/// SplitMix64 (Steele, Lea and Flood 2014): small, fast and good enough to pick a path.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `lo..=hi`.
    pub fn range(&mut self, lo: u64, hi: u64) -> u64 {
        lo + self.next_u64() % (hi - lo + 1)
    }

    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.range(0, items.len() as u64 - 1) as usize]
    }
}

/// What a frame of the path changes before it is drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum ShaderEdit {
    /// Append broken WGSL to this file; the reload must be refused.
    Break { file: &'static str, kind: &'static str },
    /// Put the file back as it was; the reload must succeed.
    Restore { file: &'static str },
}

/// One frame of the path: the state it is drawn in, and what changed on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub camera: Camera,
    pub model: BuiltinModel,
    pub material: &'static str,
    /// Load the scene (`model`, `material`) before this frame.
    pub reload: bool,
    pub size: (u32, u32),
    /// Make a new offscreen target of `size` before this frame.
    pub resize: bool,
    pub technique: Technique,
    /// The level drawn (already capped for the model).
    pub tess_level: u32,
    pub displace_ratio: f32,
    pub wireframe: bool,
    pub shader: Option<ShaderEdit>,
    /// The changes, in words, for the report.
    pub changes: Vec<String>,
}

/// A random walk around the model: spherical coordinates about the origin, always at least
/// 2.3 units away (the model fits in the unit box, whose corners are √3 away, plus the largest
/// displacement of 0.3), looking at a point near the origin.
struct Walk {
    azimuth: f32,
    elevation: f32,
    radius: f32,
    fov_deg: f32,
    aim: Vec3,
}

const MIN_RADIUS: f32 = 2.3;
const MAX_RADIUS: f32 = 5.0;

impl Walk {
    fn step(&mut self, rng: &mut Rng) -> Camera {
        // Now and then a jump to another side: the virtual texture then needs other pages.
        if rng.chance(0.08) {
            self.azimuth = rng.uniform(0.0, std::f32::consts::TAU);
            self.elevation = rng.uniform(-1.0, 1.0);
        }
        self.azimuth = (self.azimuth + rng.uniform(-0.25, 0.25)).rem_euclid(std::f32::consts::TAU);
        self.elevation = (self.elevation + rng.uniform(-0.1, 0.1)).clamp(-1.2, 1.2);
        self.radius = (self.radius + rng.uniform(-0.15, 0.15)).clamp(MIN_RADIUS, MAX_RADIUS);
        self.fov_deg = (self.fov_deg + rng.uniform(-4.0, 4.0)).clamp(20.0, 70.0);
        let jitter = Vec3::new(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03));
        self.aim = (self.aim + jitter).clamp(Vec3::splat(-0.3), Vec3::splat(0.3));
        let (s, c) = self.elevation.sin_cos();
        let position = Vec3::new(c * self.azimuth.sin(), s, c * self.azimuth.cos()) * self.radius;
        Camera::looking_at(position, self.aim, self.fov_deg.to_radians())
    }
}

/// The frame numbers (1-based) after which memory is read: [`RSS_FRAME`] when the run goes
/// past it, and the last frame.
pub fn memory_frames(frames: u64) -> Vec<u64> {
    let mut v = Vec::new();
    if frames > RSS_FRAME {
        v.push(RSS_FRAME);
    }
    v.push(frames);
    v
}

/// The first of the quiet frames before a memory reading after frame `m`.
fn quiet_from(m: u64) -> u64 {
    m.saturating_sub(QUIET_FRAMES - 1).max(1)
}

/// Frames of the warm-up tour (see [`plan`]).
pub const TOUR_FRAMES: u64 = 2 * (MODELS.len() * MATERIALS.len()) as u64;

/// The warm-up tour's frames: just before the quiet frames of the first memory reading, in
/// runs that have one.
pub fn tour(frames: u64) -> Option<std::ops::Range<u64>> {
    let end = quiet_from(RSS_FRAME);
    (frames > RSS_FRAME).then(|| end - TOUR_FRAMES..end)
}

/// Whether frame `f` belongs to a fixed stretch: the tour or the quiet frames before a memory
/// reading, where the random changes wait.
fn fixed(frames: u64, f: u64) -> bool {
    tour(frames).is_some_and(|t| t.contains(&f))
        || memory_frames(frames).iter().any(|&m| (quiet_from(m)..=m).contains(&f))
}

/// The frame of the broken shader edit (about halfway), or `None` when the run is too short
/// to fit it and the restoring edit outside the fixed stretches.
pub fn shader_edit_frame(frames: u64) -> Option<u64> {
    let mut b = (frames / 2).max(2);
    while b + FRAMES_ON_OLD_SHADERS <= frames {
        if (b..=b + FRAMES_ON_OLD_SHADERS).all(|f| !fixed(frames, f)) {
            return Some(b);
        }
        b += 1;
    }
    None
}

fn pick_level(rng: &mut Rng) -> u32 {
    let r = rng.unit();
    let level = if r < 0.6 {
        rng.range(1, 8)
    } else if r < 0.85 {
        rng.range(9, 24)
    } else {
        rng.range(25, 64)
    };
    level as u32
}

/// The whole path of a run, from the seed alone.
///
/// Every frame moves the camera ([`Walk`]). Every 3 to 8 frames the technique changes (one
/// time in ten to a wireframe), with a new level and displace ratio for displacement, and
/// every 2 to 5 frames a displaced surface gets a new level: three in five from 1..=8, one in
/// four from 9..=24, the rest from 25..=64, lowered to the triangle cap of the model. Every 3
/// to 7 frames the target gets a random size; every 15 to 40 frames the model, the material or
/// both change. Halfway, one shader file gets a broken edit for [`FRAMES_ON_OLD_SHADERS`]
/// frames (drawn without wireframe, so that a blank frame means something).
///
/// Memory is read after frame [`RSS_FRAME`] and after the last: before each reading the path
/// goes back to its starting scene, size and technique for [`QUIET_FRAMES`] frames, and
/// before the first, a warm-up tour draws every model in every material displaced at its top
/// level at the largest size, filled and in wireframe, so that the costliest frames the rest
/// of the path can bring have been drawn before the first reading, and the growth after it
/// counts what accumulates rather than what is reached once.
pub fn plan(config: &SoakConfig) -> Vec<Step> {
    let mut rng = Rng::new(config.seed);
    let mut walk = Walk { azimuth: 0.6, elevation: 0.35, radius: 4.0, fov_deg: 50.0, aim: Vec3::ZERO };
    let base_size = config.base_size();
    let (mut model, mut material, mut size) = (BASE_MODEL, BASE_MATERIAL, base_size);
    let (mut technique, mut level, mut ratio, mut wireframe) =
        (BASE_TECHNIQUE, 4u32, crate::settings::DEFAULT_DISPLACE_RATIO, false);
    let mut next_technique = 1 + rng.range(3, 8);
    let mut next_level = 1 + rng.range(2, 5);
    let mut next_resize = 1 + rng.range(3, 7);
    let mut next_reload = 1 + rng.range(10, 25);
    let memory = memory_frames(config.frames);
    let shader_frame = shader_edit_frame(config.frames);
    let shader_file = rng.pick(&BREAKABLE);
    let breakage = rng.pick(&BREAKAGES).0;
    let mut steps = Vec::with_capacity(config.frames as usize);
    for f in 1..=config.frames {
        let camera = walk.step(&mut rng);
        let mut changes = Vec::new();
        let (mut reload, mut resize) = (f == 1, f == 1);
        // In the tour and the quiet frames the random changes wait for the end of the stretch.
        if fixed(config.frames, f) {
            let after = (f..=config.frames).find(|&g| !fixed(config.frames, g)).unwrap_or(config.frames) + 1;
            next_technique = next_technique.max(after);
            next_level = next_level.max(after);
            next_resize = next_resize.max(after);
            next_reload = next_reload.max(after);
        }
        if let Some(k) = tour(config.frames).filter(|t| t.contains(&f)).map(|t| f - t.start) {
            let combo = (k / 2) as usize;
            wireframe = k % 2 == 1;
            (technique, level, ratio) = (Technique::Displacement, crate::tess::MAX_LEVEL, 0.3);
            let capped = config.capped_level(MODELS[combo / MATERIALS.len()], level, wireframe);
            if !wireframe {
                (model, material) = (MODELS[combo / MATERIALS.len()], MATERIALS[combo % MATERIALS.len()]);
                reload = true;
                resize = size != (config.max_size, config.max_size);
                size = (config.max_size, config.max_size);
                changes.push(format!(
                    "warm-up: {} in {material}, displaced at level {capped}, {}×{}",
                    model.name(),
                    size.0,
                    size.1
                ));
            } else {
                changes.push(format!("warm-up: wireframe, level {capped}"));
            }
        }
        // The frame that opens a quiet stretch goes back to the start; inside one, nothing but
        // the camera changes.
        let quiet_start = memory.iter().any(|&m| f == quiet_from(m));
        if quiet_start && f > 1 {
            (model, material, size, technique, wireframe) =
                (BASE_MODEL, BASE_MATERIAL, base_size, BASE_TECHNIQUE, false);
            (reload, resize) = (true, true);
            changes.push(format!(
                "back to the start for a memory reading: {} in {material}, {}×{}, {}",
                model.name(),
                size.0,
                size.1,
                technique.name()
            ));
        }
        if f == next_reload {
            next_reload = f + rng.range(20, 50);
            let what = rng.range(0, 2);
            if what != 1 {
                model = pick_other(&mut rng, &MODELS, model);
            }
            if what != 0 {
                material = pick_other(&mut rng, &MATERIALS, material);
            }
            reload = true;
            let kind = ["model", "material", "model and material"][what as usize];
            changes.push(format!("reload {kind}: {} in {material}", model.name()));
        }
        if f == next_technique {
            next_technique = f + rng.range(3, 8);
            technique = pick_other(&mut rng, &Technique::ALL, technique);
            let in_shader_edit = shader_frame.is_some_and(|b| (b..=b + FRAMES_ON_OLD_SHADERS).contains(&f));
            wireframe = rng.chance(0.1) && !in_shader_edit;
            let mut change = format!("technique {}", technique.name());
            if technique == Technique::Displacement {
                level = pick_level(&mut rng);
                ratio = rng.pick(&DISPLACE_RATIOS);
                change += &format!(", level {}, ratio {ratio}", config.capped_level(model, level, wireframe));
            }
            if wireframe {
                change += ", wireframe";
            }
            changes.push(change);
        }
        if f == next_level {
            next_level = f + rng.range(2, 5);
            if technique == Technique::Displacement {
                level = pick_level(&mut rng);
                let capped = config.capped_level(model, level, wireframe);
                if steps.last().is_none_or(|s: &Step| s.tess_level != capped) {
                    changes.push(format!("level {capped}"));
                }
            }
        }
        if f == next_resize {
            next_resize = f + rng.range(3, 7);
            size = (
                rng.range(u64::from(config.min_size), u64::from(config.max_size)) as u32,
                rng.range(u64::from(config.min_size), u64::from(config.max_size)) as u32,
            );
            resize = true;
            changes.push(format!("resize {}×{}", size.0, size.1));
        }
        let shader = match shader_frame {
            Some(b) if f == b => Some(ShaderEdit::Break { file: shader_file, kind: breakage }),
            Some(b) if f == b + FRAMES_ON_OLD_SHADERS => Some(ShaderEdit::Restore { file: shader_file }),
            _ => None,
        };
        match &shader {
            Some(ShaderEdit::Break { file, kind }) => {
                if wireframe {
                    wireframe = false;
                    changes.push("wireframe off".to_string());
                }
                changes.push(format!("break {file} ({kind})"))
            }
            Some(ShaderEdit::Restore { file }) => changes.push(format!("restore {file}")),
            None => {}
        }
        let tess_level =
            if technique == Technique::Displacement { config.capped_level(model, level, wireframe) } else { 1 };
        steps.push(Step {
            camera,
            model,
            material,
            reload,
            size,
            resize,
            technique,
            tess_level,
            displace_ratio: ratio,
            wireframe,
            shader,
            changes,
        });
    }
    steps
}

fn pick_other<T: Copy + PartialEq>(rng: &mut Rng, items: &[T], current: T) -> T {
    loop {
        let v = rng.pick(items);
        if v != current {
            return v;
        }
    }
}

/// FNV-1a over everything a step fixes, so one number says whether two paths were the same.
pub fn path_checksum(steps: &[Step]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for s in steps {
        for v in s.camera.position.to_array().into_iter().chain(s.camera.forward.to_array()) {
            eat(&v.to_bits().to_le_bytes());
        }
        eat(&s.camera.fov_y.to_bits().to_le_bytes());
        eat(s.model.name().as_bytes());
        eat(s.material.as_bytes());
        eat(&s.size.0.to_le_bytes());
        eat(&s.size.1.to_le_bytes());
        eat(s.technique.name().as_bytes());
        eat(&s.tess_level.to_le_bytes());
        eat(&s.displace_ratio.to_bits().to_le_bytes());
        eat(&[u8::from(s.reload), u8::from(s.resize), u8::from(s.wireframe)]);
        for c in &s.changes {
            eat(c.as_bytes());
        }
    }
    h
}

/// A change on the path, as the report lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathEvent {
    pub frame: u64,
    pub change: String,
}

/// Memory after one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MemorySample {
    pub frame: u64,
    /// Resident set size of the process (`VmRSS`); `None` off Linux. On lavapipe it includes
    /// what the "GPU" holds, since that memory is the process's own.
    pub rss_bytes: Option<u64>,
    /// `VmRSS` again after glibc's `malloc_trim` handed the heap's free pages back to the
    /// system, so that it counts what the process holds rather than what its allocator keeps
    /// for later (the same reading elsewhere).
    pub rss_trimmed_bytes: Option<u64>,
    /// Bytes the C heap has handed out and not had back (glibc's `mallinfo2`; `None` off
    /// glibc): Rust's, wgpu's and lavapipe's allocations, lavapipe's "GPU memory" included.
    pub heap_bytes: Option<u64>,
    /// The scene's textures (`GpuScene::texture_bytes`: the virtual texture's caches and page
    /// table).
    pub scene_texture_bytes: u64,
    /// The offscreen target: colour, MSAA colour and depth.
    pub target_texture_bytes: u64,
    /// The scene's buffers that the renderer exposes: vertices, indices, the wireframe line
    /// list and the displacement weld records (not its private patch and per-part buffers).
    pub scene_buffer_bytes: u64,
    /// Everything the device's memory allocator holds for buffers and textures, the
    /// renderer's own included (Vulkan and DX12; `None` elsewhere).
    pub gpu_allocated_bytes: Option<u64>,
    pub gpu_allocations: Option<usize>,
}

/// Memory growth from frame [`RSS_FRAME`] to the end, in percent.
///
/// Resident memory on lavapipe is a poor leak detector: the same path, to the same frame,
/// reads up to 10 % apart from one run to the next, because lavapipe's and the loaders'
/// threads each fill glibc arenas of their own, whose partly used pages stay resident, and
/// LLVM's JIT buffers and code pages come and go beside them. So the growth judged is that of
/// the heap's bytes in use, which only a leak raises (a leaked scene, texture, buffer or
/// pipeline is memory lavapipe or wgpu allocated there); where glibc is not there to say, it
/// is the trimmed resident set's.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MemoryGrowth {
    pub rss_percent: Option<f64>,
    pub rss_trimmed_percent: Option<f64>,
    pub heap_percent: Option<f64>,
    /// Which one is judged: `heap` or `rss_trimmed`.
    pub judged: String,
    /// Whether the run is long enough to judge it ([`RSS_CHECK_MIN_FRAMES`]).
    pub checked: bool,
    pub limit_percent: f64,
}

impl MemoryGrowth {
    fn new(at: Option<&MemorySample>, end: &MemorySample, frames: u64) -> Self {
        let growth = |f: fn(&MemorySample) -> Option<u64>| match (at.and_then(f), f(end)) {
            (Some(a), Some(b)) if a > 0 => Some((b as f64 - a as f64) / a as f64 * 100.0),
            _ => None,
        };
        let heap_percent = growth(|m| m.heap_bytes);
        let judged = if end.heap_bytes.is_some() { "heap" } else { "rss_trimmed" };
        let mut g = Self {
            rss_percent: growth(|m| m.rss_bytes),
            rss_trimmed_percent: growth(|m| m.rss_trimmed_bytes),
            heap_percent,
            judged: judged.to_string(),
            checked: false,
            limit_percent: GROWTH_LIMIT_PERCENT,
        };
        g.checked = frames >= RSS_CHECK_MIN_FRAMES && g.judged_percent().is_some();
        g
    }

    pub fn judged_percent(&self) -> Option<f64> {
        if self.judged == "heap" { self.heap_percent } else { self.rss_trimmed_percent }
    }
}

/// Virtual texture counters, summed over every scene the run loaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct VtTotals {
    /// Cache slots of each scene's material.
    pub slots: u32,
    /// Pages the feedback asked for that were not resident.
    pub page_faults: u64,
    pub uploads: u64,
    /// Pages pushed out of a full cache to make room for another.
    pub evictions: u64,
    pub max_lod_bias: f32,
}

/// The process's page faults (from `/proc/self/stat`; `None` off Linux).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OsPageFaults {
    pub minor: u64,
    pub major: u64,
}

/// Frame times, in milliseconds, from the start of a frame's changes to the end of its
/// readback and virtual texture update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameTimes {
    pub mean_ms: f64,
    pub p50_ms: f64,
    pub p95_ms: f64,
    pub max_ms: f64,
    pub slowest_frame: u64,
}

/// The broken shader edit and what came of it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShaderEditReport {
    pub frame: u64,
    pub file: String,
    pub breakage: String,
    /// naga refused the edited sources (checked apart from the reload).
    pub edit_invalid: bool,
    /// The renderer's reload refused the edit and kept the old shaders.
    pub reload_refused: bool,
    /// Frames drawn after the refused reload with the old shaders, and how many of them came
    /// out blank (a single colour).
    pub frames_on_old_shaders: u64,
    pub blank_frames_on_old_shaders: u64,
    pub restored_frame: Option<u64>,
    /// The reload after the file was put back succeeded.
    pub restored_reload_ok: bool,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PathCounts {
    pub technique_switches: u64,
    pub level_changes: u64,
    pub resizes: u64,
    pub model_reloads: u64,
    pub material_reloads: u64,
    /// Scenes loaded and uploaded, the first one and the returns to the start included.
    pub scene_loads: u64,
    pub shader_reloads: u64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SoakReport {
    pub frames: u64,
    pub seed: u64,
    pub adapter: String,
    pub min_size: u32,
    pub max_size: u32,
    pub msaa: u32,
    pub max_triangles: u64,
    /// Setup (device, renderer, first scene) before the first frame.
    pub setup_s: f64,
    /// The frames, reloads included.
    pub run_s: f64,
    pub fps: f64,
    pub frame_times: FrameTimes,
    /// wgpu validation (uncaptured) errors over the whole run, setup included: must be 0.
    pub validation_errors: u64,
    /// The first few of them.
    pub error_samples: Vec<String>,
    /// Memory after frame [`RSS_FRAME`] (absent for shorter runs) and after the last frame.
    pub memory_at_rss_frame: Option<MemorySample>,
    pub memory_end: MemorySample,
    pub memory_growth: MemoryGrowth,
    /// The process's peak resident set (`VmHWM`).
    pub rss_peak_bytes: Option<u64>,
    pub gpu_allocated_peak_bytes: Option<u64>,
    pub vt: VtTotals,
    pub os_page_faults: Option<OsPageFaults>,
    pub counts: PathCounts,
    pub max_triangles_drawn: u64,
    /// Frames drawn with fewer triangles than asked for (the renderer's own budget).
    pub tess_clamped_frames: u64,
    /// Frames (not in wireframe) that came out a single colour.
    pub blank_frames: Vec<u64>,
    pub shader_edit: Option<ShaderEditReport>,
    /// [`path_checksum`] of the path, in hex: equal for equal seeds.
    pub path_checksum: String,
    pub path: Vec<PathEvent>,
}

impl SoakReport {
    /// What went wrong; empty when the soak passed.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.validation_errors > 0 {
            f.push(format!(
                "{} wgpu validation error(s), the first: {}",
                self.validation_errors,
                self.error_samples.first().map_or("", String::as_str)
            ));
        }
        let g = &self.memory_growth;
        if let (true, Some(p)) = (g.checked, g.judged_percent())
            && p > g.limit_percent
        {
            f.push(format!(
                "memory ({}) grew {p:.2} % from frame {RSS_FRAME} to the end (limit {} %)",
                g.judged, g.limit_percent
            ));
        }
        if !self.blank_frames.is_empty() {
            f.push(format!("frame(s) {:?} came out blank", self.blank_frames));
        }
        if let Some(s) = &self.shader_edit {
            if !s.edit_invalid {
                f.push(format!("the broken edit of {} passed naga's validation", s.file));
            }
            if !s.reload_refused {
                f.push(format!("the shader reload took the broken {}", s.file));
            }
            if s.blank_frames_on_old_shaders > 0 || s.frames_on_old_shaders == 0 {
                f.push("frames did not go on with the old shaders after the refused reload".to_string());
            }
            if !s.restored_reload_ok {
                f.push(format!("the shaders did not reload after {} was put back", s.file));
            }
        }
        f
    }

    /// A readable block for the terminal.
    pub fn summary(&self) -> String {
        let mib = |b: u64| b as f64 / f64::from(1u32 << 20);
        let opt_mib = |b: Option<u64>| b.map_or("n/a".to_string(), |b| format!("{:.1} MiB", mib(b)));
        let mut s = String::new();
        let mut line = |l: String| {
            s.push_str(&l);
            s.push('\n');
        };
        line(format!(
            "soak: {} frames, seed {}, {}, targets {}..={} px, {}× MSAA, {} VT slots, at most {} displaced triangles",
            self.frames,
            self.seed,
            self.adapter,
            self.min_size,
            self.max_size,
            self.msaa,
            self.vt.slots,
            self.max_triangles
        ));
        let t = &self.frame_times;
        line(format!(
            "  time        {:.1} s for the frames ({:.2} fps) after {:.1} s of setup; frame ms: mean {:.0}, p50 {:.0}, \
             p95 {:.0}, max {:.0} (frame {})",
            self.run_s, self.fps, self.setup_s, t.mean_ms, t.p50_ms, t.p95_ms, t.max_ms, t.slowest_frame
        ));
        line(format!("  validation  {} wgpu error(s)", self.validation_errors));
        let g = &self.memory_growth;
        let pct = |p: Option<f64>| p.map_or(String::new(), |p| format!(" ({p:+.2} %)"));
        let at = |f: fn(&MemorySample) -> Option<u64>| {
            format!("{} → {}", opt_mib(self.memory_at_rss_frame.as_ref().and_then(f)), opt_mib(f(&self.memory_end)))
        };
        line(format!(
            "  memory      frame {RSS_FRAME} → end: RSS {}{}, trimmed {}{}, heap in use {}{}; peak RSS {}",
            at(|m| m.rss_bytes),
            pct(g.rss_percent),
            at(|m| m.rss_trimmed_bytes),
            pct(g.rss_trimmed_percent),
            at(|m| m.heap_bytes),
            pct(g.heap_percent),
            opt_mib(self.rss_peak_bytes)
        ));
        line(format!(
            "  growth      {}",
            match (g.judged_percent(), g.checked) {
                (Some(p), true) => format!("{} {p:+.2} %, limit {} %", g.judged, g.limit_percent),
                (Some(p), false) => format!("{} {p:+.2} %, not judged under {RSS_CHECK_MIN_FRAMES} frames", g.judged),
                (None, _) => format!("not measured (no reading at frame {RSS_FRAME})"),
            }
        ));
        let gpu = |m: &MemorySample| {
            format!(
                "textures {:.2} MiB (scene {:.2} + target {:.2}), scene buffers {:.2} MiB, device allocator {}",
                mib(m.scene_texture_bytes + m.target_texture_bytes),
                mib(m.scene_texture_bytes),
                mib(m.target_texture_bytes),
                mib(m.scene_buffer_bytes),
                opt_mib(m.gpu_allocated_bytes)
            )
        };
        if let Some(m) = &self.memory_at_rss_frame {
            line(format!("  GPU @{:<6}  {}", m.frame, gpu(m)));
        }
        line(format!(
            "  GPU @end     {}; allocator peak {}",
            gpu(&self.memory_end),
            opt_mib(self.gpu_allocated_peak_bytes)
        ));
        line(format!(
            "  VT          {} page faults, {} uploads, {} evictions, LOD bias up to {}",
            self.vt.page_faults, self.vt.uploads, self.vt.evictions, self.vt.max_lod_bias
        ));
        if let Some(p) = self.os_page_faults {
            line(format!("  OS faults   {} minor, {} major", p.minor, p.major));
        }
        let c = &self.counts;
        line(format!(
            "  path        {} technique switches, {} level changes, {} resizes, {} model and {} material reloads \
             ({} scene loads), {} shader reloads; checksum {}",
            c.technique_switches,
            c.level_changes,
            c.resizes,
            c.model_reloads,
            c.material_reloads,
            c.scene_loads,
            c.shader_reloads,
            self.path_checksum
        ));
        line(format!(
            "  frames      up to {} triangles, {} clamped by the renderer's budget, {} blank",
            self.max_triangles_drawn,
            self.tess_clamped_frames,
            self.blank_frames.len()
        ));
        match &self.shader_edit {
            Some(e) => line(format!(
                "  shaders     frame {}: {} in {} {} by naga, reload {}; {} frame(s) on the old shaders ({} blank); \
                 put back at frame {}: reload {}",
                e.frame,
                e.breakage,
                e.file,
                if e.edit_invalid { "refused" } else { "accepted" },
                if e.reload_refused { "refused" } else { "TAKEN" },
                e.frames_on_old_shaders,
                e.blank_frames_on_old_shaders,
                e.restored_frame.map_or("-".to_string(), |f| f.to_string()),
                if e.restored_reload_ok { "ok" } else { "FAILED" }
            )),
            None => line("  shaders     no broken edit (the run is too short)".to_string()),
        }
        let failures = self.failures();
        if failures.is_empty() {
            line("  result      ok".to_string());
        } else {
            line(format!("  result      FAILED: {}", failures.join("; ")));
        }
        s
    }
}

/// A temporary copy of the shaders for the broken edit, removed when dropped. Its files get
/// modification times an hour back, the broken edit one a minute later and the restored file
/// one two minutes later, so the renderer's reload check sees each change whatever the file
/// system's clock resolution.
struct ShaderCopy {
    dir: PathBuf,
    base_time: SystemTime,
}

impl ShaderCopy {
    fn new(from: Option<&Path>) -> Result<Self> {
        let base_time = SystemTime::now() - Duration::from_secs(3600);
        let dir = (0u32..)
            .map(|i| std::env::temp_dir().join(format!("tessera-soak-{}-{i}", std::process::id())))
            .find(|d| !d.exists())
            .expect("a free folder name");
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create the shader copy", dir.display()))?;
        let copy = Self { dir, base_time };
        for (name, embedded) in embedded() {
            let text = match from {
                Some(src) => {
                    let path = src.join(name);
                    std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read shader", path.display()))?
                }
                None => embedded.to_string(),
            };
            copy.write(name, &text, base_time)?;
        }
        Ok(copy)
    }

    fn write(&self, name: &str, text: &str, modified: SystemTime) -> Result<()> {
        let path = self.dir.join(name);
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).with_context(|| format!("{}: cannot create", folder.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
        std::fs::File::options()
            .write(true)
            .open(&path)
            .and_then(|f| f.set_modified(modified))
            .with_context(|| format!("{}: cannot set its modification time", path.display()))
    }

    fn read(&self, name: &str) -> Result<String> {
        let path = self.dir.join(name);
        std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))
    }
}

impl Drop for ShaderCopy {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Whether naga refuses some entry shader the reload builds, in either material variant.
fn sources_invalid(dir: &Path) -> bool {
    let src = ShaderSource::from_dir(dir);
    RELOADED_ENTRIES.iter().any(|e| Composition::all().any(|c| src.load_composed(e, c).is_err()))
}

/// Reads a `kB` field of `/proc/self/status` as bytes.
fn proc_status_bytes(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line[field.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kb * 1024)
}

/// Bytes the C heap has handed out and not yet had back (glibc's `mallinfo2`: `uordblks`
/// plus `hblkhd`, over every arena), or `None` off glibc. Rust's allocations, wgpu's and
/// lavapipe's "device memory" all come from there, so a leak in any of them grows it; the
/// allocator's free pages, code pages and LLVM's JIT buffers do not count.
fn heap_in_use() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        #[repr(C)]
        struct Mallinfo2 {
            arena: usize,
            ordblks: usize,
            smblks: usize,
            hblks: usize,
            hblkhd: usize,
            usmblks: usize,
            fsmblks: usize,
            uordblks: usize,
            fordblks: usize,
            keepcost: usize,
        }
        unsafe extern "C" {
            fn mallinfo2() -> Mallinfo2;
        }
        // SAFETY: mallinfo2 (glibc 2.33 and later) takes nothing and returns a struct by
        // value; it only reads the allocator's counters under its locks.
        let m = unsafe { mallinfo2() };
        Some((m.uordblks + m.hblkhd) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    None
}

/// `VmRSS` after handing the heap's free pages back to the system (glibc's `malloc_trim`).
fn trimmed_rss() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> std::ffi::c_int;
        }
        // SAFETY: malloc_trim takes no pointers and may be called at any time; it only
        // returns free memory of the allocator's arenas to the system.
        unsafe {
            malloc_trim(0);
        }
    }
    proc_status_bytes("VmRSS:")
}

fn os_page_faults() -> Option<OsPageFaults> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the command name in parentheses: state, ppid, pgrp, session, tty_nr, tpgid,
    // flags, minflt, cminflt, majflt.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    Some(OsPageFaults { minor: fields.get(7)?.parse().ok()?, major: fields.get(9)?.parse().ok()? })
}

fn scene_buffer_bytes(scene: &GpuScene) -> u64 {
    let m = &scene.mesh;
    m.vertices.size()
        + m.indices.size()
        + m.line_indices.as_ref().map_or(0, |(b, _)| b.size())
        + scene.displace.as_ref().map_or(0, |d| d.weld.size())
}

fn allocator(gpu: &GpuContext) -> Option<(u64, usize)> {
    gpu.device.generate_allocator_report().map(|r| (r.total_allocated_bytes, r.allocations.len()))
}

/// The scene's virtual texture counters, added to `totals` when the scene goes.
struct SceneVt {
    /// Resident pages of each material right after upload (the pinned levels).
    initial_resident: Vec<usize>,
}

impl SceneVt {
    fn new(scene: &GpuScene) -> Self {
        Self { initial_resident: scene.virtual_materials.iter().map(|m| m.stats.resident_pages).collect() }
    }

    fn add_to(&self, scene: &GpuScene, totals: &mut VtTotals) {
        for (m, initial) in scene.virtual_materials.iter().zip(&self.initial_resident) {
            totals.page_faults += m.stats.faults_total;
            totals.uploads += m.stats.uploads_total;
            totals.evictions += (*initial as u64 + m.stats.uploads_total).saturating_sub(m.stats.resident_pages as u64);
        }
    }

    fn lod_bias(scene: &GpuScene) -> f32 {
        scene.virtual_materials.iter().map(|m| m.stats.lod_bias).fold(0.0, f32::max)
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
    crate::render::load_scene(gpu, renderer, &spec, Some(vt), Some(settings.technique))
}

fn settings_of(step: &Step) -> RenderSettings {
    RenderSettings {
        technique: step.technique,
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
    let checksum = path_checksum(&steps);
    let shaders = ShaderCopy::new(config.shader_dir.as_deref())?;
    if sources_invalid(&shaders.dir) {
        bail!("the shaders to start from do not validate");
    }
    let gpu = GpuContext::headless()?;
    let mut renderer_config = RendererConfig::new(HEADLESS_FORMAT);
    renderer_config.msaa = config.msaa;
    renderer_config.shaders = ShaderSource::from_dir(&shaders.dir);
    let mut renderer = Renderer::new(&gpu, renderer_config)?;
    let vt = VtConfig { slots: config.vt_slots, ..Default::default() };

    let first = &steps[0];
    let (mut scene, mut gpu_scene) = load_scene(&gpu, &renderer, first, &settings_of(first), vt)?;
    let mut scene_vt = SceneVt::new(&gpu_scene);
    let mut offscreen = Offscreen::try_new(&gpu, &renderer, first.size.0, first.size.1)?;
    let mut errors: Vec<String> = gpu.take_errors();
    let mut error_count = errors.len() as u64;
    let setup_s = start.elapsed().as_secs_f64();

    let mut totals = VtTotals { slots: vt.slots, ..Default::default() };
    let mut counts = PathCounts { scene_loads: 1, ..Default::default() };
    let mut samples: Vec<MemorySample> = Vec::new();
    let memory = memory_frames(config.frames);
    let mut times: Vec<f64> = Vec::with_capacity(steps.len());
    let (mut blank_frames, mut max_triangles, mut clamped) = (Vec::new(), 0u64, 0u64);
    let mut allocated_peak: Option<u64> = None;
    let mut edit: Option<ShaderEditReport> = None;
    let mut original: Option<String> = None;
    let mut path = Vec::new();
    let run_start = Instant::now();
    for (i, step) in steps.iter().enumerate() {
        let frame_no = i as u64 + 1;
        let t = Instant::now();
        let prev = i.checked_sub(1).map(|p| &steps[p]);
        let settings = settings_of(step);
        if let Some(p) = prev {
            if step.technique != p.technique || step.wireframe != p.wireframe {
                counts.technique_switches += 1;
            }
            if step.technique == Technique::Displacement && step.tess_level != p.tess_level {
                counts.level_changes += 1;
            }
            if step.resize {
                counts.resizes += 1;
                offscreen = Offscreen::try_new(&gpu, &renderer, step.size.0, step.size.1)?;
            }
            if step.reload {
                counts.model_reloads += u64::from(step.model != p.model);
                counts.material_reloads += u64::from(step.material != p.material);
                counts.scene_loads += 1;
                scene_vt.add_to(&gpu_scene, &mut totals);
                // As the viewer does: the new scene is loaded and uploaded, then replaces the old.
                let (s, g) = load_scene(&gpu, &renderer, step, &settings, vt)?;
                (scene, gpu_scene) = (s, g);
                scene_vt = SceneVt::new(&gpu_scene);
            }
        }
        match &step.shader {
            Some(ShaderEdit::Break { file, kind }) => {
                let text = shaders.read(file)?;
                let snippet = BREAKAGES.iter().find(|b| b.0 == *kind).map_or("", |b| b.1);
                shaders.write(file, &format!("{text}\n{snippet}"), shaders.base_time + Duration::from_secs(60))?;
                original = Some(text);
                let edit_invalid = sources_invalid(&shaders.dir);
                let reloaded = renderer.reload_shaders_if_changed(&gpu);
                log::info!("soak: broke {file} ({kind}); reload {}", if reloaded { "TAKEN" } else { "refused" });
                edit = Some(ShaderEditReport {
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
                let text = original.take().ok_or_else(|| anyhow!("{file}: restored before it was broken"))?;
                shaders.write(file, &text, shaders.base_time + Duration::from_secs(120))?;
                let reloaded = renderer.reload_shaders_if_changed(&gpu);
                counts.shader_reloads += u64::from(reloaded);
                if let Some(e) = &mut edit {
                    e.restored_frame = Some(frame_no);
                    e.restored_reload_ok = reloaded;
                }
            }
            None => {}
        }
        let camera = step.camera;
        let (image, stats) = offscreen.render(&gpu, &mut renderer, &mut gpu_scene, &camera, &settings)?;
        let new_errors = gpu.take_errors();
        if !new_errors.is_empty() {
            log::error!("soak: frame {frame_no}: {} wgpu error(s)", new_errors.len());
        }
        error_count += new_errors.len() as u64;
        errors.extend(new_errors.into_iter().take(10usize.saturating_sub(errors.len())));
        // A filled surface is never one colour; a wireframe seen from close up may be.
        let first_pixel = &image.rgba[..4];
        let blank = !step.wireframe && image.rgba.chunks_exact(4).all(|p| p == first_pixel);
        if blank {
            log::error!("soak: frame {frame_no} came out blank");
            blank_frames.push(frame_no);
        }
        if let Some(e) = &mut edit
            && e.restored_frame.is_none()
        {
            e.frames_on_old_shaders += 1;
            e.blank_frames_on_old_shaders += u64::from(blank);
        }
        max_triangles = max_triangles.max(stats.triangles);
        clamped += u64::from(stats.tess_clamped);
        totals.max_lod_bias = totals.max_lod_bias.max(SceneVt::lod_bias(&gpu_scene));
        let alloc = allocator(&gpu);
        if let Some((bytes, _)) = alloc {
            allocated_peak = Some(allocated_peak.unwrap_or(0).max(bytes));
        }
        if memory.contains(&frame_no) {
            samples.push(MemorySample {
                frame: frame_no,
                rss_bytes: proc_status_bytes("VmRSS:"),
                rss_trimmed_bytes: trimmed_rss(),
                heap_bytes: heap_in_use(),
                scene_texture_bytes: gpu_scene.texture_bytes(),
                target_texture_bytes: crate::render::targets::target_bytes(
                    renderer.color_format,
                    renderer.samples,
                    step.size.0,
                    step.size.1,
                    false,
                ),
                scene_buffer_bytes: scene_buffer_bytes(&gpu_scene),
                gpu_allocated_bytes: alloc.map(|a| a.0),
                gpu_allocations: alloc.map(|a| a.1),
            });
        }
        path.extend(step.changes.iter().map(|c| PathEvent { frame: frame_no, change: c.clone() }));
        times.push(t.elapsed().as_secs_f64() * 1000.0);
        if frame_no.is_multiple_of(100) {
            log::info!(
                "soak: frame {frame_no}/{}, {:.1} s, {} error(s)",
                config.frames,
                run_start.elapsed().as_secs_f64(),
                error_count
            );
        }
    }
    let run_s = run_start.elapsed().as_secs_f64();
    scene_vt.add_to(&gpu_scene, &mut totals);
    drop(scene);
    error_count += {
        let late = gpu.take_errors();
        errors.extend(late.iter().take(10usize.saturating_sub(errors.len())).cloned());
        late.len() as u64
    };

    let memory_end = *samples.last().expect("the last frame is always sampled");
    let memory_at_rss_frame = samples.iter().copied().find(|s| s.frame == RSS_FRAME && config.frames > RSS_FRAME);
    let memory_growth = MemoryGrowth::new(memory_at_rss_frame.as_ref(), &memory_end, config.frames);
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let (slowest, max_ms) =
        times.iter().enumerate().fold((0, 0.0), |(bi, bm), (i, &m)| if m > bm { (i, m) } else { (bi, bm) });
    Ok(SoakReport {
        frames: config.frames,
        seed: config.seed,
        adapter: gpu.adapter_name(),
        min_size: config.min_size,
        max_size: config.max_size,
        msaa: renderer.samples,
        max_triangles: config.max_triangles,
        setup_s,
        run_s,
        fps: config.frames as f64 / run_s.max(1e-9),
        frame_times: FrameTimes {
            mean_ms: times.iter().sum::<f64>() / times.len() as f64,
            p50_ms: quantile(0.5),
            p95_ms: quantile(0.95),
            max_ms,
            slowest_frame: slowest as u64 + 1,
        },
        validation_errors: error_count,
        error_samples: errors,
        memory_at_rss_frame,
        memory_end,
        memory_growth,
        rss_peak_bytes: proc_status_bytes("VmHWM:"),
        gpu_allocated_peak_bytes: allocated_peak,
        vt: totals,
        os_page_faults: os_page_faults(),
        counts,
        max_triangles_drawn: max_triangles,
        tess_clamped_frames: clamped,
        blank_frames,
        shader_edit: edit,
        path_checksum: format!("{checksum:016x}"),
        path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(frames: u64, seed: u64) -> SoakConfig {
        SoakConfig { frames, seed, ..Default::default() }
    }

    #[test]
    fn splitmix_matches_its_reference_values() {
        // The first outputs of SplitMix64 seeded with 1234567 (from the reference C code).
        let mut r = Rng::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        for _ in 0..1000 {
            let v = r.range(3, 8);
            assert!((3..=8).contains(&v));
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn one_seed_one_path_and_another_seed_another() {
        let a = plan(&config(300, 1));
        assert_eq!(a, plan(&config(300, 1)));
        assert_eq!(path_checksum(&a), path_checksum(&plan(&config(300, 1))));
        let b = plan(&config(300, 2));
        assert_ne!(path_checksum(&a), path_checksum(&b));
        // A shorter run is the start of the longer one, up to its memory readings.
        let short = plan(&config(40, 1));
        assert_eq!(
            short[..20].iter().map(|s| s.camera).collect::<Vec<_>>(),
            a[..20].iter().map(|s| s.camera).collect::<Vec<_>>()
        );
    }

    #[test]
    fn the_path_does_everything_it_promises() {
        for seed in 0..20 {
            let c = config(300, seed);
            let steps = plan(&c);
            assert_eq!(steps.len(), 300);
            assert!(steps[0].reload && steps[0].resize);
            for s in &steps {
                assert!(s.camera.position.length() >= MIN_RADIUS - 1e-4, "seed {seed}: inside the model");
                assert!(s.camera.forward.dot(-s.camera.position.normalize()) > 0.9, "seed {seed}: looking away");
                assert!((c.min_size..=c.max_size).contains(&s.size.0) && (c.min_size..=c.max_size).contains(&s.size.1));
                let patches = s.model.triangle_count() as u64;
                let budget = if s.wireframe { c.max_triangles / 8 } else { c.max_triangles };
                assert!(patches * u64::from(triangle_count(s.tess_level)) <= budget || s.tess_level == 1);
            }
            let count = |f: &dyn Fn(&Step) -> bool| steps.iter().filter(|s| f(s)).count();
            assert!(count(&|s| s.reload) >= 8, "seed {seed}");
            assert!(count(&|s| s.resize) >= 40, "seed {seed}");
            assert!(count(&|s| s.technique == Technique::Displacement) >= 30, "seed {seed}");
            let levels: std::collections::HashSet<u32> = steps.iter().map(|s| s.tess_level).collect();
            assert!(levels.len() >= 5, "seed {seed}: levels {levels:?}");
            let models: std::collections::HashSet<&str> = steps.iter().map(|s| s.model.name()).collect();
            let materials: std::collections::HashSet<&str> = steps.iter().map(|s| s.material).collect();
            assert_eq!((models.len(), materials.len()), (3, 3), "seed {seed}");
            let edits: Vec<(usize, &ShaderEdit)> =
                steps.iter().enumerate().filter_map(|(i, s)| s.shader.as_ref().map(|e| (i, e))).collect();
            assert!(
                matches!(edits[..], [(b, ShaderEdit::Break { .. }), (r, ShaderEdit::Restore { .. })] if r == b + FRAMES_ON_OLD_SHADERS as usize)
            );
            // The warm-up tour: every model in every material, displaced at its top level, at
            // the largest size, filled and in wireframe.
            let t = tour(300).unwrap();
            let tour_steps = &steps[(t.start - 1) as usize..(t.end - 1) as usize];
            let combos: std::collections::HashSet<(&str, &str, bool)> =
                tour_steps.iter().map(|s| (s.model.name(), s.material, s.wireframe)).collect();
            assert_eq!(combos.len(), 18, "seed {seed}");
            for s in tour_steps {
                assert_eq!((s.technique, s.size), (Technique::Displacement, (c.max_size, c.max_size)));
                assert_eq!(s.tess_level, c.capped_level(s.model, 64, s.wireframe));
            }
            // Before each memory reading: the starting scene, size and technique, and nothing
            // but the camera changing.
            for m in memory_frames(300) {
                let quiet = &steps[(m - QUIET_FRAMES) as usize..m as usize];
                assert!(quiet[0].reload && quiet[0].resize, "seed {seed}");
                for s in quiet {
                    assert_eq!(
                        (s.model, s.material, s.size, s.technique),
                        (BASE_MODEL, BASE_MATERIAL, c.base_size(), BASE_TECHNIQUE)
                    );
                    assert!(s.shader.is_none());
                }
                assert!(quiet[1..].iter().all(|s| !s.reload && !s.resize && s.changes.is_empty()), "seed {seed}");
            }
        }
    }

    #[test]
    fn short_runs_fit_the_shader_edit_or_skip_it() {
        assert_eq!(shader_edit_frame(10), None);
        for frames in [24, 40, 101, 150, 200, 300, 10_000] {
            let b = shader_edit_frame(frames).unwrap_or_else(|| panic!("{frames}"));
            assert!(b + FRAMES_ON_OLD_SHADERS <= frames);
        }
        assert_eq!(memory_frames(40), vec![40]);
        assert_eq!(memory_frames(300), vec![100, 300]);
    }

    #[test]
    fn the_sphere_is_capped_and_the_cube_is_not() {
        let c = SoakConfig::default();
        assert_eq!(c.capped_level(BuiltinModel::Cube, 64, false), 64);
        assert_eq!(c.capped_level(BuiltinModel::Sphere, 64, false), 8);
        assert_eq!(c.capped_level(BuiltinModel::Sphere, 64, true), 2);
        assert!(c.capped_level(BuiltinModel::Cylinder, 64, false) < 20);
    }

    #[test]
    fn failures_are_named_and_a_clean_report_has_none() {
        let growth = MemoryGrowth {
            heap_percent: Some(1.0),
            rss_trimmed_percent: Some(9.0),
            judged: "heap".into(),
            checked: true,
            limit_percent: GROWTH_LIMIT_PERCENT,
            ..Default::default()
        };
        let edit = ShaderEditReport {
            frame: 10,
            file: "shading.wgsl".into(),
            breakage: "type error".into(),
            edit_invalid: true,
            reload_refused: true,
            frames_on_old_shaders: 4,
            blank_frames_on_old_shaders: 0,
            restored_frame: Some(14),
            restored_reload_ok: true,
        };
        let ok = SoakReport { memory_growth: growth.clone(), shader_edit: Some(edit.clone()), ..Default::default() };
        assert_eq!(ok.failures(), Vec::<String>::new());
        let errors = SoakReport { validation_errors: 2, error_samples: vec!["Validation Error".into()], ..ok.clone() };
        assert!(errors.failures()[0].contains("2 wgpu validation error"));
        let grown = MemoryGrowth { heap_percent: Some(5.5), ..growth.clone() };
        let leaky = SoakReport { memory_growth: grown.clone(), ..ok.clone() };
        assert!(leaky.failures()[0].contains("grew 5.50 %"), "{:?}", leaky.failures());
        // Too short a run to judge: reported, not failed.
        let short = SoakReport { memory_growth: MemoryGrowth { checked: false, ..grown }, ..ok.clone() };
        assert!(short.failures().is_empty());
        let taken = SoakReport { shader_edit: Some(ShaderEditReport { reload_refused: false, ..edit }), ..ok.clone() };
        assert!(taken.failures()[0].contains("took the broken shading.wgsl"));
        let blank = SoakReport { blank_frames: vec![7], ..ok };
        assert!(blank.failures()[0].contains("[7]"));
        assert!(blank.summary().contains("FAILED"));
    }

    #[test]
    fn proc_readings_parse() {
        if cfg!(target_os = "linux") {
            assert!(proc_status_bytes("VmRSS:").unwrap() > 1 << 20);
            let f = os_page_faults().unwrap();
            assert!(f.minor > 0);
            assert!(trimmed_rss().unwrap() > 1 << 20);
        }
        if cfg!(all(target_os = "linux", target_env = "gnu")) {
            let before = heap_in_use().unwrap();
            let block = std::hint::black_box(vec![1u8; 256 << 20]);
            // Other tests allocate and free beside this one: a margin of 128 MiB.
            assert!(heap_in_use().unwrap() >= before + (128 << 20), "a 256 MiB block is in use");
            drop(block);
        }
    }
}

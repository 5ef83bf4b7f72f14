//! The soak's path: a seeded generator, and the steps it plans up front (camera walk,
//! technique, level, size, reloads, the shader edit), with their checksum.

use super::*;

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
    pub detail: SurfaceDetail,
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
pub(super) struct Walk {
    azimuth: f32,
    elevation: f32,
    radius: f32,
    fov_deg: f32,
    aim: Vec3,
}

pub(super) const MIN_RADIUS: f32 = 2.3;
pub(super) const MAX_RADIUS: f32 = 5.0;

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

/// The frame numbers (1-based) after which memory is read: [`RSS_FRAME`] and every
/// [`READING_EVERY`] frames after it while the run goes on, and the last frame.
pub fn memory_frames(frames: u64) -> Vec<u64> {
    let mut v: Vec<u64> = (RSS_FRAME..frames).step_by(READING_EVERY as usize).collect();
    v.push(frames);
    v
}

/// The first of the quiet frames before a memory reading after frame `m`.
pub(super) fn quiet_from(m: u64) -> u64 {
    m.saturating_sub(QUIET_FRAMES - 1).max(1)
}

/// Frames of the warm-up tour's first part: every model in every material, displaced.
const TOUR_DISPLACED_FRAMES: u64 = 2 * (MODELS.len() * MATERIALS.len()) as u64;
/// Frames of the warm-up tour (see [`plan`]): then every other technique in every material.
pub const TOUR_FRAMES: u64 = TOUR_DISPLACED_FRAMES + 2 * ((SurfaceDetail::ALL.len() - 1) * MATERIALS.len()) as u64;

/// The warm-up tour's frames: just before the quiet frames of the first memory reading, in
/// runs that have one.
pub fn tour(frames: u64) -> Option<std::ops::Range<u64>> {
    let end = quiet_from(RSS_FRAME);
    (frames > RSS_FRAME).then(|| end - TOUR_FRAMES..end)
}

/// Whether frame `f` belongs to a fixed stretch: the tour or the quiet frames before a memory
/// reading, where the random changes wait.
pub(super) fn fixed(frames: u64, f: u64) -> bool {
    tour(frames).is_some_and(|t| t.contains(&f))
        || memory_frames(frames).iter().any(|&m| (quiet_from(m)..=m).contains(&f))
}

/// The frame of the broken shader edit (about halfway), or `None` when the run is too short
/// to fit it and the restoring edit outside the fixed stretches.
pub fn shader_edit_frame(frames: u64) -> Option<u64> {
    let half = (frames / 2).max(2);
    let fits =
        |b: &u64| b + FRAMES_ON_OLD_SHADERS <= frames && (*b..=b + FRAMES_ON_OLD_SHADERS).all(|f| !fixed(frames, f));
    (half..frames).find(fits).or_else(|| (2..half).rev().find(fits))
}

pub(super) fn pick_level(rng: &mut Rng) -> u32 {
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
/// Memory is read after frame [`RSS_FRAME`], every [`READING_EVERY`] frames after it and
/// after the last ([`memory_frames`]): before each reading the path goes back to its starting
/// scene, size and technique for [`QUIET_FRAMES`] frames, and before the first, a warm-up tour
/// draws every model in every material displaced at its top level, then every other technique
/// in every material, at the largest size, filled and in wireframe, so that the costliest
/// frames the rest of the path can bring, and the states lavapipe compiles shader variants
/// for, have been drawn before the first reading, and the growth after it counts what
/// accumulates rather than what is reached once.
pub fn plan(config: &SoakConfig) -> Vec<Step> {
    let mut p = Planner::new(config);
    let mut walk = Walk { azimuth: 0.6, elevation: 0.35, radius: 4.0, fov_deg: 50.0, aim: Vec3::ZERO };
    let mut steps: Vec<Step> = Vec::with_capacity(config.frames as usize);
    for f in 1..=config.frames {
        let camera = walk.step(&mut p.rng);
        let mut d = Draft { reload: f == 1, resize: f == 1, changes: Vec::new() };
        p.hold_while_fixed(f);
        p.tour(f, &mut d);
        p.back_to_start(f, &mut d);
        p.reload(f, &mut d);
        p.switch_technique(f, &mut d);
        p.change_level(f, steps.last(), &mut d);
        p.resize(f, &mut d);
        let shader = p.shader_edit(f, &mut d);
        steps.push(p.step(camera, d, shader));
    }
    steps
}

/// The frames at which the next change of each kind comes.
struct Next {
    detail: u64,
    level: u64,
    resize: u64,
    reload: u64,
}

/// One frame's changes while it is planned.
struct Draft {
    reload: bool,
    resize: bool,
    changes: Vec<String>,
}

/// The path's state from one frame to the next, and what it draws its changes from.
struct Planner<'a> {
    config: &'a SoakConfig,
    rng: Rng,
    model: BuiltinModel,
    material: &'static str,
    size: (u32, u32),
    detail: SurfaceDetail,
    level: u32,
    ratio: f32,
    wireframe: bool,
    next: Next,
    memory: Vec<u64>,
    shader_frame: Option<u64>,
    shader_file: &'static str,
    breakage: &'static str,
}

impl<'a> Planner<'a> {
    fn new(config: &'a SoakConfig) -> Self {
        let mut rng = Rng::new(config.seed);
        let next = Next {
            detail: 1 + rng.range(3, 8),
            level: 1 + rng.range(2, 5),
            resize: 1 + rng.range(3, 7),
            reload: 1 + rng.range(10, 25),
        };
        let shader_file = rng.pick(&BREAKABLE);
        let breakage = rng.pick(&BREAKAGES).0;
        Self {
            config,
            rng,
            model: BASE_MODEL,
            material: BASE_MATERIAL,
            size: config.base_size(),
            detail: BASE_TECHNIQUE,
            level: 4,
            ratio: crate::settings::DEFAULT_DISPLACE_RATIO,
            wireframe: false,
            next,
            memory: memory_frames(config.frames),
            shader_frame: shader_edit_frame(config.frames),
            shader_file,
            breakage,
        }
    }

    /// In the tour and the quiet frames the random changes wait for the end of the stretch.
    fn hold_while_fixed(&mut self, f: u64) {
        let frames = self.config.frames;
        if fixed(frames, f) {
            let after = (f..=frames).find(|&g| !fixed(frames, g)).unwrap_or(frames) + 1;
            let n = &mut self.next;
            (n.detail, n.level, n.resize, n.reload) =
                (n.detail.max(after), n.level.max(after), n.resize.max(after), n.reload.max(after));
        }
    }

    /// The warm-up tour: every model in every material displaced at its top level, then every
    /// other technique on the starting model in every material, at the largest size, each
    /// filled and then in wireframe.
    fn tour(&mut self, f: u64, d: &mut Draft) {
        let Some(k) = tour(self.config.frames).filter(|t| t.contains(&f)).map(|t| f - t.start) else {
            return;
        };
        self.wireframe = k % 2 == 1;
        let (model, material) = if k < TOUR_DISPLACED_FRAMES {
            let combo = (k / 2) as usize;
            (self.detail, self.level, self.ratio) = (SurfaceDetail::Displacement, crate::tess::MAX_LEVEL, 0.3);
            (MODELS[combo / MATERIALS.len()], MATERIALS[combo % MATERIALS.len()])
        } else {
            let combo = ((k - TOUR_DISPLACED_FRAMES) / 2) as usize;
            let others: Vec<SurfaceDetail> =
                SurfaceDetail::ALL.into_iter().filter(|&t| t != SurfaceDetail::Displacement).collect();
            self.detail = others[combo / MATERIALS.len()];
            (BASE_MODEL, MATERIALS[combo % MATERIALS.len()])
        };
        let name = crate::render::pipelines::techniques::info(self.detail).name;
        let capped = self.config.capped_level(model, self.level, self.wireframe);
        let level =
            if self.detail == SurfaceDetail::Displacement { format!(" at level {capped}") } else { String::new() };
        if self.wireframe {
            d.changes.push(format!("warm-up: wireframe{level}"));
            return;
        }
        d.reload = (self.model, self.material) != (model, material);
        (self.model, self.material) = (model, material);
        let largest = (self.config.max_size, self.config.max_size);
        d.resize = self.size != largest;
        self.size = largest;
        let (w, h) = self.size;
        d.changes.push(format!("warm-up: {} in {}, {name}{level}, {w}×{h}", model.name(), self.material));
    }

    /// The frame that opens a quiet stretch goes back to the start; inside one, nothing but
    /// the camera changes.
    fn back_to_start(&mut self, f: u64, d: &mut Draft) {
        let quiet_start = self.memory.iter().any(|&m| f == quiet_from(m));
        if !quiet_start || f == 1 {
            return;
        }
        (self.model, self.material, self.size, self.detail, self.wireframe) =
            (BASE_MODEL, BASE_MATERIAL, self.config.base_size(), BASE_TECHNIQUE, false);
        (d.reload, d.resize) = (true, true);
        let (w, h) = self.size;
        d.changes.push(format!(
            "back to the start for a memory reading: {} in {}, {w}×{h}, {}",
            self.model.name(),
            self.material,
            crate::render::pipelines::techniques::info(self.detail).name
        ));
    }

    fn reload(&mut self, f: u64, d: &mut Draft) {
        if f != self.next.reload {
            return;
        }
        self.next.reload = f + self.rng.range(20, 50);
        let what = self.rng.range(0, 2);
        if what != 1 {
            self.model = pick_other(&mut self.rng, &MODELS, self.model);
        }
        if what != 0 {
            self.material = pick_other(&mut self.rng, &MATERIALS, self.material);
        }
        d.reload = true;
        let kind = ["model", "material", "model and material"][what as usize];
        d.changes.push(format!("reload {kind}: {} in {}", self.model.name(), self.material));
    }

    fn switch_technique(&mut self, f: u64, d: &mut Draft) {
        if f != self.next.detail {
            return;
        }
        self.next.detail = f + self.rng.range(3, 8);
        self.detail = pick_other(&mut self.rng, &SurfaceDetail::ALL, self.detail);
        let in_shader_edit = self.shader_frame.is_some_and(|b| (b..=b + FRAMES_ON_OLD_SHADERS).contains(&f));
        self.wireframe = self.rng.chance(0.1) && !in_shader_edit;
        let mut change = format!("technique {}", crate::render::pipelines::techniques::info(self.detail).name);
        if self.detail == SurfaceDetail::Displacement {
            self.level = pick_level(&mut self.rng);
            self.ratio = self.rng.pick(&DISPLACE_RATIOS);
            let capped = self.config.capped_level(self.model, self.level, self.wireframe);
            change += &format!(", level {capped}, ratio {}", self.ratio);
        }
        if self.wireframe {
            change += ", wireframe";
        }
        d.changes.push(change);
    }

    fn change_level(&mut self, f: u64, last: Option<&Step>, d: &mut Draft) {
        if f != self.next.level {
            return;
        }
        self.next.level = f + self.rng.range(2, 5);
        if self.detail == SurfaceDetail::Displacement {
            self.level = pick_level(&mut self.rng);
            let capped = self.config.capped_level(self.model, self.level, self.wireframe);
            if last.is_none_or(|s| s.tess_level != capped) {
                d.changes.push(format!("level {capped}"));
            }
        }
    }

    fn resize(&mut self, f: u64, d: &mut Draft) {
        if f != self.next.resize {
            return;
        }
        self.next.resize = f + self.rng.range(3, 7);
        let (lo, hi) = (u64::from(self.config.min_size), u64::from(self.config.max_size));
        self.size = (self.rng.range(lo, hi) as u32, self.rng.range(lo, hi) as u32);
        d.resize = true;
        d.changes.push(format!("resize {}×{}", self.size.0, self.size.1));
    }

    /// The broken edit halfway and its restoration; the broken frames are drawn filled.
    fn shader_edit(&mut self, f: u64, d: &mut Draft) -> Option<ShaderEdit> {
        let shader = match self.shader_frame {
            Some(b) if f == b => Some(ShaderEdit::Break { file: self.shader_file, kind: self.breakage }),
            Some(b) if f == b + FRAMES_ON_OLD_SHADERS => Some(ShaderEdit::Restore { file: self.shader_file }),
            _ => None,
        };
        match &shader {
            Some(ShaderEdit::Break { file, kind }) => {
                if self.wireframe {
                    self.wireframe = false;
                    d.changes.push("wireframe off".to_string());
                }
                d.changes.push(format!("break {file} ({kind})"))
            }
            Some(ShaderEdit::Restore { file }) => d.changes.push(format!("restore {file}")),
            None => {}
        }
        shader
    }

    fn step(&self, camera: Camera, d: Draft, shader: Option<ShaderEdit>) -> Step {
        let displaced = self.detail == SurfaceDetail::Displacement;
        Step {
            camera,
            model: self.model,
            material: self.material,
            reload: d.reload,
            size: self.size,
            resize: d.resize,
            detail: self.detail,
            tess_level: if displaced { self.config.capped_level(self.model, self.level, self.wireframe) } else { 1 },
            displace_ratio: self.ratio,
            wireframe: self.wireframe,
            shader,
            changes: d.changes,
        }
    }
}

pub(super) fn pick_other<T: Copy + PartialEq>(rng: &mut Rng, items: &[T], current: T) -> T {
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
        eat(crate::render::pipelines::techniques::info(s.detail).name.as_bytes());
        eat(&s.tess_level.to_le_bytes());
        eat(&s.displace_ratio.to_bits().to_le_bytes());
        eat(&[u8::from(s.reload), u8::from(s.resize), u8::from(s.wireframe)]);
        for c in &s.changes {
            eat(c.as_bytes());
        }
    }
    h
}

//! OpenGL's triangle tessellator in general: three independent outer levels and an inner
//! level, in `equal_spacing`, `fractional_odd_spacing` and `fractional_even_spacing`, with GL's
//! rules (each spacing's clamp and rounding; an inner level of 1 beside an outer level above 1).
//!
//! GL's spec (4.6, 11.2.2) leaves the triangles to the implementation. Mesa, like most
//! drivers, uses the D3D11 reference tessellator, and this follows that design so that the two
//! agree point for point and triangle for triangle (`tests/gl_tessellator.rs` holds it to Mesa's
//! GL): positions in 16.16 fixed point; each level split in two mirrored halves, whose
//! fractional points are introduced in "ruler function" order so that a rising level moves
//! points smoothly instead of inserting them all at the middle; concentric rings, each stitched
//! to the next by a strip (the outermost one by a transition strip that joins any two levels).
//!
//! Coordinates are GL's `gl_TessCoord`: weights (u, v, w) of patch corners 0, 1, 2. Outer level
//! i belongs to the edge where weight i is zero, as in GL.

/// How a level becomes segments (GL's `layout(spacing)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Spacing {
    /// Clamped to 1..=64, rounded up to an integer: n equal segments.
    Equal,
    /// Clamped to 1..=63, rounded up to an odd n: n − 2 equal segments and two shorter ones
    /// that grow with the fraction, so points glide as the level changes.
    FractionalOdd,
    /// Clamped to 2..=64, rounded up to an even n, likewise.
    FractionalEven,
}

impl Spacing {
    pub const ALL: [Spacing; 3] = [Spacing::Equal, Spacing::FractionalOdd, Spacing::FractionalEven];

    /// GLSL's name for it.
    pub fn glsl(self) -> &'static str {
        match self {
            Spacing::Equal => "equal_spacing",
            Spacing::FractionalOdd => "fractional_odd_spacing",
            Spacing::FractionalEven => "fractional_even_spacing",
        }
    }

    fn bounds(self) -> (f32, f32) {
        match self {
            Spacing::Equal => (1.0, 64.0),
            Spacing::FractionalOdd => (1.0, 63.0),
            Spacing::FractionalEven => (2.0, 64.0),
        }
    }
}

/// A patch's levels, as a tessellation control shader writes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TessLevels {
    /// `gl_TessLevelOuter[0..3]`: outer level i is the edge opposite corner i (weight i = 0).
    pub outer: [f32; 3],
    /// `gl_TessLevelInner[0]`.
    pub inner: f32,
}

impl TessLevels {
    pub fn uniform(level: f32) -> Self {
        Self { outer: [level; 3], inner: level }
    }
}

/// One patch's tessellation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GeneralPattern {
    /// `gl_TessCoord` of each point: (u, v, 1 − u − v) as Mesa computes them, in f32.
    pub points: Vec<[f32; 3]>,
    /// Counter-clockwise in the (u, v) plane, as GL's `ccw` emits them.
    pub triangles: Vec<[u32; 3]>,
}

impl GeneralPattern {
    /// Each triangle as its three points' weights.
    pub fn barycentric_triangles(&self) -> Vec<[[f64; 3]; 3]> {
        let point = |i: u32| self.points[i as usize].map(f64::from);
        self.triangles.iter().map(|t| t.map(point)).collect()
    }
}

/// 16.16 fixed point, as the reference tessellator computes in.
type Fxp = u32;
const FRACTION_BITS: u32 = 16;
const ONE: Fxp = 1 << FRACTION_BITS;
const ONE_HALF: Fxp = 0x8000;
const ONE_THIRD: Fxp = 0x5555;
const TWO_THIRDS: Fxp = 0xaaaa;
/// The smallest fixed-point fraction, 2⁻¹⁶.
const EPSILON: f32 = 1.0 / 65536.0;

/// 1/n in fixed point for n = 0..=64, rounded as the reference tessellator's table (entry 0 is
/// never used).
const fn reciprocal(n: u32) -> Fxp {
    match (ONE + n / 2).checked_div(n) {
        Some(r) => r,
        None => u32::MAX,
    }
}

fn to_fixed(f: f32) -> Fxp {
    (f64::from(f) * f64::from(ONE)).round_ties_even() as Fxp
}

fn to_float(x: Fxp) -> f32 {
    (x >> FRACTION_BITS) as f32 + (x & (ONE - 1)) as f32 / ONE as f32
}

/// A point's `gl_TessCoord` from its (u, v) in 16.16 fixed point, as Mesa computes it.
pub fn point_from_fixed(u: u32, v: u32) -> [f32; 3] {
    let (u, v) = (to_float(u), to_float(v));
    [u, v, 1.0 - u - v]
}

fn ceil_fxp(x: Fxp) -> Fxp {
    if x & (ONE - 1) != 0 { (x & !(ONE - 1)) + ONE } else { x }
}

fn floor_fxp(x: Fxp) -> Fxp {
    x & !(ONE - 1)
}

/// `val` without its highest set bit (of its lowest byte-aligned group, as the reference
/// computes it).
fn remove_msb(val: u32) -> u32 {
    if val == 0 {
        return 0;
    }
    val & !(1 << (31 - val.leading_zeros()))
}

/// How one level's segments are laid out on a side: its parity and the split of its halves.
#[derive(Clone, Copy, Debug)]
struct Factor {
    odd: bool,
    /// Points on one half of the side (for even parity, without the midpoint).
    half_points: u32,
    /// Points on the whole side.
    points: u32,
    half_fraction: Fxp,
    /// The point of a half from which the floor level has one point fewer.
    split_point: u32,
    inv_floor_segments: Fxp,
    inv_ceil_segments: Fxp,
}

impl Factor {
    fn new(level: Fxp, odd: bool) -> Self {
        let mut half = level.div_ceil(2);
        // A level of 1 is treated as even, whose half (1/2) then also gets the extra half.
        if odd || half == ONE_HALF {
            half += ONE_HALF;
        }
        let (floor, ceil) = (floor_fxp(half), ceil_fxp(half));
        let half_points = ceil >> FRACTION_BITS;
        let split_point = if ceil == floor {
            half_points + 1
        } else if odd {
            if floor == ONE { 0 } else { (remove_msb((floor >> FRACTION_BITS) - 1) << 1) + 1 }
        } else {
            (remove_msb(floor >> FRACTION_BITS) << 1) + 1
        };
        let segments = |x: Fxp| ((x * 2) >> FRACTION_BITS) - u32::from(odd);
        let points = if odd {
            (ceil_fxp(ONE_HALF + level.div_ceil(2)) * 2) >> FRACTION_BITS
        } else {
            ((ceil_fxp(level.div_ceil(2)) * 2) >> FRACTION_BITS) + 1
        };
        Self {
            odd,
            half_points,
            points,
            half_fraction: half - floor,
            split_point,
            inv_floor_segments: reciprocal(segments(floor)),
            inv_ceil_segments: reciprocal(segments(ceil)),
        }
    }

    /// Where point `i` of the side lies, 0 to 1, each half placed as the mirror of the other.
    fn place(&self, mut i: u32) -> Fxp {
        let flip = i >= self.half_points;
        if flip {
            i = 2 * self.half_points - i - u32::from(self.odd);
        }
        if i == self.half_points {
            // Exactly the middle, which the products below cannot make.
            return ONE_HALF;
        }
        let on_floor = if i > self.split_point { i - 1 } else { i };
        let floor_at = on_floor * self.inv_floor_segments;
        let ceil_at = i * self.inv_ceil_segments;
        let at = (floor_at * (ONE - self.half_fraction) + ceil_at * self.half_fraction + ONE_HALF) >> FRACTION_BITS;
        if flip { ONE - at } else { at }
    }
}

/// The levels after GL's clamping and rounding, as factors, or `None` for a discarded patch.
struct Processed {
    outer: [Factor; 3],
    inner: Factor,
    /// Every level is 1: the patch is one triangle.
    minimal: bool,
}

fn process(levels: TessLevels, spacing: Spacing) -> Option<Processed> {
    // GL discards a patch with an outer level ≤ 0 or NaN.
    if levels.outer.iter().any(|&l| l.is_nan() || l <= 0.0) {
        return None;
    }
    let (low, high) = spacing.bounds();
    let integer = spacing == Spacing::Equal;
    let round = |l: f32| if integer { l.ceil() } else { l };
    let outer = levels.outer.map(|l| round(l.clamp(low, high)));
    // Odd spacing: an outer level above 1 forces the inner one above 1 too, so that the patch
    // has an inner ring to stitch to.
    let inner_low = if spacing == Spacing::FractionalOdd && outer.iter().any(|&l| l > 1.0 + EPSILON / 2.0) {
        low + EPSILON
    } else {
        low
    };
    let inner_level = if levels.inner.is_nan() { inner_low } else { levels.inner.clamp(inner_low, high) };
    let inner_level = round(inner_level);
    let odd_of = |l: f32, inner: bool| match spacing {
        // An integer level's own parity; an inner level of 1 counts as even.
        Spacing::Equal => (l as u32) % 2 == 1 && !(inner && l == 1.0),
        Spacing::FractionalOdd => true,
        Spacing::FractionalEven => false,
    };
    let outer_fxp = outer.map(to_fixed);
    let inner_fxp = to_fixed(inner_level);
    let minimal = spacing != Spacing::FractionalEven && inner_fxp == ONE && outer_fxp.iter().all(|&l| l == ONE);
    let outer = [0, 1, 2].map(|e| Factor::new(outer_fxp[e], odd_of(outer[e], false)));
    let mut inner = Factor::new(inner_fxp, odd_of(inner_level, true));
    // At least one inner ring (degenerate where the inner level is 1).
    inner.points = inner.points.max(if inner.odd { 4 } else { 3 });
    Some(Processed { outer, inner, minimal })
}

/// Tessellates one patch as GL (through Mesa) does.
pub fn tessellate(levels: TessLevels, spacing: Spacing) -> GeneralPattern {
    let Some(p) = process(levels, spacing) else {
        return GeneralPattern::default();
    };
    let mut out = Builder::default();
    if p.minimal {
        out.point(0, ONE);
        out.point(0, 0);
        out.point(ONE, 0);
        out.clockwise(0, 1, 2);
    } else {
        out.points(&p);
        out.connectivity(&p);
    }
    GeneralPattern { points: out.points, triangles: out.triangles }
}

/// How many points and triangles [`tessellate`] makes of these levels, without making them:
/// what the adaptive draw allocates before it tessellates (`pattern_counts` in
/// tess_general_core.wgsl mirrors it). The outer ring has one point per outer segment; each
/// inner ring three sides of `inner.points − 1 − 2·ring` points; an even inner level adds the
/// centre. The pattern triangulates a disc, so V points of which B lie on the boundary make
/// 2V − B − 2 triangles.
pub fn counts(levels: TessLevels, spacing: Spacing) -> (u32, u32) {
    let Some(p) = process(levels, spacing) else {
        return (0, 0);
    };
    if p.minimal {
        return (3, 1);
    }
    let boundary: u32 = p.outer.iter().map(|f| f.points - 1).sum();
    let inner = p.inner;
    let rings: u32 = (1..inner.points / 2).map(|ring| 3 * (inner.points - 1 - 2 * ring)).sum();
    let points = boundary + rings + u32::from(!inner.odd);
    (points, 2 * points - boundary - 2)
}

/// Point and triangle lists as the reference tessellator fills them.
#[derive(Default)]
struct Builder {
    points: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    /// While stitching a ring's last side, which wraps round to its first point.
    wrap: Option<Wrap>,
}

/// The index rewrite of a ring's last side: its points are numbered from 0 (inside) and from
/// `outside_base` (outside), and the side's last point on each is the ring's first.
#[derive(Clone, Copy)]
struct Wrap {
    inside_delta: u32,
    inside_last: u32,
    inside_first: u32,
    outside_base: u32,
    outside_delta: u32,
    outside_last: u32,
    outside_first: u32,
}

impl Wrap {
    fn real(&self, i: u32) -> u32 {
        if i >= self.outside_base {
            if i == self.outside_last { self.outside_first } else { i.wrapping_add(self.outside_delta) }
        } else if i == self.inside_last {
            self.inside_first
        } else {
            i + self.inside_delta
        }
    }
}

impl Builder {
    fn point(&mut self, u: Fxp, v: Fxp) {
        self.points.push(point_from_fixed(u, v));
    }

    /// A triangle the reference names clockwise in its own (u, v) terms, which is
    /// counter-clockwise in GL's: what GL's `ccw` emits.
    fn clockwise(&mut self, a: u32, b: u32, c: u32) {
        let real = |i| self.wrap.map_or(i, |w| w.real(i));
        self.triangles.push([real(a), real(b), real(c)]);
    }

    /// The outer ring from corner v = 1 round, then each inner ring spiralling in, then (for
    /// an even inner level) the centre.
    fn points(&mut self, p: &Processed) {
        for (edge, f) in p.outer.iter().enumerate() {
            let end = f.points - 1;
            for i in 0..end {
                // Edges 0 and 2 run against their parameter.
                let at = f.place(if edge % 2 == 1 { i } else { end - i });
                match edge {
                    0 => self.point(0, at),
                    1 => self.point(at, 0),
                    _ => self.point(at, ONE - at),
                }
            }
        }
        let inner = &p.inner;
        for ring in 1..inner.points / 2 {
            let end = inner.points - 1 - ring;
            // How far the ring lies inside, mapped to barycentric size.
            let perp = (inner.place(ring) * TWO_THIRDS + ONE_HALF) >> FRACTION_BITS;
            let inset = perp.div_ceil(2);
            for edge in 0..3 {
                for i in ring..end {
                    let at = inner.place(if edge % 2 == 1 { i } else { end - (i - ring) });
                    match edge {
                        0 => self.point(perp, at - inset),
                        1 => self.point(at - inset, perp),
                        _ => self.point(at - inset, ONE - (at - inset) - perp),
                    }
                }
            }
        }
        if !inner.odd {
            self.point(ONE_THIRD, ONE_THIRD);
        }
    }

    /// The strips between consecutive rings, one side at a time, and the centre triangle of an
    /// odd inner level.
    fn connectivity(&mut self, p: &Processed) {
        let inner = p.inner;
        let rings = inner.points.div_ceil(2);
        let mut outside_factor = p.outer;
        let mut outside_points = p.outer.map(|f| f.points);
        // The inner rings' points follow the outer ring's.
        let mut inside_base: u32 = p.outer.iter().map(|f| f.points).sum::<u32>() - 3;
        let mut outside_base: u32 = 0;
        for ring in 1..rings {
            let inside_points = inner.points - 2 * ring;
            let (first_inside, first_outside) = (inside_base, outside_base);
            for edge in 0..3 {
                let (inside_at, outside_at) = if edge == 2 {
                    let patch_base = inside_points;
                    self.wrap = Some(Wrap {
                        inside_delta: inside_base,
                        inside_last: inside_points - 1,
                        inside_first: first_inside,
                        outside_base: patch_base,
                        outside_delta: outside_base.wrapping_sub(patch_base),
                        outside_last: patch_base + outside_points[edge] - 1,
                        outside_first: first_outside,
                    });
                    (0, patch_base)
                } else {
                    (inside_base, outside_base)
                };
                if ring == 1 {
                    self.stitch_transition((inside_at, inner), (outside_at, outside_factor[edge]));
                } else {
                    self.stitch_regular(inside_points, inside_at, outside_at);
                }
                self.wrap = None;
                outside_base += outside_points[edge] - 1;
                inside_base += inside_points - 1;
                outside_points[edge] = inside_points;
            }
            outside_factor = [inner; 3];
        }
        if inner.odd {
            self.clockwise(outside_base, outside_base + 1, outside_base + 2);
        }
    }

    /// The strip between a side of `inside_points` points and the outside one facing it, with
    /// a corner triangle at each end and diagonals mirrored about the middle.
    fn stitch_regular(&mut self, inside_points: u32, mut inside: u32, mut outside: u32) {
        self.clockwise(outside, outside + 1, inside);
        outside += 1;
        let half = inside_points / 2;
        for p in 0..inside_points - 1 {
            if p < half {
                self.clockwise(outside, inside + 1, inside);
                self.clockwise(outside, outside + 1, inside + 1);
            } else {
                self.clockwise(inside, outside, outside + 1);
                self.clockwise(inside, outside + 1, inside + 1);
            }
            inside += 1;
            outside += 1;
        }
        self.clockwise(outside, outside + 1, inside);
    }

    /// The strip between the outer ring's side (any level) and the first inner ring's: each
    /// half is walked in ruler-function order, advancing on whichever side has a point due.
    fn stitch_transition(&mut self, (mut inside, inside_f): (u32, Factor), (mut outside, outside_f): (u32, Factor)) {
        let inside_half = inside_f.half_points - u32::from(inside_f.odd);
        let outside_half = outside_f.half_points - u32::from(outside_f.odd);
        let start = LOOP_START[inside_half as usize].min(LOOP_START[outside_half as usize]);
        let end = LOOP_END[inside_half as usize].max(LOOP_END[outside_half as usize]);
        let advance_inside = |b: &mut Self, inside: &mut u32, outside: u32| {
            b.clockwise(*inside, outside, *inside + 1);
            *inside += 1;
        };
        let advance_outside = |b: &mut Self, inside: u32, outside: &mut u32| {
            b.clockwise(*outside, *outside + 1, inside);
            *outside += 1;
        };
        if RULER_POSITION[0] < outside_half {
            advance_outside(self, inside, &mut outside);
        }
        // Empty where neither half has more than one point (start 1, end 0).
        let walk = RULER_POSITION.get(start..=end).unwrap_or(&[]);
        for &at in walk {
            if at < inside_half {
                advance_inside(self, &mut inside, outside);
            }
            if at < outside_half {
                advance_outside(self, inside, &mut outside);
            }
        }
        // The middle: a quad where both parities are odd, a triangle where they differ.
        match (inside_f.odd, outside_f.odd) {
            (true, true) => {
                self.clockwise(inside, outside, inside + 1);
                self.clockwise(inside + 1, outside, outside + 1);
                inside += 1;
                outside += 1;
            }
            (false, true) => {
                self.clockwise(inside, outside, outside + 1);
                outside += 1;
            }
            (true, false) => {
                self.clockwise(inside, outside, inside + 1);
                inside += 1;
            }
            (false, false) => {}
        }
        for &at in walk.iter().rev() {
            if at < outside_half {
                advance_outside(self, inside, &mut outside);
            }
            if at < inside_half {
                advance_inside(self, &mut inside, outside);
            }
        }
        if RULER_POSITION[0] < outside_half {
            advance_outside(self, inside, &mut outside);
        }
    }
}

/// Where the i-th point to appear on a half side ends up, at the most points a half holds (32):
/// the ruler-function order in which a rising level introduces points.
const RULER_POSITION: [u32; 33] = [
    0, 32, 16, 8, 17, 4, 18, 9, 19, 2, 20, 10, 21, 5, 22, 11, 23, 1, 24, 12, 25, 6, 26, 13, 27, 3, 28, 14, 29, 7, 30,
    15, 31,
];
/// For a half of h points, the first entry after 0 of [`RULER_POSITION`] below h (0 and 1 skip
/// the walk)...
const LOOP_START: [usize; 33] =
    [1, 1, 17, 9, 9, 5, 5, 5, 5, 3, 3, 3, 3, 3, 3, 3, 3, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2];
/// ...and the last.
const LOOP_END: [usize; 33] = [
    0, 0, 17, 17, 25, 25, 25, 25, 29, 29, 29, 29, 29, 29, 29, 29, 31, 31, 31, 31, 31, 31, 31, 31, 31, 31, 31, 31, 31,
    31, 31, 31, 32,
];

#[cfg(test)]
mod tests;

//! Tiling gradient noise for the generated materials (`procedural`, `terrain`): octave o has a
//! lattice of `base_cells << o` cells across the texture, taken modulo that count, so the
//! surface repeats seamlessly. Besides values it gives intervals: bounds on an octave over a
//! uv rectangle, from which a generator bounds its heights without making its pages.

/// 16 unit gradients evenly around the circle: a table lookup instead of a sine and cosine per
/// lattice corner keeps page generation cheap for the loader threads.
const GRADIENTS: [(f32, f32); 16] = [
    (1.0, 0.0),
    (0.9238795, 0.38268343),
    (0.70710677, 0.70710677),
    (0.38268343, 0.9238795),
    (0.0, 1.0),
    (-0.38268343, 0.9238795),
    (-0.70710677, 0.70710677),
    (-0.9238795, 0.38268343),
    (-1.0, 0.0),
    (-0.9238795, -0.38268343),
    (-0.70710677, -0.70710677),
    (-0.38268343, -0.9238795),
    (0.0, -1.0),
    (0.38268343, -0.9238795),
    (0.70710677, -0.70710677),
    (0.9238795, -0.38268343),
];

/// |noise| can reach at most this: each corner's term is a unit gradient dotted with an offset
/// of length at most √2, and the interpolation weights sum to one.
pub const NOISE_LIMIT: f32 = std::f32::consts::SQRT_2;

fn hash(x: u32, y: u32, octave: u32, seed: u32) -> u32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841) ^ octave.wrapping_mul(0xcb1a_b31f) ^ seed;
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^ (h >> 15)
}

/// The four lattice gradients of the cell an octave last evaluated. Neighbouring texels mostly
/// share a cell, so a page hashes each cell once rather than once per texel.
#[derive(Clone, Copy)]
pub struct Cell {
    key: (i64, i64),
    gradients: [(f32, f32); 4],
}

/// One [`Cell`] per octave, for a run of nearby lookups.
pub type Cells = [Option<Cell>; 32];

/// `f64::floor`, which on baseline x86-64 is a call into libm, for the noise's lattice
/// coordinates (finite, far inside the range of i64).
fn floor(x: f64) -> i64 {
    let i = x as i64;
    i - i64::from(i as f64 > x)
}

fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// An interval of values, `[lo, hi]`.
pub type Interval = [f32; 2];

/// `a + (b - a) * s` over `a` in A, `b` in B and `s` in S ⊂ [0, 1]: increasing in a and b, and
/// linear in s, so its extremes lie at S's ends.
fn lerp_interval(a: Interval, b: Interval, s: Interval) -> Interval {
    let at = |x: f32, y: f32, t: f32| x + (y - x) * t;
    [at(a[0], b[0], s[0]).min(at(a[0], b[0], s[1])), at(a[1], b[1], s[0]).max(at(a[1], b[1], s[1]))]
}

/// `g · (x, y)` over a rectangle of (x, y): linear, so extreme at its corners.
fn dot_interval((gx, gy): (f32, f32), x: Interval, y: Interval) -> Interval {
    let (ax, bx) = (gx * x[0], gx * x[1]);
    let (ay, by) = (gy * y[0], gy * y[1]);
    [ax.min(bx) + ay.min(by), ax.max(bx) + ay.max(by)]
}

/// Gradient noise that tiles across the texture.
pub struct GradientNoise {
    pub seed: u32,
    /// Lattice cells across the texture in octave 0.
    pub base_cells: u32,
}

impl GradientNoise {
    fn cells(&self, octave: u32) -> u32 {
        self.base_cells << octave
    }

    fn gradients(&self, key: (i64, i64), octave: u32) -> [(f32, f32); 4] {
        let cells = self.cells(octave);
        let (ix, iy) = (key.0.rem_euclid(i64::from(cells)) as u32, key.1.rem_euclid(i64::from(cells)) as u32);
        let (jx, jy) = ((ix + 1) % cells, (iy + 1) % cells);
        [(ix, iy), (jx, iy), (ix, jy), (jx, jy)]
            .map(|(cx, cy)| GRADIENTS[(hash(cx, cy, octave, self.seed) >> 28) as usize])
    }

    /// One octave at `(u, v)` in 0..1 of the texture, within ±[`NOISE_LIMIT`] (about ±0.7 in
    /// practice). The cell's gradients come from `cell` when it holds them, and are left there.
    pub fn value(&self, u: f64, v: f64, octave: u32, cell: &mut Option<Cell>) -> f32 {
        let cells = f64::from(self.cells(octave));
        let (x, y) = (u * cells, v * cells);
        let key = (floor(x), floor(y));
        let (tx, ty) = ((x - key.0 as f64) as f32, (y - key.1 as f64) as f32);
        let g = match cell {
            Some(c) if c.key == key => c.gradients,
            _ => {
                let gradients = self.gradients(key, octave);
                *cell = Some(Cell { key, gradients });
                gradients
            }
        };
        let dot = |(gx, gy): (f32, f32), dx: f32, dy: f32| gx * dx + gy * dy;
        let (a, b) = (dot(g[0], tx, ty), dot(g[1], tx - 1.0, ty));
        let (c, d) = (dot(g[2], tx, ty - 1.0), dot(g[3], tx - 1.0, ty - 1.0));
        let (sx, sy) = (fade(tx), fade(ty));
        let top = a + (b - a) * sx;
        let bottom = c + (d - c) * sx;
        top + (bottom - top) * sy
    }

    /// Bounds on one octave over the uv rectangle `u`×`v`: exact-ish interval arithmetic
    /// inside each lattice cell it overlaps (up to 3×3 of them), the whole ±[`NOISE_LIMIT`]
    /// where it spans more.
    pub fn interval(&self, u: Interval, v: Interval, octave: u32) -> Interval {
        let cells = f64::from(self.cells(octave));
        let (x0, x1) = (f64::from(u[0]) * cells, f64::from(u[1]) * cells);
        let (y0, y1) = (f64::from(v[0]) * cells, f64::from(v[1]) * cells);
        let (kx0, kx1, ky0, ky1) = (floor(x0), floor(x1), floor(y0), floor(y1));
        if kx1 - kx0 > 2 || ky1 - ky0 > 2 {
            return [-NOISE_LIMIT, NOISE_LIMIT];
        }
        let mut out = [f32::INFINITY, f32::NEG_INFINITY];
        for ky in ky0..=ky1 {
            for kx in kx0..=kx1 {
                // The part of the rectangle inside this cell, in the cell's own 0..1.
                let tx = [(x0 - kx as f64).max(0.0) as f32, (x1 - kx as f64).min(1.0) as f32];
                let ty = [(y0 - ky as f64).max(0.0) as f32, (y1 - ky as f64).min(1.0) as f32];
                let g = self.gradients((kx, ky), octave);
                let (a, b) = (dot_interval(g[0], tx, ty), dot_interval(g[1], [tx[0] - 1.0, tx[1] - 1.0], ty));
                let ty1 = [ty[0] - 1.0, ty[1] - 1.0];
                let (c, d) = (dot_interval(g[2], tx, ty1), dot_interval(g[3], [tx[0] - 1.0, tx[1] - 1.0], ty1));
                let (sx, sy) = ([fade(tx[0]), fade(tx[1])], [fade(ty[0]), fade(ty[1])]);
                let n = lerp_interval(lerp_interval(a, b, sx), lerp_interval(c, d, sx), sy);
                out = [out[0].min(n[0]), out[1].max(n[1])];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_table_holds_unit_vectors_around_the_circle() {
        for (k, (x, y)) in GRADIENTS.iter().enumerate() {
            let a = k as f32 * std::f32::consts::TAU / 16.0;
            assert!((x - a.cos()).abs() < 1e-6 && (y - a.sin()).abs() < 1e-6, "{k}");
        }
    }

    #[test]
    fn an_interval_holds_every_value_inside_its_rectangle() {
        let noise = GradientNoise { seed: 5, base_cells: 4 };
        let mut s = 99u32;
        let mut next = || {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..300 {
            let octave = (next() * 6.0) as u32;
            let (u0, v0) = (next(), next());
            let size = next() * next() * 0.3;
            let (u, v) = ([u0, u0 + size], [v0, v0 + size * next()]);
            let bounds = noise.interval(u, v, octave);
            let mut cell = None;
            for i in 0..=16 {
                for j in 0..=16 {
                    let x = f64::from(u[0]) + f64::from(u[1] - u[0]) * f64::from(i) / 16.0;
                    let y = f64::from(v[0]) + f64::from(v[1] - v[0]) * f64::from(j) / 16.0;
                    let n = noise.value(x, y, octave, &mut cell);
                    assert!(
                        n >= bounds[0] - 1e-5 && n <= bounds[1] + 1e-5,
                        "{n} outside {bounds:?} at octave {octave}"
                    );
                }
            }
        }
    }
}

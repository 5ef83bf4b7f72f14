//! Procedural tiling materials: albedo, tangent-space normal, specular and
//! height maps for the bricks and cobblestone surfaces of the thesis.
//!
//! Every map tiles exactly. Each texel is a sample of a function of the UV
//! position that has period 1 in both directions: noise lattices have an
//! integer number of cells per tile and wrap their indices, brick courses and
//! Worley cells come in whole numbers per tile, and the normal map takes its
//! differences with wrap-around. The last column therefore continues into
//! the first exactly as any interior column continues into its neighbour.
//!
//! Randomness comes from an integer hash, so output is identical on every
//! run.

use std::f32::consts::FRAC_PI_2;
use std::io;
use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{GrayImage, ImageBuffer, Luma, Rgb, RgbImage};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuiltinMaterial {
    Bricks,
    Cobblestone,
}

impl BuiltinMaterial {
    pub const ALL: [Self; 2] = [Self::Bricks, Self::Cobblestone];

    pub fn name(self) -> &'static str {
        match self {
            Self::Bricks => "bricks",
            Self::Cobblestone => "cobblestone",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
}

pub struct MaterialMaps {
    /// sRGB albedo.
    pub color: RgbImage,
    /// Tangent-space normal map, OpenGL convention: red = +u (towards the
    /// right of the image), green = +v (towards the top of the image), blue =
    /// out of the surface; each component stored as
    /// `round((n * 0.5 + 0.5) * 255)`.
    pub normal: RgbImage,
    /// Specular intensity, linear.
    pub specular: GrayImage,
    /// Height, 0 = lowest, 65535 = highest.
    pub height: ImageBuffer<Luma<u16>, Vec<u16>>,
}

/// Depth of the height map's full range, in texel widths, that the normal
/// maps are computed for: a height difference of `Δh` (with the height
/// scaled to [0, 1]) between two texels one texel apart tilts the normal by
/// `atan(NORMAL_STRENGTH * Δh)`.
///
/// The relation is per texel, so in UV units the full range is
/// `NORMAL_STRENGTH / size` deep: 12/1024 ≈ 0.0117 of a tile for the bundled
/// 1024² maps. Geometry displaced by `h * NORMAL_STRENGTH / size` times the
/// world-space width of one UV tile agrees with the normal map. At 1024² the
/// brick bevels tilt the normal by 30–60°, mostly 40–50°, and the
/// cobblestone shoulders by up to about 40°.
pub const NORMAL_STRENGTH: f32 = 12.0;

/// Generates all maps of `material` at `size` × `size` texels.
///
/// Features are laid out in UV units, so the pattern looks the same at any
/// size; only the finest grain follows the texel size. `size` must be at
/// least 1.
pub fn generate(material: BuiltinMaterial, size: u32) -> MaterialMaps {
    assert!(size > 0, "material size must be at least one texel");
    let sampler = Sampler::new(material, size);
    let texels = evaluate(&sampler, size);

    let pixel = |x: u32, y: u32| &texels[(y * size + x) as usize];
    let color = RgbImage::from_fn(size, size, |x, y| Rgb(pixel(x, y).color.map(to_u8)));
    let specular = GrayImage::from_fn(size, size, |x, y| Luma([to_u8(pixel(x, y).specular)]));
    let height =
        ImageBuffer::from_fn(size, size, |x, y| Luma([(pixel(x, y).height.clamp(0.0, 1.0) * 65535.0).round() as u16]));
    let normal = normal_from_height(&height, NORMAL_STRENGTH);
    MaterialMaps { color, normal, specular, height }
}

/// Tangent-space normals from a height map by central differences with
/// wrap-around, for the frame +u = +x (columns) and +v = towards the top of
/// the image (decreasing row):
///
/// `dh/du = (h[x+1] - h[x-1]) / 2`, `dh/dv = (h[y-1] - h[y+1]) / 2`,
/// `n = normalize(-strength * dh/du, -strength * dh/dv, 1)` with `h` in
/// [0, 1], stored as `round((n * 0.5 + 0.5) * 255)`.
pub fn normal_from_height(height: &ImageBuffer<Luma<u16>, Vec<u16>>, strength: f32) -> RgbImage {
    let (w, h) = height.dimensions();
    let at = |x: u32, y: u32| f32::from(height.get_pixel(x, y).0[0]) / 65535.0;
    RgbImage::from_fn(w, h, |x, y| {
        let (left, right) = ((x + w - 1) % w, (x + 1) % w);
        let (above, below) = ((y + h - 1) % h, (y + 1) % h);
        let dh_du = 0.5 * (at(right, y) - at(left, y));
        let dh_dv = 0.5 * (at(x, above) - at(x, below));
        let n = [-strength * dh_du, -strength * dh_dv, 1.0];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        Rgb(n.map(|c| ((c / len * 0.5 + 0.5) * 255.0).round() as u8))
    })
}

/// Writes `color.png`, `normal.png`, `specular.png` (8-bit grey) and
/// `height.png` (16-bit grey) into `dir`, creating it if needed.
pub fn write_material_dir(dir: &Path, maps: &MaterialMaps) -> io::Result<()> {
    // Encoding into memory first lets a failed write surface as an error;
    // a buffered file writer dropped by the encoder would swallow it.
    fn png(write: impl FnOnce(PngEncoder<&mut Vec<u8>>) -> image::ImageResult<()>) -> io::Result<Vec<u8>> {
        let mut bytes = Vec::new();
        // Default rather than best compression: noise barely compresses, so best would
        // buy little size for much longer encoding.
        write(PngEncoder::new_with_quality(&mut bytes, CompressionType::Default, FilterType::Adaptive))
            .map_err(io::Error::other)?;
        Ok(bytes)
    }
    std::fs::create_dir_all(dir)?;
    let files = [
        ("color.png", png(|e| maps.color.write_with_encoder(e))?),
        ("normal.png", png(|e| maps.normal.write_with_encoder(e))?),
        ("specular.png", png(|e| maps.specular.write_with_encoder(e))?),
        ("height.png", png(|e| maps.height.write_with_encoder(e))?),
    ];
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes)?;
    }
    Ok(())
}

fn to_u8(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// What one texel of a material is before quantisation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Texel {
    height: f32,
    color: [f32; 3],
    specular: f32,
}

struct Sampler {
    material: BuiltinMaterial,
    /// One texel in UV units, for anti-aliasing material boundaries.
    texel: f32,
    /// Lattice cells per tile of the finest grain, about two texels each.
    grain: u32,
    worley_points: Vec<(f32, f32)>,
}

impl Sampler {
    fn new(material: BuiltinMaterial, size: u32) -> Self {
        Self { material, texel: 1.0 / size as f32, grain: (size / 2).max(1), worley_points: worley_points() }
    }

    /// `s` grows to the right and `t` downwards (image rows); both have
    /// period 1, so any real value is accepted.
    fn sample(&self, s: f32, t: f32) -> Texel {
        match self.material {
            BuiltinMaterial::Bricks => self.bricks(s, t),
            BuiltinMaterial::Cobblestone => self.cobblestone(s, t),
        }
    }

    // One function on purpose: the brick or the mortar at (s, t), each shown only where it
    // shows, is one texel built from the same local coordinates, top to bottom.
    fn bricks(&self, s: f32, t: f32) -> Texel {
        const COURSES: u32 = 8;
        const PER_COURSE: u32 = 4;
        const MORTAR_HALF: f32 = 0.0075;
        const BEVEL: f32 = 0.011;
        const CORNER: f32 = 0.006;
        const MORTAR_LEVEL: f32 = 0.12;
        const BRICK_LEVEL: f32 = 0.82;
        let (brick_w, brick_h) = (1.0 / PER_COURSE as f32, 1.0 / COURSES as f32);

        let row_f = t * COURSES as f32;
        let row = wrap(row_f.floor(), COURSES);
        // Running bond; an even course count keeps the offset pattern whole.
        let col_f = s * PER_COURSE as f32 + if row % 2 == 1 { 0.5 } else { 0.0 };
        let col = wrap(col_f.floor(), PER_COURSE);
        let local_x = (col_f - col_f.floor() - 0.5) * brick_w;
        let local_y = (row_f - row_f.floor() - 0.5) * brick_h;
        let brick_id = row * PER_COURSE + col;
        let rnd = |k: u32| unit(hash3(brick_id, k, 0x6b72_6963));

        // Noise on the outline reads as worn, chipped edges.
        let ragged = 0.003 * fbm(s, t, 24, 3, 11) + 0.001 * fbm(s, t, 96, 2, 12);
        let inside =
            -rounded_box(local_x, local_y, 0.5 * brick_w - MORTAR_HALF, 0.5 * brick_h - MORTAR_HALF, CORNER) + ragged;
        let bevel = ((inside / BEVEL).clamp(0.0, 1.0) * FRAC_PI_2).sin();
        let coverage = (inside / self.texel + 0.5).clamp(0.0, 1.0);
        let grain = value_noise(s, t, self.grain, 13);

        // Each surface is only evaluated where it shows, which roughly halves
        // the noise evaluations.
        let brick = if bevel > 0.0 || coverage > 0.0 {
            // Bricks are laid slightly unevenly: a per-brick offset and tilt.
            let tilt = 0.03 * (rnd(0) - 0.5) * local_x / brick_w + 0.03 * (rnd(1) - 0.5) * local_y / brick_h;
            let pits = 0.05 * (fbm(s, t, 128, 2, 15) - 0.45).max(0.0);
            let height =
                BRICK_LEVEL + 0.05 * (rnd(2) - 0.5) + tilt + 0.025 * fbm(s, t, 48, 4, 16) - pits + 0.006 * grain;

            let palette = [[0.47, 0.17, 0.12], [0.60, 0.27, 0.17], [0.50, 0.29, 0.21]];
            let base = lerp3(palette[(rnd(3) * 3.0) as usize % 3], palette[(rnd(4) * 3.0) as usize % 3], rnd(5));
            let shade =
                (0.85 + 0.3 * rnd(6)) * (1.0 + 0.08 * fbm(s, t, 16, 4, 17)) * (0.82 + 0.18 * bevel) - 2.0 * pits;

            // Damp patches make some bricks, and parts of bricks, a little
            // glossier.
            let damp = smoothstep(-0.2, 0.5, fbm(s, t, 8, 3, 19));
            Texel {
                height,
                color: base.map(|c| c * shade + 0.015 * grain),
                specular: 0.08 + 0.14 * damp + 0.03 * rnd(7),
            }
        } else {
            Texel::default()
        };
        let mortar = if bevel < 1.0 || coverage < 1.0 {
            // Mortar darkens where it meets the bricks, as if occluded by them.
            let occlusion = 0.85 + 0.15 * (-inside / MORTAR_HALF).clamp(0.0, 1.0);
            let shade = (0.93 + 0.07 * fbm(s, t, 64, 3, 18)) * occlusion;
            Texel {
                height: MORTAR_LEVEL + 0.03 * fbm(s, t, 128, 3, 14) + 0.01 * grain,
                color: [0.70, 0.68, 0.64].map(|c| c * shade + 0.02 * grain),
                specular: 0.04,
            }
        } else {
            Texel::default()
        };
        blend(mortar, brick, bevel, coverage)
    }

    fn cobblestone(&self, s: f32, t: f32) -> Texel {
        const GAP_HALF: f32 = 0.005;
        const ROUNDING: f32 = 0.035;
        const GAP_LEVEL: f32 = 0.04;

        let cell = worley(&self.worley_points, s, t);
        let rnd = |k: u32| unit(hash3(cell.id, k, 0x636f_6262));
        let ragged = 0.004 * fbm(s, t, 24, 3, 21) + 0.0012 * fbm(s, t, 96, 2, 22);
        let inside = cell.edge - GAP_HALF + ragged;
        let shoulder = 1.0 - (1.0 - (inside / ROUNDING).clamp(0.0, 1.0)).powi(3);
        let coverage = (inside / self.texel + 0.5).clamp(0.0, 1.0);
        let grain = value_noise(s, t, self.grain, 23);

        let stone = if shoulder > 0.0 || coverage > 0.0 {
            // A gentle dome over the whole stone on top of the rounded shoulder.
            let dome = 0.12 * smoothstep(0.0, 0.07, cell.edge);
            let height = 0.66 + 0.1 * rnd(0) + dome + 0.03 * fbm(s, t, 48, 4, 25) + 0.006 * grain;
            let lum = 0.36 + 0.24 * rnd(1);
            let tint = lerp3([1.06, 1.0, 0.9], [0.94, 0.98, 1.06], rnd(2));
            let shade = lum * (1.0 + 0.12 * fbm(s, t, 20, 4, 26)) * (0.7 + 0.3 * shoulder);
            // Worn, polished tops catch the light; the sunken sides do not.
            let polish = 0.75 + 0.25 * fbm(s, t, 32, 3, 28);
            Texel {
                height,
                color: tint.map(|c| c * shade + 0.015 * grain),
                specular: 0.03 + (0.12 + 0.45 * shoulder * shoulder * polish) * shoulder,
            }
        } else {
            Texel::default()
        };
        let gap = if shoulder < 1.0 || coverage < 1.0 {
            let shade = 1.0 + 0.3 * fbm(s, t, 64, 3, 27);
            Texel {
                height: GAP_LEVEL + 0.03 * fbm(s, t, 96, 3, 24) + 0.01 * grain,
                color: [0.13, 0.11, 0.09].map(|c| c * shade),
                specular: 0.03,
            }
        } else {
            Texel::default()
        };
        blend(gap, stone, shoulder, coverage)
    }
}

/// Mixes a recessed surface into a raised one: height and specular follow
/// the edge profile, colour follows the anti-aliased outline.
fn blend(low: Texel, high: Texel, profile: f32, coverage: f32) -> Texel {
    let mix = |a: f32, b: f32, w: f32| a + (b - a) * w;
    Texel {
        height: mix(low.height, high.height, profile),
        color: lerp3(low.color, high.color, coverage),
        specular: mix(low.specular, high.specular, profile),
    }
}

/// Evaluates the sampler at texel centres, split over rows across threads.
fn evaluate(sampler: &Sampler, size: u32) -> Vec<Texel> {
    let mut texels = vec![Texel::default(); (size * size) as usize];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows_per_chunk = (size as usize).div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        for (chunk_index, chunk) in texels.chunks_mut(rows_per_chunk * size as usize).enumerate() {
            scope.spawn(move || {
                let first_row = chunk_index * rows_per_chunk;
                for (i, texel) in chunk.iter_mut().enumerate() {
                    let x = (i % size as usize) as f32;
                    let y = (first_row + i / size as usize) as f32;
                    *texel = sampler.sample((x + 0.5) / size as f32, (y + 0.5) / size as f32);
                }
            });
        }
    });
    texels
}

struct WorleyCell {
    id: u32,
    /// Distance to the cell's border in UV units, with corners rounded off
    /// and capped at `WORLEY_EDGE_CAP` cells, past which no stone feature
    /// changes any more.
    edge: f32,
}

/// 7 × 7 = 49 stones per tile.
const WORLEY_GRID: u32 = 7;
const WORLEY_EDGE_CAP: f32 = 0.6;
/// Smooth-min radius in cell units: rounds the polygon corners.
const WORLEY_CORNER: f32 = 0.18;

/// Feature point of each cell as an offset inside the cell, indexed by
/// `row * WORLEY_GRID + column`.
fn worley_points() -> Vec<(f32, f32)> {
    const JITTER: f32 = 0.8;
    let jitter = |id: u32, axis: u32| 0.5 * (1.0 - JITTER) + JITTER * unit(hash3(id, axis, 0x776f_726c));
    (0..WORLEY_GRID * WORLEY_GRID).map(|id| (jitter(id, 0), jitter(id, 1))).collect()
}

/// Jittered-grid Voronoi cell containing (`s`, `t`). Cell indices wrap for
/// the lookup while feature points stay in unwrapped coordinates, so
/// distances across the tile border come out right.
fn worley(points: &[(f32, f32)], s: f32, t: f32) -> WorleyCell {
    let grid = WORLEY_GRID as f32;
    let (px, py) = (s * grid, t * grid);
    let (cx, cy) = (px.floor(), py.floor());
    // Jitter keeps every point inside its cell, so the nearest one is within
    // two cells; a 5 × 5 neighbourhood also holds the nearest one's
    // neighbours that can bound the cell within the capped edge distance.
    let mut near = [(0u32, 0.0f32, 0.0f32, 0.0f32); 25];
    for (k, slot) in near.iter_mut().enumerate() {
        let gx = cx + (k % 5) as f32 - 2.0;
        let gy = cy + (k / 5) as f32 - 2.0;
        let id = wrap(gy, WORLEY_GRID) * WORLEY_GRID + wrap(gx, WORLEY_GRID);
        let (jx, jy) = points[id as usize];
        let (x, y) = (gx + jx, gy + jy);
        *slot = (id, x, y, (x - px) * (x - px) + (y - py) * (y - py));
    }
    let (nearest_index, nearest) =
        near.iter().copied().enumerate().min_by(|a, b| a.1.3.total_cmp(&b.1.3)).unwrap_or_default();

    // The bisector with b is at least (|b - p| - |a - p|) / 2 away, so points
    // beyond this radius cannot lower the capped edge distance.
    let reach = nearest.3.sqrt() + 2.0 * (WORLEY_EDGE_CAP + WORLEY_CORNER);
    let mut edge = WORLEY_EDGE_CAP;
    for (k, &(_, bx, by, d2)) in near.iter().enumerate() {
        if k == nearest_index || d2 > reach * reach {
            continue;
        }
        let (dx, dy) = (bx - nearest.1, by - nearest.2);
        let to_bisector = (d2 - nearest.3) / (2.0 * (dx * dx + dy * dy).sqrt());
        edge = smooth_min(edge, to_bisector, WORLEY_CORNER);
    }
    WorleyCell { id: nearest.0, edge: edge / grid }
}

/// Polynomial smooth minimum; equals `min` when `a` and `b` differ by more
/// than `k`.
fn smooth_min(a: f32, b: f32, k: f32) -> f32 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// Signed distance from a point to a box of half-size (`hx`, `hy`) with
/// corners rounded by `r`, centred on the origin; negative inside.
fn rounded_box(x: f32, y: f32, hx: f32, hy: f32, r: f32) -> f32 {
    let qx = x.abs() - hx + r;
    let qy = y.abs() - hy + r;
    let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
    outside + qx.max(qy).min(0.0) - r
}

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn lerp3(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * t)
}

/// Lattice index `i` reduced to `0..period`.
fn wrap(i: f32, period: u32) -> u32 {
    (i as i64).rem_euclid(i64::from(period)) as u32
}

/// Chris Wellons' "lowbias32" integer finaliser.
fn mix32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

fn hash3(a: u32, b: u32, seed: u32) -> u32 {
    mix32(a ^ mix32(b ^ mix32(seed.wrapping_add(0x9e37_79b9))))
}

/// Uniform in [0, 1).
fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Value noise in [-1, 1] with `freq` lattice cells per unit and period 1.
fn value_noise(s: f32, t: f32, freq: u32, seed: u32) -> f32 {
    let (x, y) = (s * freq as f32, t * freq as f32);
    let (x0, y0) = (x.floor(), y.floor());
    let fade = |f: f32| f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let (fx, fy) = (fade(x - x0), fade(y - y0));
    let (ix, iy) = (wrap(x0, freq), wrap(y0, freq));
    let (ix1, iy1) = ((ix + 1) % freq, (iy + 1) % freq);
    // Hashing the seed once and finishing each lattice point with a single
    // bijective mix keeps this, the innermost loop, cheap.
    let key = hash3(freq, seed, 0x6e6f_6973);
    let corner = |cx: u32, cy: u32| unit(mix32((cy * freq + cx) ^ key)) * 2.0 - 1.0;
    let (c00, c10) = (corner(ix, iy), corner(ix1, iy));
    let (c01, c11) = (corner(ix, iy1), corner(ix1, iy1));
    let top = c00 + (c10 - c00) * fx;
    let bottom = c01 + (c11 - c01) * fx;
    top + (bottom - top) * fy
}

/// Fractal sum of `octaves` value-noise layers starting at `freq`, each at
/// twice the frequency and half the amplitude; normalised to about [-1, 1].
/// Doubling an integer frequency keeps every octave periodic over the tile.
fn fbm(s: f32, t: f32, freq: u32, octaves: u32, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 1.0;
    let mut total = 0.0;
    for octave in 0..octaves {
        sum += amplitude * value_noise(s, t, freq << octave, seed.wrapping_mul(31).wrapping_add(octave));
        total += amplitude;
        amplitude *= 0.5;
    }
    sum / total
}

#[cfg(test)]
mod tests;

//! The procedural terrain: hills, ridged mountains and lakes, 131072² texels by default, made
//! page by page on demand like the rock (`procedural`), laid once over the bundled terrain
//! grid. It is the default scene: a surface whose detail runs from the mountains' shapes down
//! to single texels, which only adaptive tessellation and the virtual texture together can
//! show at every distance.
//!
//! Height is a smooth base (two plain gradient-noise octaves) and ridged detail (every finer
//! octave) that only the higher ground carries; below the water line the surface is the flat
//! water. Each level is band-limited as the rock's is: a texel of level l sums the octaves
//! whose cells span at least two of its texels and fades the next one in. Because the generator
//! can bound its own noise over a rectangle (`noise::GradientNoise::interval`), it knows where
//! the lakes are without making their pages, and offers that as height bounds: the water is
//! flat, so adaptive tessellation's flatness rule draws it at level 1.

use anyhow::Result;

use super::bounds::HeightBounds;
use super::layout::{PAGE_STORED, PageId, VtLayout, Wrap};
use super::noise::{Cells, GradientNoise, Interval, NOISE_LIMIT};
use super::source::{PageData, PageSource};

pub const DEFAULT_SIZE: u32 = 1 << 17;
/// Lattice cells across the texture in the coarsest octave: a handful of hills and valleys
/// over the grid.
const BASE_CELLS: u32 = 4;
const GAIN: f32 = 0.5;
/// Octaves below this shape the land; the rest are ridged detail.
const RIDGED_FROM: u32 = 2;
/// The water's surface, as a height.
pub const WATER: f32 = 0.3;
/// raw height = LAND + BASE_SCALE × base + mountains × detail, where mountains rise from 0 to
/// 1 as the base goes from MOUNTAINS_FROM to MOUNTAINS_TO.
const LAND: f32 = 0.45;
const BASE_SCALE: f32 = 0.5;
const MOUNTAINS_FROM: f32 = -0.1;
const MOUNTAINS_TO: f32 = 0.5;
const DETAIL_SCALE: f32 = 1.1;
/// The bounds' grid: cells across the texture at its finest (a level-0 page is 128 texels).
const BOUNDS_CELLS: u32 = 1024;
/// The displace ratio the terrain is made for (the bundled terrain model's default): its
/// normal map matches the displaced surface's slopes at this ratio.
pub const DISPLACE_RATIO: f32 = 0.12;
/// World units the bundled terrain grid spans.
const WORLD_SIZE: f32 = 2.0;

pub struct ProceduralTerrain {
    layout: VtLayout,
    noise: GradientNoise,
    octaves: u32,
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn ridge(n: f32) -> f32 {
    0.7 - 2.0 * n.abs()
}

fn ridge_interval(n: Interval) -> Interval {
    let abs = if n[0] >= 0.0 {
        n
    } else if n[1] <= 0.0 {
        [-n[1], -n[0]]
    } else {
        [0.0, (-n[0]).max(n[1])]
    };
    [ridge(abs[1]), ridge(abs[0])]
}

fn add(a: Interval, b: Interval) -> Interval {
    [a[0] + b[0], a[1] + b[1]]
}

fn times(a: Interval, b: Interval) -> Interval {
    let p = [a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]];
    [p.iter().copied().fold(f32::INFINITY, f32::min), p.iter().copied().fold(f32::NEG_INFINITY, f32::max)]
}

/// The land's shape from the base and the detail sums (values or interval ends alike).
fn raw_height(base: f32, detail: f32) -> f32 {
    LAND + BASE_SCALE * base + smoothstep(MOUNTAINS_FROM, MOUNTAINS_TO, base) * DETAIL_SCALE * detail
}

/// Water where the land is below it, and 0..1 like every height.
fn surface(raw: f32) -> f32 {
    raw.max(WATER).clamp(0.0, 1.0)
}

impl ProceduralTerrain {
    pub fn new(size: u32, seed: u32) -> Result<Self> {
        let layout = VtLayout::new(size, size, Wrap::Repeat)?;
        // Down to cells of 2 level-0 texels.
        let octaves = (size / BASE_CELLS / 2).max(1).ilog2() + 1;
        Ok(Self { layout, noise: GradientNoise { seed, base_cells: BASE_CELLS }, octaves })
    }

    /// How much of octave `o` a texel of `level` keeps: all of it while the octave's cells span
    /// four of its texels, none below two, faded between.
    fn weight(&self, o: u32, level: u32) -> f32 {
        let texel = 1u64 << level;
        let cell = u64::from(self.layout.width) / (u64::from(BASE_CELLS) << o);
        if cell >= 4 * texel {
            1.0
        } else if cell >= 2 * texel {
            (cell as f32 / texel as f32 - 2.0) / 2.0
        } else {
            0.0
        }
    }

    /// The land before the water at `(u, v)`, band-limited for texels of `level`, and the base
    /// alone (for the colours).
    fn land_in(&self, u: f64, v: f64, level: u32, cells: &mut Cells) -> (f32, f32) {
        let (mut base, mut detail, mut amplitude) = (0.0f32, 0.0f32, 1.0f32);
        for o in 0..self.octaves {
            let w = self.weight(o, level);
            if w > 0.0 {
                let n = self.noise.value(u, v, o, &mut cells[o as usize]);
                if o < RIDGED_FROM {
                    base += w * amplitude * n;
                } else {
                    detail += w * amplitude * ridge(n);
                }
            }
            amplitude *= GAIN;
        }
        (raw_height(base, detail), base)
    }

    /// Height in 0..1 at `(u, v)`, band-limited for texels of `level`.
    pub fn height(&self, u: f64, v: f64, level: u32) -> f32 {
        surface(self.land_in(u, v, level, &mut [None; 32]).0)
    }

    /// Bounds on the land before the water over the uv rectangle `u`×`v`, at every level the
    /// base keeps whole (`bounded_levels`): a level keeps between none and all of each detail
    /// octave, so a detail octave's interval is widened to hold zero.
    fn land_interval(&self, u: Interval, v: Interval) -> Interval {
        let (mut base, mut detail, mut amplitude) = ([0.0f32; 2], [0.0f32; 2], 1.0f32);
        for o in 0..self.octaves {
            let n =
                if amplitude * NOISE_LIMIT < 1e-4 { [-NOISE_LIMIT, NOISE_LIMIT] } else { self.noise.interval(u, v, o) };
            if o < RIDGED_FROM {
                base = add(base, [amplitude * n[0], amplitude * n[1]]);
            } else {
                let r = ridge_interval(n);
                detail = add(detail, [amplitude * r[0].min(0.0), amplitude * r[1].max(0.0)]);
            }
            amplitude *= GAIN;
        }
        let mountains =
            [smoothstep(MOUNTAINS_FROM, MOUNTAINS_TO, base[0]), smoothstep(MOUNTAINS_FROM, MOUNTAINS_TO, base[1])];
        let ridges = times(mountains, [DETAIL_SCALE * detail[0], DETAIL_SCALE * detail[1]]);
        add([LAND + BASE_SCALE * base[0], LAND + BASE_SCALE * base[1]], ridges)
    }

    /// Fills the bounds grid's cells under the quadtree node `(x, y)` of `depth` (a node of
    /// depth d spans BOUNDS_CELLS >> d cells): a node all water or all land takes its own
    /// bounds; one that holds a shore is split, down to single cells.
    fn fill_bounds(&self, cells: &mut [[u16; 2]], (x, y, depth): (u32, u32, u32)) {
        let span = BOUNDS_CELLS >> depth;
        let size = 1.0 / (1u32 << depth) as f32;
        let (u, v) = ([x as f32 * size, (x + 1) as f32 * size], [y as f32 * size, (y + 1) as f32 * size]);
        let land = self.land_interval(u, v);
        let shore = land[0] < WATER && land[1] > WATER;
        if shore && span > 1 {
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                self.fill_bounds(cells, (2 * x + dx, 2 * y + dy, depth + 1));
            }
            return;
        }
        let q = |h: f32| (surface(h) * 65535.0).round() as u16;
        let bounds = [q(land[0]).saturating_sub(1), q(land[1]).saturating_add(1)];
        // All water: exactly the water's stored height, as the pages hold it.
        let bounds = if land[1] <= WATER { [q(WATER); 2] } else { bounds };
        for cy in y * span..(y + 1) * span {
            let row = (cy * BOUNDS_CELLS) as usize;
            cells[row + (x * span) as usize..row + ((x + 1) * span) as usize].fill(bounds);
        }
    }
}

impl ProceduralTerrain {
    /// The levels whose heights [`height_bounds`](PageSource::height_bounds) holds: those that
    /// keep every base octave whole, 0..=12 at the default size. The displaced vertex stage
    /// reads coarser ones only for patches wider than a 32nd of the texture (the terrain grid's
    /// are a 64th) at level 1 and no height detail.
    pub fn bounded_levels(&self) -> u32 {
        (0..self.layout.levels).take_while(|&l| (0..RIDGED_FROM).all(|o| self.weight(o, l) == 1.0)).count() as u32
    }
}

impl PageSource for ProceduralTerrain {
    fn layout(&self) -> &VtLayout {
        &self.layout
    }

    fn constants(&self) -> [Option<[u8; 4]>; 4] {
        [None; 4]
    }

    fn page(&self, page: PageId) -> Result<PageData> {
        let level = u32::from(page.level);
        let w = self.layout.level_size(level).0;
        let n = PAGE_STORED as usize;
        // Land and base with a one-texel apron, for the normals' central differences.
        let apron = n + 2;
        let mut cells: Cells = [None; 32];
        let land = self.layout.sample_with_apron(page, |u, v| self.land_in(u, v, level, &mut cells));
        // Height units per texel of this level that match the displaced surface's slopes.
        let relief = DISPLACE_RATIO * w as f32 / WORLD_SIZE;
        let mut out = PageMaps::with_capacity(n * n);
        for sy in 0..n {
            for sx in 0..n {
                let at = |dx: usize, dy: usize| surface(land[(sy + dy) * apron + sx + dx].0);
                let (raw, base) = land[(sy + 1) * apron + sx + 1];
                let (dx, dy) = ((at(2, 1) - at(0, 1)) * 0.5 * relief, (at(1, 2) - at(1, 0)) * 0.5 * relief);
                out.push(Texel { raw, base, slope: (dx, dy) });
            }
        }
        Ok(out.finish())
    }

    fn describe(&self) -> String {
        format!("procedural terrain ({}×{})", self.layout.width, self.layout.height)
    }

    fn height_bounds(&self) -> Option<HeightBounds> {
        let mut cells = vec![[0u16; 2]; (BOUNDS_CELLS * BOUNDS_CELLS) as usize];
        self.fill_bounds(&mut cells, (0, 0, 0));
        let per_cell = (self.layout.width / BOUNDS_CELLS).max(1);
        HeightBounds::from_cells((BOUNDS_CELLS, BOUNDS_CELLS), per_cell, cells)
    }
}

/// One texel's land: before the water, its base, and its height slopes (texel units).
struct Texel {
    raw: f32,
    base: f32,
    slope: (f32, f32),
}

/// A page's four maps as they are filled.
struct PageMaps {
    color: Vec<u8>,
    normal: Vec<u8>,
    specular: Vec<u8>,
    height: Vec<u8>,
}

impl PageMaps {
    fn with_capacity(texels: usize) -> Self {
        Self {
            color: Vec::with_capacity(texels * 4),
            normal: Vec::with_capacity(texels * 4),
            specular: Vec::with_capacity(texels * 4),
            height: Vec::with_capacity(texels * 2),
        }
    }

    fn push(&mut self, t: Texel) {
        let h = surface(t.raw);
        let water = t.raw <= WATER;
        // Rows run down the image while the bitangent points up it: +dy tilts to -y.
        let (dx, dy) = if water { (0.0, 0.0) } else { t.slope };
        let len = (dx * dx + dy * dy + 1.0).sqrt();
        let to8 = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
        self.normal.extend_from_slice(&[to8(-dx / len), to8(dy / len), to8(1.0 / len), 255]);
        let (rgb, specular) = colour(t.raw, t.base, 1.0 / len);
        let srgb = |c: f32| (c.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0).round() as u8;
        self.color.extend_from_slice(&[srgb(rgb[0]), srgb(rgb[1]), srgb(rgb[2]), 255]);
        let s = (specular * 255.0).round() as u8;
        self.specular.extend_from_slice(&[s, s, s, 255]);
        self.height.extend_from_slice(&((h * 65535.0).round() as u16).to_le_bytes());
    }

    fn finish(self) -> PageData {
        PageData { maps: [Some(self.color), Some(self.normal), Some(self.specular), Some(self.height)] }
    }
}

fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// Linear colour and specular intensity of land at `raw` height whose surface faces up by
/// `up` (the normal's z): water darkening with depth, a sandy shore, grass on gentle ground,
/// rock on steep ground and high up, snow on the gentle peaks.
fn colour(raw: f32, base: f32, up: f32) -> ([f32; 3], f32) {
    if raw <= WATER {
        let depth = ((WATER - raw) / 0.15).clamp(0.0, 1.0);
        return (mix([0.05, 0.16, 0.17], [0.01, 0.04, 0.09], depth), 0.9);
    }
    let above = raw - WATER;
    let sand = [0.46, 0.40, 0.28];
    let grass = mix([0.10, 0.20, 0.05], [0.06, 0.13, 0.04], smoothstep(-0.2, 0.3, base));
    let rock = [0.20, 0.18, 0.16];
    let snow = [0.80, 0.82, 0.85];
    let mut c = mix(sand, grass, smoothstep(0.0, 0.02, above));
    // Steep faces are bare: the normal's z falls from 1 (flat) towards 0.7 (45°).
    let steep = smoothstep(0.93, 0.8, up).max(smoothstep(0.3, 0.42, above));
    c = mix(c, rock, steep);
    let snowy = smoothstep(0.45, 0.52, above) * smoothstep(0.75, 0.9, up);
    c = mix(c, snow, snowy);
    (c, 0.05 + 0.25 * snowy + 0.05 * steep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounds_hold_every_height_and_the_lakes_are_flat() {
        let terrain = ProceduralTerrain::new(1 << 14, 1).unwrap();
        let bounds = terrain.height_bounds().unwrap();
        assert_eq!(terrain.bounded_levels(), 10);
        let (mut flat, mut total) = (0, 0);
        for i in 0..40 {
            for j in 0..40 {
                let lo = glam::Vec2::new(i as f32 / 40.0, j as f32 / 40.0);
                let hi = lo + glam::Vec2::splat(1.0 / 80.0);
                let [a, b] = bounds.range(lo, hi);
                total += 1;
                flat += usize::from(a == b);
                for level in [0, 3, 9] {
                    for k in 0..=8 {
                        let (u, v) =
                            (lo.x + (hi.x - lo.x) * k as f32 / 8.0, lo.y + (hi.y - lo.y) * (8 - k) as f32 / 8.0);
                        let h = terrain.height(f64::from(u), f64::from(v), level);
                        let stored = (h * 65535.0).round() / 65535.0;
                        assert!(stored >= a && stored <= b, "{h} outside {a}..{b} at ({u}, {v}) level {level}");
                    }
                }
            }
        }
        // Some of the terrain is under water, and the bounds find most of it flat.
        assert!(flat > total / 20 && flat < total / 2, "{flat} of {total} flat");
    }

    #[test]
    fn the_terrain_has_water_land_and_mountains() {
        let terrain = ProceduralTerrain::new(DEFAULT_SIZE, 1).unwrap();
        assert_eq!(terrain.bounded_levels(), 13);
        let heights: Vec<f32> =
            (0..4000).map(|i| terrain.height(f64::from(i % 64) / 64.0, f64::from(i / 64) / 63.0, 6)).collect();
        let share = |f: &dyn Fn(f32) -> bool| heights.iter().filter(|&&h| f(h)).count() as f32 / heights.len() as f32;
        let water = share(&|h| h == WATER);
        let high = share(&|h| h > WATER + 0.3);
        assert!((0.08..0.45).contains(&water), "water {water}");
        assert!(high > 0.03, "high ground {high}");
    }
}

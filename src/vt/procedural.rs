//! A material made page by page on demand: a fractal rock surface far larger than memory
//! (131072² texels by default, 1024 times a 4096² cache), so the virtual texture has something
//! to stream that no file or GPU texture could hold whole.
//!
//! Height is tiling gradient-noise fBm (`noise`), `BASE_CELLS` lattice cells across the
//! texture in its coarsest octave. A texel of
//! level l stands for 2^l level-0 texels, so it sums only the octaves whose cells span at least
//! two of its texels and fades the next one in: each level is a band-limited version of the one
//! below, which is what its mip should be. Normals come from the same function's central
//! differences one texel of that level apart; colour and specular follow height.

use anyhow::Result;

use super::layout::{PAGE_STORED, PageId, VtLayout, Wrap};
use super::noise::{Cells, GradientNoise};
use super::source::{PageData, PageSource};

pub const DEFAULT_SIZE: u32 = 1 << 17;
/// Lattice cells across the texture in the coarsest octave.
const BASE_CELLS: u32 = 8;
const GAIN: f32 = 0.5;

pub struct ProceduralRock {
    layout: VtLayout,
    noise: GradientNoise,
    octaves: u32,
}

impl ProceduralRock {
    pub fn new(size: u32, seed: u32) -> Result<Self> {
        let layout = VtLayout::new(size, size, Wrap::Repeat)?;
        // Down to cells of 2 level-0 texels.
        let octaves = (size / BASE_CELLS / 2).max(1).ilog2() + 1;
        Ok(Self { layout, noise: GradientNoise { seed, base_cells: BASE_CELLS }, octaves })
    }

    /// Height in 0..1 at `(u, v)`, band-limited for texels of `level`.
    pub fn height(&self, u: f64, v: f64, level: u32) -> f32 {
        self.height_in(u, v, level, &mut [None; 32])
    }

    /// [`height`](Self::height), reusing the octaves' cells of the previous nearby lookup.
    fn height_in(&self, u: f64, v: f64, level: u32, cells: &mut Cells) -> f32 {
        // Octave o's cells are size / (BASE_CELLS << o) level-0 texels wide; keep those at
        // least two texels of this level wide, and fade in the one that is one to two.
        let texel = 1u64 << level;
        let cell = |o: u32| u64::from(self.layout.width) / (u64::from(BASE_CELLS) << o);
        let (mut sum, mut amplitude, mut norm) = (0.0f32, 1.0f32, 0.0f32);
        for o in 0..self.octaves {
            let c = cell(o);
            let weight = if c >= 4 * texel {
                1.0
            } else if c >= 2 * texel {
                (c as f32 / texel as f32 - 2.0) / 2.0
            } else {
                0.0
            };
            norm += amplitude;
            if weight > 0.0 {
                // Ridged octaves above the first two give the rock its cracks.
                let n = self.noise.value(u, v, o, &mut cells[o as usize]);
                let n = if o >= 2 { 0.7 - n.abs() * 2.0 } else { n };
                sum += weight * amplitude * n;
            }
            amplitude *= GAIN;
        }
        // The ridged sum sits in about 0.38..0.82 of this scale: stretch it over 0..1.
        ((0.5 + 0.8 * sum / norm - 0.35) * 2.0).clamp(0.0, 1.0)
    }
}

impl PageSource for ProceduralRock {
    fn layout(&self) -> &VtLayout {
        &self.layout
    }

    fn constants(&self) -> [Option<[u8; 4]>; 4] {
        [None; 4]
    }

    fn page(&self, page: PageId) -> Result<PageData> {
        let level = u32::from(page.level);
        let (w, h) = self.layout.level_size(level);
        let n = PAGE_STORED as usize;
        // Heights with a one-texel apron, for the normals' central differences.
        let apron = n + 2;
        let mut cells: Cells = [None; 32];
        let heights = self.layout.sample_with_apron(page, |u, v| self.height_in(u, v, level, &mut cells));
        let mut color = Vec::with_capacity(n * n * 4);
        let mut normal = Vec::with_capacity(n * n * 4);
        let mut specular = Vec::with_capacity(n * n * 4);
        let mut height = Vec::with_capacity(n * n * 2);
        // Relief: height units per level-0 texel that make a steep but plausible rock.
        let relief = 40.0 / (1u32 << level) as f32;
        let mut tint_cell = None;
        for sy in 0..n {
            for sx in 0..n {
                let at = |dx: usize, dy: usize| heights[(sy + dy) * apron + sx + dx];
                let hc = at(1, 1);
                let (dx, dy) = ((at(2, 1) - at(0, 1)) * 0.5 * relief, (at(1, 2) - at(1, 0)) * 0.5 * relief);
                // Rows run down the image while the bitangent points up it: +dy tilts to -y.
                let len = (dx * dx + dy * dy + 1.0).sqrt();
                let (nx, ny, nz) = (-dx / len, dy / len, 1.0 / len);
                let to8 = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
                normal.extend_from_slice(&[to8(nx), to8(ny), to8(nz), 255]);
                // Dark wet crevices, grey-brown faces, pale ridges; the coarsest octave tints
                // whole regions warmer or cooler.
                let t = hc.clamp(0.0, 1.0);
                let shade = t * t * (3.0 - 2.0 * t);
                let (x, y) = self.layout.source_texel(page, sx as u32, sy as u32);
                let (u, v) = ((f64::from(x) + 0.5) / f64::from(w), (f64::from(y) + 0.5) / f64::from(h));
                let tint = self.noise.value(u, v, 0, &mut tint_cell);
                let warmth = 1.0 + 0.25 * tint;
                let base = [
                    (0.05 + 0.42 * shade) * warmth,
                    (0.045 + 0.37 * shade) * warmth,
                    (0.04 + 0.31 * shade) * (2.0 - warmth),
                ];
                let srgb = |c: f32| (c.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0).round() as u8;
                color.extend_from_slice(&[srgb(base[0]), srgb(base[1]), srgb(base[2]), 255]);
                let s = ((0.25 - t).max(0.0) * 400.0 + 16.0).min(255.0) as u8;
                specular.extend_from_slice(&[s, s, s, 255]);
                height.extend_from_slice(&((t * 65535.0).round() as u16).to_le_bytes());
            }
        }
        Ok(PageData { maps: [Some(color), Some(normal), Some(specular), Some(height)] })
    }

    fn describe(&self) -> String {
        format!("procedural rock ({}×{})", self.layout.width, self.layout.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vt::layout::{PAGE_BORDER, PAGE_PAYLOAD};

    #[test]
    fn the_surface_tiles_and_neighbouring_pages_agree_on_their_borders() {
        let rock = ProceduralRock::new(4096, 7).unwrap();
        // Repeats across the texture's edge.
        let (a, b) = (rock.height(0.0, 0.3, 0), rock.height(1.0, 0.3, 0));
        assert!((a - b).abs() < 1e-4, "{a} {b}");
        // Page (0,0)'s right border is page (1,0)'s payload start.
        let left = rock.page(PageId { level: 0, x: 0, y: 0 }).unwrap();
        let right = rock.page(PageId { level: 0, x: 1, y: 0 }).unwrap();
        let n = PAGE_STORED as usize;
        for m in 0..4 {
            let bpt = if m == 3 { 2 } else { 4 };
            let (l, r) = (left.maps[m].as_ref().unwrap(), right.maps[m].as_ref().unwrap());
            for y in 0..n {
                for k in 0..2 * PAGE_BORDER as usize {
                    let lx = PAGE_PAYLOAD as usize + k;
                    let rx = k;
                    assert_eq!(
                        &l[(y * n + lx) * bpt..(y * n + lx + 1) * bpt],
                        &r[(y * n + rx) * bpt..(y * n + rx + 1) * bpt],
                        "map {m} row {y} border texel {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn every_level_keeps_detail_of_its_own_scale() {
        let rock = ProceduralRock::new(DEFAULT_SIZE, 1).unwrap();
        assert_eq!(rock.layout().levels, 18);
        let roughness = |level: u32| {
            let step = f64::from(1u32 << level) / f64::from(DEFAULT_SIZE);
            (0..200)
                .map(|i| {
                    let u = 0.123 + f64::from(i) * step;
                    (rock.height(u + step, 0.4, level) - rock.height(u, 0.4, level)).abs()
                })
                .sum::<f32>()
        };
        // Per texel of its own level, a coarse level varies more (it covers more surface) but
        // each level keeps detail: neither flat nor noise.
        let (fine, coarse) = (roughness(0), roughness(8));
        assert!(fine > 0.0 && coarse > fine, "{fine} {coarse}");
    }
}

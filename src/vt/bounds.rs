//! A height map's min/max pyramid: "how far apart can heights be over this uv rectangle", in
//! a few cell reads. Adaptive tessellation's flatness rule (`tess::flatness`) asks it; a
//! material's page source offers it (`PageSource::height_bounds`), from decoded heights or,
//! for a generated material, from what its generator knows.

use glam::Vec2;

use crate::texture::{MapKind, TextureData};

/// Map texels added round every rectangle: the displaced vertex stage filters heights
/// bilinearly from a mip a few times finer than a segment, so it reads a little past the
/// points it displaces.
const MARGIN_TEXELS: f64 = 2.0;
/// A query reads at most this many cells across (plus one where it wraps).
const QUERY_CELLS: u32 = 4;

/// One level of the pyramid: each cell the (min, max) of the level-0 texels it covers.
struct BoundsLevel {
    width: u32,
    height: u32,
    cells: Vec<[u16; 2]>,
}

/// A height map's min/max pyramid, level 0 the texels themselves. Level k's cell (x, y)
/// covers texels x·2^k .. (x+1)·2^k (clipped at the map's edge), so every level bounds
/// whatever any mip or filter of the map reads inside it. The map repeats, as the samplers do.
pub struct HeightBounds {
    levels: Vec<BoundsLevel>,
    /// Map texels across one level-0 cell (1 for a decoded map).
    texels_per_cell: u32,
}

impl HeightBounds {
    /// The pyramid of a height map (`None` for any other kind of map).
    pub fn new(map: &TextureData) -> Option<Self> {
        if map.kind != MapKind::Height || map.width == 0 || map.height == 0 {
            return None;
        }
        let cells = map.mips[0].chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]])).map(|h| [h, h]).collect();
        Self::from_cells((map.width, map.height), 1, cells)
    }

    /// A pyramid over a grid of cells, each the (min, max) of the heights inside it, for a
    /// map whose level 0 is not at hand (a generated one): `cells` row by row, `width`×`height`
    /// of them spanning the texture, each `texels_per_cell` map texels across.
    pub fn from_cells((width, height): (u32, u32), texels_per_cell: u32, cells: Vec<[u16; 2]>) -> Option<Self> {
        if width == 0 || height == 0 || texels_per_cell == 0 || cells.len() != (width as usize) * (height as usize) {
            return None;
        }
        let mut levels = vec![BoundsLevel { width, height, cells }];
        while let Some(below) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            levels.push(below.coarser());
        }
        Some(Self { levels, texels_per_cell })
    }

    /// (min, max) height in 0..1 over the uv rectangle `lo`..`hi`, grown by the margin the
    /// vertex stage's filtering needs.
    pub fn range(&self, lo: Vec2, hi: Vec2) -> [f32; 2] {
        let base = &self.levels[0];
        let per_cell = f64::from(self.texels_per_cell);
        // The cells holding the map texels a bilinear filter reads over a..b, and the margin.
        let texels = |a: f32, b: f32, size: u32| {
            let s = f64::from(size) * per_cell;
            let first = ((f64::from(a) * s - 0.5 - MARGIN_TEXELS).floor() / per_cell).floor();
            let last = (((f64::from(b) * s - 0.5 + MARGIN_TEXELS).floor() + 1.0) / per_cell).floor();
            // Far outside the map, or spanning all of it: the whole axis.
            if !(first.is_finite() && last.is_finite()) || last - first + 1.0 >= f64::from(size) || first.abs() > 1e12 {
                return (0i64, i64::from(size) - 1);
            }
            (first as i64, last as i64)
        };
        let (x0, x1) = texels(lo.x, hi.x, base.width);
        let (y0, y1) = texels(lo.y, hi.y, base.height);
        let span = (x1 - x0 + 1).max(y1 - y0 + 1) as u64;
        let mut k = 0;
        while k + 1 < self.levels.len() && span > u64::from(QUERY_CELLS) << k {
            k += 1;
        }
        let level = &self.levels[k];
        let (mut lo_h, mut hi_h) = (u16::MAX, 0u16);
        for (ax, bx) in wrapped(x0, x1, base.width) {
            for (ay, by) in wrapped(y0, y1, base.height) {
                for cy in ay >> k..=(by >> k).min(level.height - 1) {
                    for cx in ax >> k..=(bx >> k).min(level.width - 1) {
                        let [a, b] = level.cells[(cy * level.width + cx) as usize];
                        lo_h = lo_h.min(a);
                        hi_h = hi_h.max(b);
                    }
                }
            }
        }
        [f32::from(lo_h) / 65535.0, f32::from(hi_h) / 65535.0]
    }
}

impl BoundsLevel {
    fn coarser(&self) -> Self {
        let (width, height) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut cells = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let mut c = [u16::MAX, 0];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (sx, sy) = (2 * x + dx, 2 * y + dy);
                    if sx < self.width && sy < self.height {
                        let [a, b] = self.cells[(sy * self.width + sx) as usize];
                        c = [c[0].min(a), c[1].max(b)];
                    }
                }
                cells.push(c);
            }
        }
        Self { width, height, cells }
    }
}

/// The inclusive texel interval `a..=b` of a repeating axis of `size` texels, as one or two
/// intervals inside 0..size.
fn wrapped(a: i64, b: i64, size: u32) -> Vec<(u32, u32)> {
    let size = i64::from(size);
    if b - a + 1 >= size {
        return vec![(0, (size - 1) as u32)];
    }
    let start = a.rem_euclid(size);
    let end = start + (b - a);
    if end < size {
        vec![(start as u32, end as u32)]
    } else {
        vec![(start as u32, (size - 1) as u32), (0, (end - size) as u32)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random height map of `w`×`h` with a flat square of `flat` at (8..24, 8..24).
    fn map(w: u32, h: u32, seed: u32) -> TextureData {
        let mut s = seed.wrapping_mul(2_654_435_761).max(1);
        let mut texels = Vec::with_capacity((w * h * 2) as usize);
        for y in 0..h {
            for x in 0..w {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                let v = if (8..24).contains(&x) && (8..24).contains(&y) { 30000 } else { (s >> 16) as u16 };
                texels.extend_from_slice(&v.to_le_bytes());
            }
        }
        TextureData::with_mips(MapKind::Height, w, h, texels)
    }

    /// The (min, max) over the texels the rectangle (with its margin) touches, by brute force.
    fn brute(m: &TextureData, lo: Vec2, hi: Vec2) -> [f32; 2] {
        let texels = |a: f32, b: f32, s: u32| {
            let first = (f64::from(a) * f64::from(s) - 0.5 - MARGIN_TEXELS).floor() as i64;
            let last = (f64::from(b) * f64::from(s) - 0.5 + MARGIN_TEXELS).floor() as i64 + 1;
            (first, last)
        };
        let ((x0, x1), (y0, y1)) = (texels(lo.x, hi.x, m.width), texels(lo.y, hi.y, m.height));
        let (mut a, mut b) = (1.0f32, 0.0f32);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let h = m.height_at(x.rem_euclid(i64::from(m.width)) as u32, y.rem_euclid(i64::from(m.height)) as u32);
                a = a.min(h);
                b = b.max(h);
            }
        }
        [a, b]
    }

    #[test]
    fn a_range_holds_every_texel_the_rectangle_reads() {
        for (w, h) in [(64, 64), (37, 50), (1, 9)] {
            let m = map(w, h, w * h);
            let bounds = HeightBounds::new(&m).unwrap();
            let mut s = 12345u32;
            let mut next = || {
                s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
                (s >> 8) as f32 / (1u32 << 24) as f32 * 3.0 - 1.0
            };
            for _ in 0..500 {
                let (a, b) = (Vec2::new(next(), next()), Vec2::new(next(), next()) * 0.1);
                let (lo, hi) = (a, a + b.abs());
                let got = bounds.range(lo, hi);
                let want = brute(&m, lo, hi);
                assert!(got[0] <= want[0] && got[1] >= want[1], "{w}×{h} {lo} {hi}: {got:?} does not hold {want:?}");
            }
        }
    }

    #[test]
    fn a_flat_region_reads_flat_and_its_surroundings_do_not() {
        let m = map(64, 64, 3);
        let bounds = HeightBounds::new(&m).unwrap();
        let texel = 1.0 / 64.0;
        let inside = bounds.range(Vec2::splat(12.0 * texel), Vec2::splat(20.0 * texel));
        assert_eq!(inside, [30000.0 / 65535.0; 2]);
        let across = bounds.range(Vec2::splat(20.0 * texel), Vec2::splat(30.0 * texel));
        assert!(across[1] - across[0] > 0.5, "{across:?}");
    }
}

//! How a virtual texture is cut into pages: one layout shared by every map of a material, so
//! that one page id names the same texels of the colour, normal, specular and height maps.
//!
//! A page holds `PAGE_PAYLOAD`² texels of one mip plus a border of `PAGE_BORDER` texels taken
//! from its neighbours (wrapped or clamped at the texture's edges), so bilinear, trilinear and
//! up to 8× anisotropic filtering inside a page never need a texel of another page.
//! The pyramid runs down to 1×1 as a texture's mips do; levels smaller than a page (the mip
//! tail) are one page each, the texels past their size wrapped or clamped like any border.

use anyhow::{Result, bail};

pub const PAGE_PAYLOAD: u32 = 128;
pub const PAGE_BORDER: u32 = 4;
/// Texels per side of a stored page, border included.
pub const PAGE_STORED: u32 = PAGE_PAYLOAD + 2 * PAGE_BORDER;
/// The largest virtual texture side: its finest level is 8192 pages wide (the feedback's 13
/// bits a coordinate), and its 21 levels fit the shader's page-table array.
pub const MAX_VIRTUAL_SIZE: u32 = 1 << 20;

/// What lies beyond the texture's edges, for the borders of the edge pages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    Clamp,
}

impl Wrap {
    pub fn apply(self, x: i64, size: u32) -> u32 {
        let n = i64::from(size);
        match self {
            Wrap::Repeat => x.rem_euclid(n) as u32,
            Wrap::Clamp => x.clamp(0, n - 1) as u32,
        }
    }
}

/// A page: mip `level`, column `x`, row `y` of that level's page grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PageId {
    pub level: u8,
    pub x: u32,
    pub y: u32,
}

impl PageId {
    pub fn parent(self) -> Option<PageId> {
        Some(PageId { level: self.level.checked_add(1)?, x: self.x / 2, y: self.y / 2 })
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VtLayout {
    pub width: u32,
    pub height: u32,
    pub levels: u32,
    pub wrap: Wrap,
}

impl VtLayout {
    pub fn new(width: u32, height: u32, wrap: Wrap) -> Result<Self> {
        if width == 0 || height == 0 {
            bail!("a virtual texture needs a non-zero size, not {width}×{height}");
        }
        if width > MAX_VIRTUAL_SIZE || height > MAX_VIRTUAL_SIZE {
            bail!("{width}×{height} is larger than the largest virtual texture, {MAX_VIRTUAL_SIZE} texels a side");
        }
        let levels = 32 - width.max(height).leading_zeros();
        Ok(Self { width, height, levels, wrap })
    }

    pub fn level_size(&self, level: u32) -> (u32, u32) {
        ((self.width >> level).max(1), (self.height >> level).max(1))
    }

    /// Pages across and down at `level`.
    pub fn level_pages(&self, level: u32) -> (u32, u32) {
        let (w, h) = self.level_size(level);
        (w.div_ceil(PAGE_PAYLOAD), h.div_ceil(PAGE_PAYLOAD))
    }

    /// Where each level's page table lies in one 2D table: level 0 at the origin, the others
    /// in a row below it. Returns the origins and the table's size, in entries.
    pub fn table_layout(&self) -> (Vec<(u32, u32)>, (u32, u32)) {
        let (w0, h0) = self.level_pages(0);
        let mut origins = vec![(0, 0)];
        let (mut x, mut below) = (0, 0);
        for l in 1..self.levels {
            let (w, h) = self.level_pages(l);
            origins.push((x, h0));
            x += w;
            below = below.max(h);
        }
        (origins, (w0.max(x), h0 + below))
    }

    /// Pages of all levels.
    pub fn page_count(&self) -> u64 {
        (0..self.levels).map(|l| self.level_pages(l)).map(|(x, y)| u64::from(x) * u64::from(y)).sum()
    }

    /// A page's place in the file index and the CPU page table: levels finest first, rows
    /// top to bottom.
    pub fn page_index(&self, page: PageId) -> u64 {
        let level = u32::from(page.level);
        let before: u64 = (0..level).map(|l| self.level_pages(l)).map(|(x, y)| u64::from(x) * u64::from(y)).sum();
        before + u64::from(page.y) * u64::from(self.level_pages(level).0) + u64::from(page.x)
    }

    pub fn contains(&self, page: PageId) -> bool {
        let level = u32::from(page.level);
        if level >= self.levels {
            return false;
        }
        let (px, py) = self.level_pages(level);
        page.x < px && page.y < py
    }

    pub fn pages(&self) -> impl Iterator<Item = PageId> + '_ {
        (0..self.levels).flat_map(move |l| {
            let (px, py) = self.level_pages(l);
            (0..py).flat_map(move |y| (0..px).map(move |x| PageId { level: l as u8, x, y }))
        })
    }

    /// The level-`level` texel shown at stored position (`sx`, `sy`) of page (`px`, `py`):
    /// the border reaches into the neighbours, and past the edges it wraps or clamps.
    pub fn source_texel(&self, page: PageId, sx: u32, sy: u32) -> (u32, u32) {
        let (w, h) = self.level_size(u32::from(page.level));
        let x = i64::from(page.x) * i64::from(PAGE_PAYLOAD) + i64::from(sx) - i64::from(PAGE_BORDER);
        let y = i64::from(page.y) * i64::from(PAGE_PAYLOAD) + i64::from(sy) - i64::from(PAGE_BORDER);
        (self.wrap.apply(x, w), self.wrap.apply(y, h))
    }

    /// `f(u, v)` at the centre of every texel of `page` and of a one-texel apron round it,
    /// row by row, (`PAGE_STORED` + 2)² values: what a generator's central differences need.
    /// The apron wraps as the layout does.
    pub fn sample_with_apron<T>(&self, page: PageId, mut f: impl FnMut(f64, f64) -> T) -> Vec<T> {
        let (w, h) = self.level_size(u32::from(page.level));
        let apron = PAGE_STORED + 2;
        let mut out = Vec::with_capacity((apron * apron) as usize);
        for ay in 0..apron {
            for ax in 0..apron {
                let (x, y) = self.source_texel(page, ax, ay);
                // The apron's texel -1 is the stored texel 0's left neighbour: shift by one,
                // wrapping as the layout does.
                let x = (i64::from(x) - 1).rem_euclid(i64::from(w));
                let y = (i64::from(y) - 1).rem_euclid(i64::from(h));
                out.push(f((x as f64 + 0.5) / f64::from(w), (y as f64 + 0.5) / f64::from(h)));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pyramid_runs_to_one_texel_with_a_page_per_tail_level() {
        let l = VtLayout::new(1024, 1024, Wrap::Repeat).unwrap();
        assert_eq!(l.levels, 11);
        assert_eq!(l.level_pages(0), (8, 8));
        assert_eq!(l.level_pages(3), (1, 1));
        assert_eq!(l.level_size(10), (1, 1));
        assert_eq!(l.page_count(), 64 + 16 + 4 + 8);
        let l = VtLayout::new(65536, 65536, Wrap::Repeat).unwrap();
        assert_eq!(l.levels, 17);
        assert_eq!(l.level_pages(0), (512, 512));
        let odd = VtLayout::new(300, 129, Wrap::Clamp).unwrap();
        assert_eq!(odd.level_pages(0), (3, 2));
        assert_eq!(odd.levels, 9);
        assert_eq!(odd.level_pages(2), (1, 1));
        assert_eq!(VtLayout::new(128, 1, Wrap::Clamp).unwrap().levels, 8);
    }

    #[test]
    fn page_indices_are_dense_and_unique() {
        let l = VtLayout::new(1000, 600, Wrap::Repeat).unwrap();
        let indices: Vec<u64> = l.pages().map(|p| l.page_index(p)).collect();
        assert_eq!(indices, (0..l.page_count()).collect::<Vec<_>>());
        assert!(l.pages().all(|p| l.contains(p)));
        assert!(!l.contains(PageId { level: 0, x: 8, y: 0 }));
        assert!(!l.contains(PageId { level: l.levels as u8, x: 0, y: 0 }));
    }

    #[test]
    fn borders_reach_into_neighbours_and_wrap_or_clamp_at_the_edges() {
        let l = VtLayout::new(256, 256, Wrap::Repeat).unwrap();
        let p = PageId { level: 0, x: 0, y: 0 };
        assert_eq!(l.source_texel(p, PAGE_BORDER, PAGE_BORDER), (0, 0));
        assert_eq!(l.source_texel(p, 0, 0), (252, 252));
        assert_eq!(l.source_texel(p, PAGE_STORED - 1, PAGE_BORDER), (131, 0));
        let c = VtLayout::new(256, 256, Wrap::Clamp).unwrap();
        assert_eq!(c.source_texel(p, 0, 0), (0, 0));
        let last = PageId { level: 0, x: 1, y: 1 };
        assert_eq!(c.source_texel(last, PAGE_STORED - 1, PAGE_STORED - 1), (255, 255));
        assert_eq!(l.source_texel(last, PAGE_STORED - 1, PAGE_STORED - 1), (3, 3));
    }

    #[test]
    fn sizes_out_of_range_are_refused() {
        assert!(VtLayout::new(0, 5, Wrap::Repeat).is_err());
        assert!(VtLayout::new(MAX_VIRTUAL_SIZE + 1, 5, Wrap::Repeat).is_err());
        assert!(VtLayout::new(MAX_VIRTUAL_SIZE, MAX_VIRTUAL_SIZE, Wrap::Repeat).is_ok());
    }
}

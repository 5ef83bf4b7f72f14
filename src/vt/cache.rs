//! Which pages live in which slots of the physical cache, and the page table that leads every
//! virtual page to the nearest resident page at or above it: the CPU half of the virtual
//! texture, and the only writer of the GPU page table (through [`Residency::take_dirty`]).
//!
//! Invariants, each held by a unit test:
//! - every table entry names a resident page that is the entry's own page or its nearest
//!   resident ancestor, so a lookup never lands on a slot holding something else;
//! - the pinned pages (the coarsest levels) are resident from the start and never evicted, so
//!   every lookup resolves;
//! - eviction takes the least recently used slot, never a pinned page and never a page used in
//!   the last `protect_frames` frames.

use std::collections::HashMap;

use anyhow::{Result, bail};

use super::layout::{PageId, VtLayout};

/// What a lookup of a virtual page finds: the slot, and the level of the page in it (the
/// shader then addresses that level's texels inside the slot).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    pub slot: u32,
    pub level: u8,
}

#[derive(Clone, Copy, Debug)]
struct Slot {
    page: Option<PageId>,
    last_used: u64,
    pinned: bool,
}

/// A rectangle of one level of the page table that changed: pages `x0..x1` × `y0..y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DirtyRect {
    pub level: u8,
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

pub struct Residency {
    layout: VtLayout,
    slots: Vec<Slot>,
    resident: HashMap<PageId, u32>,
    /// Per level, row-major over that level's page grid.
    table: Vec<Vec<Entry>>,
    /// Levels from this one up are pinned.
    pub pinned_from: u32,
    pub protect_frames: u64,
    /// [`super::policy::VtFault::StaleEvictions`]: eviction leaves the table as it was.
    pub stale_evictions: bool,
    dirty: Vec<DirtyRect>,
}

/// The page table drawn for people: RGBA8, row-major.
pub struct TableImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A colour per level, the same as the mip debug view's (`vt_debug_color` in
/// shaders/material_vt.wgsl), so the two pictures can be read together.
const LEVEL_COLORS: [[u8; 3]; 8] = [
    [230, 26, 26],
    [242, 140, 26],
    [230, 230, 26],
    [51, 204, 51],
    [26, 204, 204],
    [51, 77, 242],
    [153, 51, 230],
    [230, 230, 230],
];

/// Why a page could not be placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsertError {
    AlreadyResident,
    /// Every slot is pinned or was used in the last `protect_frames` frames.
    CacheFull,
}

impl Residency {
    /// An empty cache of `capacity` slots with the coarsest levels that fit in a quarter of it
    /// pinned (at least the top level). Returns it with the pinned pages, which the caller must
    /// load and [`insert`](Self::insert) before the first lookup.
    pub fn new(layout: VtLayout, capacity: u32, protect_frames: u64) -> Result<(Self, Vec<PageId>)> {
        let pages_of = |l: u32| {
            let (x, y) = layout.level_pages(l);
            u64::from(x) * u64::from(y)
        };
        let top = layout.levels - 1;
        let mut pinned_from = top;
        let mut pinned = pages_of(top);
        if pinned + 1 > u64::from(capacity) {
            bail!(
                "a cache of {capacity} slots cannot hold the {pinned} pinned pages of the coarsest level and one more page"
            );
        }
        while pinned_from > 0 && (pinned + pages_of(pinned_from - 1)) * 4 <= u64::from(capacity) {
            pinned_from -= 1;
            pinned += pages_of(pinned_from);
        }
        let table =
            (0..layout.levels).map(|l| vec![Entry { slot: u32::MAX, level: u8::MAX }; pages_of(l) as usize]).collect();
        let pages: Vec<PageId> = layout.pages().filter(|p| u32::from(p.level) >= pinned_from).collect();
        let slots = vec![Slot { page: None, last_used: 0, pinned: false }; capacity as usize];
        let r = Self {
            layout,
            slots,
            resident: HashMap::new(),
            table,
            pinned_from,
            protect_frames,
            stale_evictions: false,
            dirty: Vec::new(),
        };
        // Coarse first, so that each pinned page's ancestors are in before it.
        let mut pages = pages;
        pages.sort_by_key(|p| std::cmp::Reverse(p.level));
        Ok((r, pages))
    }

    pub fn layout(&self) -> &VtLayout {
        &self.layout
    }

    pub fn capacity(&self) -> u32 {
        self.slots.len() as u32
    }

    pub fn resident_count(&self) -> usize {
        self.resident.len()
    }

    pub fn is_resident(&self, page: PageId) -> bool {
        self.resident.contains_key(&page)
    }

    pub fn slot_of(&self, page: PageId) -> Option<u32> {
        self.resident.get(&page).copied()
    }

    pub fn entry(&self, page: PageId) -> Entry {
        let (px, _) = self.layout.level_pages(u32::from(page.level));
        self.table[page.level as usize][(page.y * px + page.x) as usize]
    }

    /// The table of one level, row-major, packed for the GPU.
    /// One level's entries, row-major over its page grid.
    pub fn level_entries(&self, level: u32) -> &[Entry] {
        &self.table[level as usize]
    }

    /// The page table as [`VtLayout::table_layout`] lays it out, one pixel per entry, or per
    /// square of entries when the table is wider than `max_width`. A pixel takes the colour of
    /// the level its entry leads to: bright where the page itself is resident, dark where it
    /// falls back to an ancestor. A square shows its most resident entry (its own page before a
    /// fallback, then the finer), so a few fine pages stay visible in a large table.
    pub fn table_image(&self, max_width: u32) -> TableImage {
        let (origins, (tw, th)) = self.layout.table_layout();
        let f = tw.div_ceil(max_width.max(1)).max(1);
        let (w, h) = (tw.div_ceil(f), th.div_ceil(f));
        // Per pixel: 0 for no entry, else 1 + (own page resident) * 64 + (31 - level held).
        let mut best = vec![0u8; (w * h) as usize];
        for (level, entries) in self.table.iter().enumerate() {
            let (pw, _) = self.layout.level_pages(level as u32);
            let (ox, oy) = origins[level];
            for (i, e) in entries.iter().enumerate() {
                let (x, y) = (ox + i as u32 % pw, oy + i as u32 / pw);
                let rank = 1 + u8::from(usize::from(e.level) == level) * 64 + (31 - e.level.min(31));
                let b = &mut best[((y / f) * w + x / f) as usize];
                *b = (*b).max(rank);
            }
        }
        let rgba = best
            .iter()
            .flat_map(|&r| {
                if r == 0 {
                    return [0, 0, 0, 0];
                }
                let own = r > 64;
                let level = 31 - (r - 1 - if own { 64 } else { 0 });
                let c = LEVEL_COLORS[usize::from(level) % LEVEL_COLORS.len()];
                let scale = |v: u8| if own { v } else { v / 4 };
                [scale(c[0]), scale(c[1]), scale(c[2]), 255]
            })
            .collect();
        TableImage { width: w, height: h, rgba }
    }

    /// Marks a resident page as used in `frame` (from the feedback), so LRU keeps it.
    pub fn touch(&mut self, page: PageId, frame: u64) {
        if let Some(&s) = self.resident.get(&page) {
            self.slots[s as usize].last_used = frame;
        }
    }

    /// Whether a slot is free or evictable now, without changing anything.
    pub fn has_room(&self, frame: u64) -> bool {
        self.victim(frame).is_some()
    }

    fn victim(&self, frame: u64) -> Option<u32> {
        let mut best: Option<(u64, u32)> = None;
        for (i, s) in self.slots.iter().enumerate() {
            if s.page.is_none() {
                return Some(i as u32);
            }
            if s.pinned || s.last_used + self.protect_frames > frame {
                continue;
            }
            if best.is_none_or(|(used, _)| s.last_used < used) {
                best = Some((s.last_used, i as u32));
            }
        }
        best.map(|(_, i)| i)
    }

    /// Places `page` in a free slot or the least recently used evictable one, and points the
    /// table at it. Returns the slot and the page it evicted.
    pub fn insert(&mut self, page: PageId, frame: u64) -> Result<(u32, Option<PageId>), InsertError> {
        if self.resident.contains_key(&page) {
            return Err(InsertError::AlreadyResident);
        }
        let slot = self.victim(frame).ok_or(InsertError::CacheFull)?;
        let evicted = self.slots[slot as usize].page;
        if let Some(old) = evicted {
            self.evict(old);
        }
        let pinned = u32::from(page.level) >= self.pinned_from;
        self.slots[slot as usize] = Slot { page: Some(page), last_used: frame, pinned };
        self.resident.insert(page, slot);
        let entry = Entry { slot, level: page.level };
        // Every entry under this page that fell back to something coarser now lands here.
        self.repoint(page, |e| e.level > page.level, entry);
        Ok((slot, evicted))
    }

    fn evict(&mut self, page: PageId) {
        let slot = self.resident.remove(&page).expect("evicting a resident page");
        self.slots[slot as usize].page = None;
        let fallback = match page.parent().filter(|p| self.layout.contains(*p)) {
            Some(parent) => self.entry(parent),
            None => Entry { slot: u32::MAX, level: u8::MAX },
        };
        let gone = Entry { slot, level: page.level };
        if !self.stale_evictions {
            self.repoint(page, |e| e == gone, fallback);
        }
    }

    /// Sets every entry at and below `page` for which `which` holds to `to`, and records the
    /// rectangles it touched.
    fn repoint(&mut self, page: PageId, which: impl Fn(Entry) -> bool, to: Entry) {
        for level in 0..=u32::from(page.level) {
            let shift = u32::from(page.level) - level;
            let (px, py) = self.layout.level_pages(level);
            let (x0, y0) = ((page.x << shift).min(px), (page.y << shift).min(py));
            let (x1, y1) = (((page.x + 1) << shift).min(px), ((page.y + 1) << shift).min(py));
            let row = &mut self.table[level as usize];
            for y in y0..y1 {
                for e in &mut row[(y * px + x0) as usize..(y * px + x1) as usize] {
                    if which(*e) {
                        *e = to;
                    }
                }
            }
            if x1 > x0 && y1 > y0 {
                self.dirty.push(DirtyRect { level: level as u8, x0, y0, x1, y1 });
            }
        }
    }

    /// The table rectangles changed since the last call, for the GPU upload.
    pub fn take_dirty(&mut self) -> Vec<DirtyRect> {
        std::mem::take(&mut self.dirty)
    }
}

/// The order in which missing pages are fetched: each page once, coarse levels first (a coarse
/// page improves every finer lookup under it), then the pages most pixels asked for.
pub fn plan_requests(wanted: &HashMap<PageId, u32>, residency: &Residency, budget: usize) -> Vec<PageId> {
    let mut missing: Vec<(PageId, u32)> =
        wanted.iter().filter(|(p, _)| !residency.is_resident(**p)).map(|(p, n)| (*p, *n)).collect();
    missing.sort_by(|a, b| b.0.level.cmp(&a.0.level).then(b.1.cmp(&a.1)).then(a.0.cmp(&b.0)));
    missing.into_iter().take(budget).map(|(p, _)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vt::layout::Wrap;

    fn setup(capacity: u32) -> Residency {
        let layout = VtLayout::new(2048, 1024, Wrap::Repeat).unwrap();
        let (mut r, pinned) = Residency::new(layout, capacity, 2).unwrap();
        for p in pinned {
            r.insert(p, 0).unwrap();
        }
        r
    }

    /// The first invariant: every entry names its nearest resident ancestor-or-self.
    fn check_table(r: &Residency) {
        for p in r.layout().pages() {
            let mut expect = Some(p);
            while let Some(q) = expect {
                if r.is_resident(q) {
                    break;
                }
                expect = q.parent().filter(|a| r.layout().contains(*a));
            }
            let q = expect.expect("the pinned top level is resident");
            assert_eq!(r.entry(p), Entry { slot: r.slot_of(q).unwrap(), level: q.level }, "{p:?}");
        }
    }

    #[test]
    fn the_table_image_shows_resident_pages_bright_and_fallbacks_dark() {
        let mut r = setup(64);
        let at = |img: &TableImage, x: u32, y: u32| {
            let i = 4 * (y * img.width + x) as usize;
            [img.rgba[i], img.rgba[i + 1], img.rgba[i + 2], img.rgba[i + 3]]
        };
        let img = r.table_image(1024);
        // 2048×1024: level 0 is 16×8 pages, levels 1.. lie in a row below it, wider than 16.
        let (tw, th) = r.layout().table_layout().1;
        assert_eq!((img.width, img.height), (tw, th));
        assert!(tw > 16);
        let top = r.layout().levels - 1;
        let (tx, ty) = r.layout().table_layout().0[top as usize];
        let c = LEVEL_COLORS[top as usize % 8];
        assert_eq!(at(&img, tx, ty), [c[0], c[1], c[2], 255], "the pinned top level is resident");
        let fallback = at(&img, 0, 0);
        let held = r.entry(PageId { level: 0, x: 0, y: 0 }).level as usize;
        assert!(held > 0);
        let c = LEVEL_COLORS[held % 8];
        assert_eq!(fallback, [c[0] / 4, c[1] / 4, c[2] / 4, 255], "level 0 falls back to level {held}");
        assert_eq!(at(&img, tw - 1, 0)[3], 0, "no entry right of level 0");

        r.insert(PageId { level: 0, x: 0, y: 0 }, 1).unwrap();
        let img = r.table_image(1024);
        let c = LEVEL_COLORS[0];
        assert_eq!(at(&img, 0, 0), [c[0], c[1], c[2], 255]);
        // Halved, a square of four entries shows the resident one.
        let half = r.table_image(tw / 2);
        assert_eq!((half.width, half.height), (tw / 2, th / 2));
        assert_eq!(at(&half, 0, 0), [c[0], c[1], c[2], 255]);
    }

    #[test]
    fn fallback_entries_always_point_at_the_nearest_resident_ancestor() {
        let mut r = setup(24);
        check_table(&r);
        let mut frame = 1;
        // A pseudo-random walk of inserts that fills and churns the cache.
        let pages: Vec<PageId> = r.layout().pages().filter(|p| u32::from(p.level) < r.pinned_from).collect();
        let mut state = 12345u32;
        for _ in 0..400 {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let p = pages[(state >> 8) as usize % pages.len()];
            frame += 1;
            match r.insert(p, frame) {
                Ok(_) | Err(InsertError::AlreadyResident) => r.touch(p, frame),
                Err(InsertError::CacheFull) => {}
            }
            check_table(&r);
        }
        assert!(r.resident_count() <= r.capacity() as usize);
    }

    #[test]
    fn eviction_never_takes_a_pinned_page_or_one_in_use_and_follows_lru() {
        let mut r = setup(8);
        let pinned = r.resident_count();
        let free = r.capacity() as usize - pinned;
        let level0: Vec<PageId> = r.layout().pages().filter(|p| p.level == 0).take(free + 1).collect();
        for &p in &level0[..free] {
            r.insert(p, 10).unwrap();
        }
        // All used within the protection window: nothing may go.
        assert_eq!(r.insert(level0[free], 11), Err(InsertError::CacheFull));
        // Later, the least recently used goes first: touching the first inserted moves it to
        // the back of the queue.
        r.touch(level0[0], 20);
        let (_, evicted) = r.insert(level0[free], 30).unwrap();
        assert_eq!(evicted, Some(level0[1]));
        assert_eq!(r.resident_count(), pinned + free);
        for p in r.layout().pages().filter(|p| u32::from(p.level) >= r.pinned_from) {
            assert!(r.is_resident(p), "pinned {p:?} evicted");
        }
        check_table(&r);
    }

    #[test]
    fn a_cache_too_small_for_the_pinned_level_is_refused() {
        let layout = VtLayout::new(1 << 20, 1 << 20, Wrap::Repeat).unwrap();
        assert!(Residency::new(layout.clone(), 1, 2).is_err());
        let (r, pinned) = Residency::new(layout, 64, 2).unwrap();
        // The 8 one-page tail levels and the 4 pages of level 12: within a quarter of the cache.
        assert_eq!(pinned.len(), 12);
        assert_eq!(r.pinned_from, 12);
    }

    #[test]
    fn requests_come_once_each_coarse_first_then_by_pixel_count() {
        let r = setup(16);
        let p = |level, x, y| PageId { level, x, y };
        let wanted =
            HashMap::from([(p(0, 3, 1), 500), (p(1, 0, 0), 20), (p(0, 4, 1), 900), (p(8, 0, 0), 1), (p(2, 1, 0), 5)]);
        let plan = plan_requests(&wanted, &r, 10);
        // Levels 8 and up (one page each) are pinned in a 16-slot cache, so p(8,0,0) is
        // resident already.
        assert_eq!(r.pinned_from, 8);
        assert_eq!(plan, vec![p(2, 1, 0), p(1, 0, 0), p(0, 4, 1), p(0, 3, 1)]);
        assert_eq!(plan_requests(&wanted, &r, 2).len(), 2);
    }

    #[test]
    fn dirty_rectangles_cover_what_changed() {
        let mut r = setup(16);
        r.take_dirty();
        let page = PageId { level: 1, x: 2, y: 1 };
        r.insert(page, 5).unwrap();
        let dirty = r.take_dirty();
        assert_eq!(
            dirty,
            vec![
                DirtyRect { level: 0, x0: 4, y0: 2, x1: 6, y1: 4 },
                DirtyRect { level: 1, x0: 2, y0: 1, x1: 3, y1: 2 }
            ]
        );
    }
}

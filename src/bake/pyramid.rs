//! A colour map's page pyramid built from its rows as they arrive, top to bottom, so that a bake
//! holds strips of the image rather than the image. Each level keeps the rows of the page row
//! it is filling (with the borders above and below) and cuts that page row as soon as its last
//! row is in; every two rows also make one row of the next level, through the same
//! `texture::downsample_row` that makes an in-memory map's mips, so the pages equal an
//! in-memory bake's to the bit.
//!
//! The first page row of each level waits for the level's end: with `Wrap::Repeat` its top
//! border is the level's last rows. So each level also keeps its first [`HEAD_ROWS`] rows,
//! which serve the last page row's bottom border too.

use std::collections::VecDeque;

use anyhow::{Result, anyhow};

use crate::texture::{MapKind, downsample_row};
use crate::vt::layout::{PAGE_BORDER, PAGE_PAYLOAD, PAGE_STORED, PageId, VtLayout};
use crate::vt::source::PageData;

/// The rows each level keeps from its start to its end.
const HEAD_ROWS: u32 = PAGE_PAYLOAD + PAGE_BORDER;
/// The most rows a level's window holds: a page row, its borders, and the rows kept for the
/// next page row's top border.
const WINDOW_ROWS: u32 = PAGE_PAYLOAD + 3 * PAGE_BORDER + 1;

/// Bytes the pyramid holds for a `width` × `height` colour map at most: every level's head and
/// window, RGBA8.
pub fn held_bytes(width: u32, height: u32) -> u64 {
    let levels = 32 - width.max(height).leading_zeros();
    (0..levels).map(|l| u64::from((width >> l).max(1)) * u64::from(HEAD_ROWS + WINDOW_ROWS + 1) * 4).sum()
}

/// One level being filled.
struct Level {
    level: u32,
    width: u32,
    height: u32,
    page_rows: u32,
    head: Vec<Vec<u8>>,
    window: VecDeque<Vec<u8>>,
    /// The row `window[0]` is.
    window_start: u32,
    rows_in: u32,
    /// A row waiting for the one below it, to make a row of the next level.
    pending: Option<Vec<u8>>,
    /// The next page row to cut, from 1; page row 0 is cut at the level's end.
    next_page_row: u32,
}

impl Level {
    fn new(layout: &VtLayout, level: u32) -> Self {
        let (width, height) = layout.level_size(level);
        Self {
            level,
            width,
            height,
            page_rows: layout.level_pages(level).1,
            head: Vec::new(),
            window: VecDeque::new(),
            window_start: 0,
            rows_in: 0,
            pending: None,
            next_page_row: 1,
        }
    }

    /// Takes the next row; returns the next level's row where this one completes a pair (or
    /// every row, on a level one row high).
    fn accept(&mut self, row: Vec<u8>) -> Option<Vec<u8>> {
        let y = self.rows_in;
        self.rows_in += 1;
        if y < HEAD_ROWS {
            self.head.push(row.clone());
        }
        let down = if self.height == 1 {
            Some(downsample_row(MapKind::Color, &row, None, self.width))
        } else if let Some(above) = self.pending.take() {
            Some(downsample_row(MapKind::Color, &above, Some(&row), self.width))
        } else {
            // An odd level's last row stays pending and is dropped, as mips drop it.
            self.pending = Some(row.clone());
            None
        };
        self.window.push_back(row);
        down
    }

    /// Row `y` of the level (0 ≤ y < height), from the head or the window.
    fn row(&self, y: u32) -> Result<&[u8]> {
        if let Some(r) = self.head.get(y as usize) {
            return Ok(r);
        }
        y.checked_sub(self.window_start)
            .and_then(|i| self.window.get(i as usize))
            .map(Vec::as_slice)
            .ok_or_else(|| anyhow!("level {}: row {y} is no longer held (internal error)", self.level))
    }

    /// Drops the window's rows above `keep_from`, always keeping the last `PAGE_BORDER` rows
    /// (the first page row's top border, under `Wrap::Repeat`).
    fn trim(&mut self, keep_from: u32) {
        let keep_from = keep_from.min(self.rows_in.saturating_sub(PAGE_BORDER));
        while self.window_start < keep_from && !self.window.is_empty() {
            self.window.pop_front();
            self.window_start += 1;
        }
    }

    /// The stored texels of page (`px`, `py`), RGBA8.
    fn cut(&self, layout: &VtLayout, px: u32, py: u32) -> Result<Vec<u8>> {
        let page = PageId { level: self.level as u8, x: px, y: py };
        let stored = PAGE_STORED as usize;
        let mut data = Vec::with_capacity(stored * stored * 4);
        let x0 = i64::from(px) * i64::from(PAGE_PAYLOAD) - i64::from(PAGE_BORDER);
        let inside = x0 >= 0 && x0 + i64::from(PAGE_STORED) <= i64::from(self.width);
        for sy in 0..PAGE_STORED {
            let (_, y) = layout.source_texel(page, 0, sy);
            let row = self.row(y)?;
            if inside {
                let start = x0 as usize * 4;
                data.extend_from_slice(&row[start..start + stored * 4]);
            } else {
                for sx in 0..PAGE_STORED {
                    let x = layout.source_texel(page, sx, sy).0 as usize * 4;
                    data.extend_from_slice(&row[x..x + 4]);
                }
            }
        }
        Ok(data)
    }
}

/// Where a finished page goes, and how far the bake is.
pub trait PageSink {
    fn page(&mut self, page: PageId, data: PageData) -> Result<()>;
}

/// The pyramid of a colour map of `layout`'s size, fed its level-0 rows in order.
pub struct Pyramid {
    layout: VtLayout,
    levels: Vec<Level>,
}

impl Pyramid {
    pub fn new(layout: &VtLayout) -> Self {
        Self { layout: layout.clone(), levels: (0..layout.levels).map(|l| Level::new(layout, l)).collect() }
    }

    /// The next row of level 0 (width × 4 bytes); pages go to `sink` as they complete. After
    /// the last row, every page of every level has gone.
    pub fn push(&mut self, row: Vec<u8>, sink: &mut dyn PageSink) -> Result<()> {
        let mut level = 0;
        let mut row = Some(row);
        while let Some(r) = row.take() {
            let down = self.levels[level].accept(r);
            self.cut_ready(level, sink)?;
            if level + 1 < self.levels.len() {
                row = down;
                level += 1;
            }
        }
        Ok(())
    }

    /// Cuts the page rows of `level` whose rows are all in; at the level's end, the rest and
    /// page row 0, and the level's rows are let go.
    fn cut_ready(&mut self, level: usize, sink: &mut dyn PageSink) -> Result<()> {
        let layout = &self.layout;
        let lv = &mut self.levels[level];
        let (across, _) = layout.level_pages(lv.level);
        while lv.next_page_row < lv.page_rows {
            let p = lv.next_page_row;
            let last_needed = ((p + 1) * PAGE_PAYLOAD + PAGE_BORDER).min(lv.height);
            if lv.rows_in < last_needed {
                break;
            }
            for px in 0..across {
                let data = lv.cut(layout, px, p)?;
                sink.page(PageId { level: lv.level as u8, x: px, y: p }, color_page(data))?;
            }
            lv.next_page_row += 1;
            lv.trim(((p + 1) * PAGE_PAYLOAD).saturating_sub(PAGE_BORDER));
        }
        if lv.rows_in == lv.height && lv.next_page_row == lv.page_rows {
            for px in 0..across {
                let data = lv.cut(layout, px, 0)?;
                sink.page(PageId { level: lv.level as u8, x: px, y: 0 }, color_page(data))?;
            }
            lv.next_page_row += 1;
            lv.head = Vec::new();
            lv.window = VecDeque::new();
            lv.pending = None;
        }
        Ok(())
    }
}

fn color_page(data: Vec<u8>) -> PageData {
    PageData { maps: [Some(data), None, None, None] }
}

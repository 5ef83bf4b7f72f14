//! The virtual texture's CPU policy: what to ask for (feedback → requests), what to keep
//! (finished pages → residency), and how sharp to read (the LOD bias while the working set
//! exceeds the cache). Each frame it returns an [`UploadPlan`]; `render::materials::virtual_texture` applies that
//! to the GPU and knows nothing of the policy.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Result, anyhow};

use super::cache::{DirtyRect, Entry, InsertError, Residency, TableImage, plan_requests};
use super::layout::{PAGE_BORDER, PAGE_STORED, PageId, VtLayout};
use super::source::{PageData, PageSource};
use super::streamer::Streamer;

/// How a virtual texture is sized and fed; the panel and the CLI set these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VtConfig {
    /// Cache slots (pages of every map each); the caches are about sqrt(slots) × 136 texels
    /// a side.
    pub slots: u32,
    /// New page requests per frame.
    pub requests_per_frame: usize,
    /// Page uploads per frame (each writes every paged map)...
    pub uploads_per_frame: usize,
    /// ...and bytes of them per frame, whichever comes first.
    pub upload_bytes_per_frame: usize,
    /// Frames a used page is safe from eviction.
    pub protect_frames: u64,
    pub loader_threads: usize,
    /// A known fault, for the tests' negative controls; `None` in use.
    pub fault: Option<VtFault>,
}

/// Faults a test switches on to show that its comparison sees them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VtFault {
    /// An evicted page's table entries keep pointing at its slot after the slot is reused.
    StaleEvictions,
    /// Every page arrives with its border texels zeroed, so filtering across a page border
    /// blends in black.
    ZeroedGutters,
}

impl Default for VtConfig {
    fn default() -> Self {
        // 30 × 30 slots: 4080² texels a map, the "about 4096²".
        Self {
            slots: 900,
            requests_per_frame: 64,
            uploads_per_frame: 32,
            upload_bytes_per_frame: 8 << 20,
            protect_frames: 4,
            loader_threads: 2,
            fault: None,
        }
    }
}

/// Counters for the panel and `--stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct VtStats {
    pub resident_pages: usize,
    pub capacity: u32,
    /// Pages the last feedback wanted that were not resident.
    pub faults_last_frame: usize,
    pub uploads_last_frame: usize,
    pub faults_total: u64,
    pub uploads_total: u64,
    /// Resident pages replaced to make room for others.
    pub evictions_total: u64,
    /// Of the pages the last feedback wanted, the share already resident.
    pub hit_rate: f64,
    pub lod_bias: f32,
    pub in_flight: usize,
    /// Bytes of the caches and the page table (the GPU side fills it in).
    pub gpu_bytes: u64,
}

/// What the GPU must do after a frame's policy step.
#[derive(Default)]
pub struct UploadPlan {
    /// Pages to copy into cache slots.
    pub pages: Vec<(u32, PageData)>,
    /// Page-table rectangles whose entries changed ([`PagePolicy::level_entries`] has them).
    pub table: Vec<DirtyRect>,
    /// The LOD bias, when it changed.
    pub lod_bias: Option<f32>,
}

/// The LOD bias while the working set exceeds the cache: up a level when the wanted pages
/// fill 90 % of it, down after 30 frames below 45 %. The hysteresis keeps it from flickering
/// between two levels.
#[derive(Default)]
struct LodController {
    bias: f32,
    /// Frames in a row the working set fitted in the lower band.
    roomy_frames: u32,
}

impl LodController {
    const MAX_BIAS: f32 = 8.0;
    const ROOMY_FRAMES: u32 = 30;

    /// The new bias, when `working_set` pages wanted of `capacity` slots change it.
    fn adjust(&mut self, working_set: usize, capacity: usize) -> Option<f32> {
        let old = self.bias;
        if working_set * 10 > capacity * 9 {
            self.roomy_frames = 0;
            self.bias = (old + 1.0).min(Self::MAX_BIAS);
        } else if working_set * 100 < capacity * 45 {
            self.roomy_frames += 1;
            if self.roomy_frames >= Self::ROOMY_FRAMES && old > 0.0 {
                self.roomy_frames = 0;
                self.bias = old - 1.0;
            }
        } else {
            self.roomy_frames = 0;
        }
        (self.bias != old).then_some(self.bias)
    }
}

/// Frames from a page's first request to its upload.
#[derive(Default)]
struct Latencies {
    /// When each page in flight was first asked for.
    requested_at: HashMap<PageId, u64>,
    served: Vec<u32>,
}

impl Latencies {
    fn requested(&mut self, page: PageId, frame: u64) {
        self.requested_at.entry(page).or_insert(frame);
    }

    fn uploaded(&mut self, page: PageId, frame: u64) {
        if let Some(at) = self.requested_at.remove(&page) {
            self.served.push((frame - at) as u32);
        }
    }

    fn dropped(&mut self, page: PageId) {
        self.requested_at.remove(&page);
    }
}

/// One material's policy: its residency, its loaders, its LOD bias and its counters.
pub struct PagePolicy {
    /// The source's description, for log lines.
    name: String,
    layout: VtLayout,
    residency: Residency,
    streamer: Streamer,
    config: VtConfig,
    frame: u64,
    lod: LodController,
    latencies: Latencies,
    stats: VtStats,
}

impl PagePolicy {
    /// The policy of `source`'s texture, and the plan that fills its pinned coarsest levels.
    /// Those load now, on this thread: every lookup must resolve from the first frame on.
    pub fn new(source: Arc<dyn PageSource>, config: VtConfig) -> Result<(Self, UploadPlan)> {
        let layout = source.layout().clone();
        let (mut residency, pinned) = Residency::new(layout.clone(), config.slots, config.protect_frames)
            .map_err(|e| anyhow!("{}: {e}", source.describe()))?;
        residency.stale_evictions = config.fault == Some(VtFault::StaleEvictions);
        let mut plan = UploadPlan::default();
        for page in pinned {
            let data = faulted(source.page(page)?, config.fault);
            let (slot, _) = residency.insert(page, 0).map_err(|e| anyhow!("pinning {page:?}: {e:?}"))?;
            plan.pages.push((slot, data));
        }
        // Every entry of every level, not only the pinned pages' rectangles: the table starts
        // as zeros, which would name slot 0.
        residency.take_dirty();
        plan.table = (0..layout.levels)
            .map(|l| {
                let (x1, y1) = layout.level_pages(l);
                DirtyRect { level: l as u8, x0: 0, y0: 0, x1, y1 }
            })
            .collect();
        let stats =
            VtStats { capacity: config.slots, resident_pages: residency.resident_count(), ..Default::default() };
        let streamer = Streamer::new(source.clone(), config.loader_threads);
        let policy = Self {
            name: source.describe(),
            layout,
            residency,
            streamer,
            config,
            frame: 0,
            lod: LodController::default(),
            latencies: Latencies::default(),
            stats,
        };
        Ok((policy, plan))
    }

    pub fn layout(&self) -> &VtLayout {
        &self.layout
    }

    pub fn stats(&self) -> VtStats {
        self.stats
    }

    /// Frames from request to upload of every page streamed so far.
    pub fn latencies(&self) -> &[u32] {
        &self.latencies.served
    }

    pub fn lod_bias(&self) -> f32 {
        self.lod.bias
    }

    /// One level's page-table entries, row-major over its page grid.
    pub fn level_entries(&self, level: u32) -> &[Entry] {
        self.residency.level_entries(level)
    }

    /// The page table as a picture (see [`Residency::table_image`]), at most `max_width` wide.
    pub fn table_image(&self, max_width: u32) -> TableImage {
        self.residency.table_image(max_width)
    }

    /// Nothing missing in the last feedback and nothing on its way.
    pub fn settled(&self) -> bool {
        self.stats.faults_last_frame == 0 && self.streamer.in_flight() == 0
    }

    /// One frame's step after its feedback arrived (`wanted`: page → pixels, or `None` when no
    /// feedback came back this frame). With `wait`, blocks up to that long for pages in flight
    /// (headless settling); the viewer never waits.
    pub fn update(&mut self, wanted: Option<&HashMap<PageId, u32>>, wait: Option<Duration>) -> UploadPlan {
        self.frame += 1;
        let mut plan = UploadPlan::default();
        if let Some(wanted) = wanted {
            plan.lod_bias = self.request(wanted);
        }
        self.take_finished(wait, &mut plan);
        plan.table = self.residency.take_dirty();
        self.stats.resident_pages = self.residency.resident_count();
        self.stats.in_flight = self.streamer.in_flight();
        self.stats.lod_bias = self.lod.bias;
        plan
    }

    /// Marks the wanted pages used, asks for the missing ones, and returns the LOD bias when
    /// the working set changed it.
    fn request(&mut self, wanted: &HashMap<PageId, u32>) -> Option<f32> {
        let closure = self.with_ancestors(wanted);
        let mut hits = 0;
        for &p in closure.keys() {
            if self.residency.is_resident(p) {
                self.residency.touch(p, self.frame);
                hits += 1;
            }
        }
        let missing = plan_requests(&closure, &self.residency, usize::MAX);
        self.stats.faults_last_frame = missing.len();
        self.stats.faults_total += missing.len() as u64;
        self.stats.hit_rate = if closure.is_empty() { 1.0 } else { f64::from(hits) / closure.len() as f64 };
        let plan = &missing[..missing.len().min(self.config.requests_per_frame)];
        for p in self.streamer.replace_queue(plan) {
            self.latencies.requested(p, self.frame);
        }
        // A page dropped from the plan before a worker took it was never served.
        let streamer = &self.streamer;
        self.latencies.requested_at.retain(|p, _| streamer.is_waiting(*p));
        let (old, (working_set, capacity)) = (self.lod.bias, (closure.len(), self.config.slots));
        let new = self.lod.adjust(working_set, capacity as usize);
        if let Some(new) = new {
            log::info!("{}: LOD bias {old} → {new} ({working_set} pages wanted, {capacity} slots)", self.name);
        }
        new
    }

    /// Ancestors count with their descendants: trilinear reads the level above, and a resident
    /// parent is the best fallback while the page itself streams.
    fn with_ancestors(&self, wanted: &HashMap<PageId, u32>) -> HashMap<PageId, u32> {
        let mut closure: HashMap<PageId, u32> = HashMap::new();
        for (&p, &n) in wanted {
            let mut page = Some(p);
            while let Some(q) = page.filter(|q| self.layout.contains(*q)) {
                *closure.entry(q).or_default() += n;
                page = q.parent();
            }
        }
        closure
    }

    /// Finished pages into the cache, within the frame's upload budget.
    fn take_finished(&mut self, wait: Option<Duration>, plan: &mut UploadPlan) {
        let mut bytes = 0;
        while plan.pages.len() < self.config.uploads_per_frame && bytes < self.config.upload_bytes_per_frame {
            let first = plan.pages.is_empty();
            let Some((page, data)) = self.streamer.finished(1, wait.filter(|_| first)).pop() else { break };
            let data = match data {
                Ok(d) => faulted(d, self.config.fault),
                Err(e) => {
                    self.latencies.dropped(page);
                    log::error!("{e:#}");
                    continue;
                }
            };
            match self.residency.insert(page, self.frame) {
                Ok((slot, evicted)) => {
                    self.stats.evictions_total += u64::from(evicted.is_some());
                    bytes += data.maps.iter().flatten().map(Vec::len).sum::<usize>();
                    plan.pages.push((slot, data));
                    self.latencies.uploaded(page, self.frame);
                }
                // Everything is in use: the page is dropped and asked for again later, and the
                // LOD bias rises until the working set fits.
                Err(InsertError::CacheFull) | Err(InsertError::AlreadyResident) => self.latencies.dropped(page),
            }
        }
        self.stats.uploads_last_frame = plan.pages.len();
        self.stats.uploads_total += plan.pages.len() as u64;
    }
}

/// `data` as [`VtFault::ZeroedGutters`] delivers it, or as it is.
fn faulted(mut data: PageData, fault: Option<VtFault>) -> PageData {
    if fault != Some(VtFault::ZeroedGutters) {
        return data;
    }
    let (n, border) = (PAGE_STORED as usize, PAGE_BORDER as usize);
    for bytes in data.maps.iter_mut().flatten() {
        let texel = bytes.len() / (n * n);
        for (i, t) in bytes.chunks_exact_mut(texel).enumerate() {
            let (x, y) = (i % n, i / n);
            if x.min(y) < border || x.max(y) >= n - border {
                t.fill(0);
            }
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lod_bias_rises_when_full_and_falls_only_after_a_roomy_spell() {
        let mut lod = LodController::default();
        assert_eq!(lod.adjust(95, 100), Some(1.0));
        assert_eq!(lod.adjust(95, 100), Some(2.0));
        // Between the bands nothing changes, and the roomy count starts again.
        assert_eq!(lod.adjust(60, 100), None);
        for _ in 0..LodController::ROOMY_FRAMES - 1 {
            assert_eq!(lod.adjust(10, 100), None);
        }
        assert_eq!(lod.adjust(10, 100), Some(1.0));
        for _ in 0..2 * LodController::ROOMY_FRAMES {
            lod.adjust(10, 100);
        }
        assert_eq!(lod.bias, 0.0, "never below zero");
        for _ in 0..20 {
            lod.adjust(100, 100);
        }
        assert_eq!(lod.bias, LodController::MAX_BIAS);
    }

    #[test]
    fn zeroed_gutters_zero_the_border_and_keep_the_payload() {
        let n = PAGE_STORED as usize;
        let data = PageData { maps: [Some(vec![7u8; n * n * 4]), None, Some(vec![9u8; n * n]), None] };
        assert_eq!(faulted(data.clone(), None).maps, data.maps);
        let out = faulted(data, Some(VtFault::ZeroedGutters));
        let colour = out.maps[0].as_ref().unwrap();
        let b = PAGE_BORDER as usize;
        let texel = |x: usize, y: usize| &colour[4 * (y * n + x)..4 * (y * n + x) + 4];
        assert_eq!(texel(b - 1, n / 2), [0; 4]);
        assert_eq!(texel(n / 2, n - b), [0; 4]);
        assert_eq!(texel(b, b), [7; 4]);
        assert_eq!(texel(n - b - 1, n - b - 1), [7; 4]);
        let zeros = out.maps[2].as_ref().unwrap().iter().filter(|v| **v == 0).count();
        assert_eq!(zeros, n * n - (n - 2 * b) * (n - 2 * b));
    }
}

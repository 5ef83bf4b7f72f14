//! The virtual texture's feedback: which page each sampled pixel's lookup wants and whose it
//! is, (valid | level | row | column, virtual texture id), copied into a ring of buffers mapped
//! asynchronously, so reading it never stalls a frame. It comes from one of two places:
//!
//! - [`FeedbackSource::MainPass`]: the main pass's fragment stage writes it into a storage
//!   buffer, one pixel of each [`TILE`]² tile a frame on a turning pattern (every pixel in
//!   headless settling), from the lookups it really makes: on the displaced surface, where a
//!   parallax ray lands, and the vertex stage's height mip (`material_fragment` in
//!   shaders/material_vt.wgsl). Early depth tests are forced, so hidden fragments ask nothing.
//! - [`FeedbackSource::SeparatePass`]: the scene drawn again at a fraction of the resolution
//!   (depth-tested too) into an Rg32Uint target, by `fs_feedback`: where the adapter cannot
//!   write storage from fragments or force early depth tests, and for `bench --vt` to compare.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::vt::layout::PageId;

/// A request's first word: the page's column and row (`PAGE_BITS` each), from `LEVEL_SHIFT`
/// up its level, and `VALID`, which a cleared (zero) request lacks (`VT_FEEDBACK_*` in
/// material_vt.wgsl).
pub const PAGE_BITS: u32 = 13;
pub const LEVEL_SHIFT: u32 = 26;
pub const VALID: u32 = 1 << 31;

fn decode_page(v: u32) -> PageId {
    let page_mask = (1 << PAGE_BITS) - 1;
    let level = ((v & !VALID) >> LEVEL_SHIFT) as u8;
    PageId { level, x: v & page_mask, y: (v >> PAGE_BITS) & page_mask }
}

crate::gpu_struct! {
    /// One page request of the main pass (`PageRequest` in material_vt.wgsl): the page word
    /// and the virtual texture's id, as a separate pass's texel holds them.
    pub struct PageRequest {
        pub page: u32,
        pub texture: u32,
    }
}

/// Where the virtual textures' page requests come from (see the module's text).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FeedbackSource {
    #[default]
    MainPass,
    SeparatePass,
}

impl FeedbackSource {
    /// `MainPass` where the adapter can have it, else `SeparatePass`.
    pub fn on(self, gpu: &crate::gpu::GpuContext) -> Self {
        let storage =
            gpu.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::FRAGMENT_WRITABLE_STORAGE);
        match self {
            Self::MainPass if storage && gpu.has_feature(wgpu::Features::SHADER_EARLY_DEPTH_TEST) => Self::MainPass,
            _ => Self::SeparatePass,
        }
    }
}

/// Pixels a side of the main pass's request tiles: one pixel of each asks each frame, so every
/// pixel has asked within `TILE`² frames. A power of two, as the shader's tile arithmetic
/// (`material_fragment`) assumes.
pub const TILE: u32 = 4;
const _: () = assert!(TILE.is_power_of_two());

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
/// Bytes of one request, in the separate pass's texels and the main pass's buffer alike.
pub const REQUEST_BYTES: u32 = std::mem::size_of::<PageRequest>() as u32;
const RING: usize = 3;

const IDLE: u8 = 0;
const COPIED: u8 = 1;
const MAPPING: u8 = 2;
const READY: u8 = 3;

struct Target {
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    width: u32,
    height: u32,
}

struct Slot {
    buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
    /// Which copy it holds (see `FeedbackPass::copies`).
    copy: u64,
    width: u32,
    height: u32,
    row_bytes: u32,
}

/// Pixel counts of the pages one feedback frame asked for, per virtual texture id.
pub type Wanted = HashMap<u32, HashMap<PageId, u32>>;

pub struct FeedbackPass {
    /// The feedback target is this many times smaller than the frame on each side.
    pub scale: u32,
    target: Option<Target>,
    ring: Vec<Slot>,
    /// Copies made so far; a scene takes only feedback made after it was uploaded.
    copies: u64,
}

impl FeedbackPass {
    pub fn new(scale: u32) -> Self {
        Self { scale: scale.max(1), target: None, ring: Vec::new(), copies: 0 }
    }

    /// The LOD offset the feedback pass adds: its derivatives are `scale` times larger.
    pub fn lod_offset(&self) -> f32 {
        -(self.scale as f32).log2()
    }

    /// The target for a `width` × `height` frame, made or remade to fit; `None` when every
    /// ring buffer is still waiting to be read (this frame then gives no feedback).
    pub fn begin(
        &mut self,
        device: &wgpu::Device,
        width: u32,
        height: u32,
    ) -> Option<(&wgpu::TextureView, &wgpu::TextureView)> {
        if !self.has_room() {
            return None;
        }
        let (w, h) = (width.div_ceil(self.scale).max(1), height.div_ceil(self.scale).max(1));
        if self.target.as_ref().is_none_or(|t| (t.width, t.height) != (w, h)) {
            let size = wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 };
            let texture = |label, format, usage| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let color =
                texture("vt feedback", FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
            let depth = texture(
                "vt feedback depth",
                crate::render::base::formats::DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            );
            let color_view = color.create_view(&Default::default());
            let depth_view = depth.create_view(&Default::default());
            self.target = Some(Target { color, color_view, depth_view, width: w, height: h });
        }
        let t = self.target.as_ref()?;
        Some((&t.color_view, &t.depth_view))
    }

    /// Whether a ring buffer is free for this frame's feedback (else the frame gives none).
    pub fn has_room(&self) -> bool {
        self.ring.len() < RING || self.ring.iter().any(|s| s.state.load(Ordering::Acquire) == IDLE)
    }

    /// The number the main pass's turning pattern takes this frame.
    pub fn pattern_frame(&self) -> u32 {
        self.copies as u32
    }

    /// Copies the target just drawn into an idle ring buffer.
    pub fn copy_out(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let Some(t) = &self.target else { return };
        let (color, width, height) = (t.color.clone(), t.width, t.height);
        let row_bytes =
            (width * REQUEST_BYTES).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let Some(index) = self.free_slot(device, u64::from(row_bytes) * u64::from(height)) else { return };
        encoder.copy_texture_to_buffer(
            color.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.ring[index].buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row_bytes),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        self.filled(index, (width, height, row_bytes));
    }

    /// Copies the main pass's requests (`tiles` slots a row and a column, in `requests`) into
    /// an idle ring buffer.
    pub fn copy_requests(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        requests: &wgpu::Buffer,
        tiles: (u32, u32),
    ) {
        let row_bytes = tiles.0 * REQUEST_BYTES;
        let bytes = u64::from(row_bytes) * u64::from(tiles.1);
        let Some(index) = self.free_slot(device, bytes) else { return };
        encoder.copy_buffer_to_buffer(requests, 0, &self.ring[index].buffer, 0, bytes);
        self.filled(index, (tiles.0, tiles.1, row_bytes));
    }

    /// Marks ring buffer `index` as holding the next copy, of `width` × `height` requests in
    /// rows of `row_bytes`.
    fn filled(&mut self, index: usize, (width, height, row_bytes): (u32, u32, u32)) {
        let slot = &mut self.ring[index];
        (slot.width, slot.height, slot.row_bytes) = (width, height, row_bytes);
        self.copies += 1;
        slot.copy = self.copies;
        slot.state.store(COPIED, Ordering::Release);
    }

    /// An idle ring buffer of at least `needed` bytes, made or remade where none is.
    fn free_slot(&mut self, device: &wgpu::Device, needed: u64) -> Option<usize> {
        let idle = self.ring.iter().position(|s| s.state.load(Ordering::Acquire) == IDLE && s.buffer.size() >= needed);
        let index = match idle {
            Some(i) => i,
            None if self.ring.len() < RING => {
                self.ring.push(Slot {
                    buffer: readback_buffer(device, needed),
                    state: Arc::new(AtomicU8::new(IDLE)),
                    copy: 0,
                    width: 0,
                    height: 0,
                    row_bytes: 0,
                });
                self.ring.len() - 1
            }
            None => {
                // A ring buffer too small for a resized target: replace an idle one.
                let i = self.ring.iter().position(|s| s.state.load(Ordering::Acquire) == IDLE)?;
                self.ring[i].buffer = readback_buffer(device, needed);
                i
            }
        };
        Some(index)
    }

    /// After the frame's submission: starts mapping what it copied.
    pub fn after_submit(&mut self) {
        for slot in &self.ring {
            if slot.state.load(Ordering::Acquire) == COPIED {
                slot.state.store(MAPPING, Ordering::Release);
                let state = slot.state.clone();
                slot.buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
                });
            }
        }
    }

    /// Whether a copy is on its way to being read.
    pub fn pending(&self) -> bool {
        self.ring.iter().any(|s| matches!(s.state.load(Ordering::Acquire), COPIED | MAPPING))
    }

    /// The number the next copy will carry: feedback from before a scene existed is not its.
    pub fn next_copy(&self) -> u64 {
        self.copies + 1
    }

    /// The newest feedback that has arrived with a copy number of at least `since`, decoded
    /// (call after polling the device). Older arrived copies are dropped unread.
    pub fn take(&mut self, since: u64) -> Option<Wanted> {
        let ready = |s: &Slot| s.state.load(Ordering::Acquire) == READY;
        let newest = self.ring.iter().filter(|s| ready(s)).map(|s| s.copy).max()?;
        for s in self.ring.iter().filter(|s| ready(s) && s.copy != newest) {
            s.buffer.unmap();
            s.state.store(IDLE, Ordering::Release);
        }
        let slot = self.ring.iter().find(|s| ready(s) && s.copy == newest)?;
        if newest < since {
            slot.buffer.unmap();
            slot.state.store(IDLE, Ordering::Release);
            return None;
        }
        let mut wanted: Wanted = HashMap::new();
        {
            let Ok(data) = slot.buffer.slice(..).get_mapped_range() else {
                slot.state.store(IDLE, Ordering::Release);
                return None;
            };
            for y in 0..slot.height as usize {
                let row = &data[y * slot.row_bytes as usize..][..(slot.width * REQUEST_BYTES) as usize];
                for texel in row.chunks_exact(REQUEST_BYTES as usize) {
                    let v = u32::from_le_bytes([texel[0], texel[1], texel[2], texel[3]]);
                    if v & VALID == 0 {
                        continue;
                    }
                    let id = u32::from_le_bytes([texel[4], texel[5], texel[6], texel[7]]);
                    let page = decode_page(v);
                    *wanted.entry(id).or_default().entry(page).or_default() += 1;
                }
            }
        }
        slot.buffer.unmap();
        slot.state.store(IDLE, Ordering::Release);
        Some(wanted)
    }
}

fn readback_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("vt feedback readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

/// Ways the virtual textures' feedback has been wrong before, kept as switches so that the
/// tests that catch them can be shown to fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackFault {
    /// Displacement's vertex-stage height lookups request no pages of their own.
    NoVertexHeightRequests,
    /// Every material's requests name texture 0, so only the first material streams.
    TextureIdZeroed,
}

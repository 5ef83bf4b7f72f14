//! The virtual texture's feedback: the scene drawn again at a fraction of the resolution
//! (depth-tested, so hidden surfaces ask for nothing) into an Rg32Uint target whose texels name
//! the page each pixel's finest lookup wants and whose it is: (level | row | column, virtual
//! texture id), written by `fs_feedback` in shaders/material_vt.wgsl. It is copied into a ring
//! of buffers mapped asynchronously, so reading it never stalls a frame.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::vt::layout::PageId;

/// A feedback texel's first word: the page's column and row (`PAGE_BITS` each) and, from
/// `LEVEL_SHIFT` up, its level (`VT_FEEDBACK_*` in material_vt.wgsl).
pub const PAGE_BITS: u32 = 13;
pub const LEVEL_SHIFT: u32 = 26;

fn decode_page(v: u32) -> PageId {
    let page_mask = (1 << PAGE_BITS) - 1;
    PageId { level: (v >> LEVEL_SHIFT) as u8, x: v & page_mask, y: (v >> PAGE_BITS) & page_mask }
}

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
const TEXEL_BYTES: u32 = 8;
const NONE: u32 = u32::MAX;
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
        if !self.ring.iter().any(|s| s.state.load(Ordering::Acquire) == IDLE) && self.ring.len() >= RING {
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
            let depth = texture("vt feedback depth", super::DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
            let color_view = color.create_view(&Default::default());
            let depth_view = depth.create_view(&Default::default());
            self.target = Some(Target { color, color_view, depth_view, width: w, height: h });
        }
        let t = self.target.as_ref()?;
        Some((&t.color_view, &t.depth_view))
    }

    /// Copies the target just drawn into an idle ring buffer.
    pub fn copy_out(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let Some(t) = &self.target else { return };
        let row_bytes =
            (t.width * TEXEL_BYTES).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let needed = u64::from(row_bytes) * u64::from(t.height);
        let idle = self.ring.iter().position(|s| s.state.load(Ordering::Acquire) == IDLE && s.buffer.size() >= needed);
        let index = match idle {
            Some(i) => i,
            None if self.ring.len() < RING => {
                self.ring.push(Slot {
                    buffer: device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("vt feedback readback"),
                        size: needed,
                        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                        mapped_at_creation: false,
                    }),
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
                let Some(i) = self.ring.iter().position(|s| s.state.load(Ordering::Acquire) == IDLE) else { return };
                self.ring[i].buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("vt feedback readback"),
                    size: needed,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                i
            }
        };
        let slot = &mut self.ring[index];
        encoder.copy_texture_to_buffer(
            t.color.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &slot.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row_bytes),
                    rows_per_image: Some(t.height),
                },
            },
            wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: 1 },
        );
        (slot.width, slot.height, slot.row_bytes) = (t.width, t.height, row_bytes);
        self.copies += 1;
        slot.copy = self.copies;
        slot.state.store(COPIED, Ordering::Release);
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
                let row = &data[y * slot.row_bytes as usize..][..(slot.width * TEXEL_BYTES) as usize];
                for texel in row.chunks_exact(TEXEL_BYTES as usize) {
                    let v = u32::from_le_bytes([texel[0], texel[1], texel[2], texel[3]]);
                    if v == NONE {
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

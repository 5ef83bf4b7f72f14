//! Where pages come from: a material already in memory, a page file (`page_file.rs`) or a
//! generator (`procedural.rs`). The cache and the streaming threads see only [`PageSource`].

use anyhow::Result;

use super::bounds::HeightBounds;
use super::layout::{PAGE_STORED, PageId, VtLayout, Wrap};
use crate::texture::{MapKind, TextureData};

/// The maps of a virtual material, in this order everywhere: page file, cache, shaders.
pub const MAPS: [MapKind; 4] = [MapKind::Color, MapKind::Normal, MapKind::Specular, MapKind::Height];

pub fn bytes_per_texel(kind: MapKind) -> usize {
    kind.bytes_per_texel()
}

/// Bytes of one stored page of one map.
pub fn page_bytes(kind: MapKind) -> usize {
    (PAGE_STORED * PAGE_STORED) as usize * bytes_per_texel(kind)
}

/// One page of every map, each `PAGE_STORED`² texels, rows top to bottom, in `MAPS` order.
/// A map that is one constant texel everywhere (a stand-in) has no pages: `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct PageData {
    pub maps: [Option<Vec<u8>>; 4],
}

pub trait PageSource: Send + Sync {
    fn layout(&self) -> &VtLayout;
    /// Per map, the texel that fills it everywhere when it has no pages.
    fn constants(&self) -> [Option<[u8; 4]>; 4];
    /// Reads or makes one page. Called from streaming threads: it must not touch the GPU.
    fn page(&self, page: PageId) -> Result<PageData>;
    /// What the log and the panel call it.
    fn describe(&self) -> String;
    /// The height map's min/max pyramid, where the source can bound its heights without
    /// reading every page (adaptive tessellation's flatness rule; `None`: any height anywhere).
    fn height_bounds(&self) -> Option<HeightBounds> {
        None
    }
}

/// A texel of a constant map, widened to 4 bytes (height: u16 little-endian, then zeros).
fn constant_texel(t: &TextureData) -> Option<[u8; 4]> {
    (t.width == 1 && t.height == 1).then(|| {
        let m = &t.mips[0];
        if t.kind == MapKind::Height { [m[0], m[1], 0, 0] } else { [m[0], m[1], m[2], m[3]] }
    })
}

/// Pages cut from a decoded material. The layout takes the largest map's size; a smaller map
/// is read at its own mip that matches each level, nearest texel.
pub struct MemorySource {
    name: String,
    layout: VtLayout,
    maps: [TextureData; 4],
}

impl MemorySource {
    /// `maps` in `MAPS` order: colour, normal, specular, height.
    pub fn new(name: &str, maps: [&TextureData; 4], wrap: Wrap) -> Result<Self> {
        let maps = maps.map(Clone::clone);
        let width = maps.iter().map(|m| m.width).max().unwrap_or(1);
        let height = maps.iter().map(|m| m.height).max().unwrap_or(1);
        Ok(Self { name: name.to_string(), layout: VtLayout::new(width, height, wrap)?, maps })
    }
}

impl PageSource for MemorySource {
    fn layout(&self) -> &VtLayout {
        &self.layout
    }

    fn constants(&self) -> [Option<[u8; 4]>; 4] {
        [0, 1, 2, 3].map(|i| constant_texel(&self.maps[i]))
    }

    fn page(&self, page: PageId) -> Result<PageData> {
        let level = u32::from(page.level);
        let (lw, lh) = self.layout.level_size(level);
        let maps = [0, 1, 2, 3].map(|i| {
            let t = &self.maps[i];
            if constant_texel(t).is_some() {
                return None;
            }
            // The map's own mip nearest in size to this level.
            let scale = (self.layout.width / t.width).max(1).ilog2();
            let mip = (level.saturating_sub(scale) as usize).min(t.mips.len() - 1);
            let (mw, mh) = t.mip_size(mip);
            let bpt = bytes_per_texel(t.kind);
            let src = &t.mips[mip];
            let mut out = Vec::with_capacity(page_bytes(t.kind));
            for sy in 0..PAGE_STORED {
                for sx in 0..PAGE_STORED {
                    let (x, y) = self.layout.source_texel(page, sx, sy);
                    let mx = (u64::from(x) * u64::from(mw) / u64::from(lw)) as usize;
                    let my = (u64::from(y) * u64::from(mh) / u64::from(lh)) as usize;
                    let at = (my * mw as usize + mx) * bpt;
                    out.extend_from_slice(&src[at..at + bpt]);
                }
            }
            Some(out)
        });
        Ok(PageData { maps })
    }

    fn describe(&self) -> String {
        format!("material {} ({}×{})", self.name, self.layout.width, self.layout.height)
    }

    fn height_bounds(&self) -> Option<HeightBounds> {
        HeightBounds::new(&self.maps[3])
    }
}

/// The largest virtual texture [`assemble_maps`] turns into ordinary textures.
pub const MAX_ASSEMBLED_SIZE: u32 = 8192;

/// A source read back whole as ordinary maps, in `MAPS` order: level 0 of each map from the
/// pages' payloads, its mips made again as for any loaded image (so a material baked and
/// assembled again is the material it was). Every page is read, so every checksum is
/// verified. This is how `--material NAME.tvt` reaches direct textures.
pub fn assemble_maps(source: &dyn PageSource) -> Result<[TextureData; 4]> {
    use super::layout::{PAGE_BORDER, PAGE_PAYLOAD};
    let layout = source.layout();
    let (w, h) = (layout.width, layout.height);
    if w > MAX_ASSEMBLED_SIZE || h > MAX_ASSEMBLED_SIZE {
        anyhow::bail!(
            "{}: {w}×{h} is larger than direct textures hold here ({MAX_ASSEMBLED_SIZE} a side)",
            source.describe()
        );
    }
    let constants = source.constants();
    let mut levels: [Vec<u8>; 4] = [0, 1, 2, 3].map(|i| vec![0u8; (w * h) as usize * bytes_per_texel(MAPS[i])]);
    let (px, py) = layout.level_pages(0);
    for y in 0..py {
        for x in 0..px {
            let page = source.page(PageId { level: 0, x, y })?;
            for (m, data) in page.maps.iter().enumerate() {
                let Some(data) = data else { continue };
                let bpt = bytes_per_texel(MAPS[m]);
                for ty in 0..PAGE_PAYLOAD.min(h - y * PAGE_PAYLOAD) {
                    let cols = PAGE_PAYLOAD.min(w - x * PAGE_PAYLOAD) as usize;
                    let src = (((ty + PAGE_BORDER) * PAGE_STORED + PAGE_BORDER) as usize) * bpt;
                    let dst = (((y * PAGE_PAYLOAD + ty) * w + x * PAGE_PAYLOAD) as usize) * bpt;
                    levels[m][dst..dst + cols * bpt].copy_from_slice(&data[src..src + cols * bpt]);
                }
            }
        }
    }
    // The coarser levels' pages are not needed, but reading them checks every page's checksum:
    // a damaged file fails here, not later in the virtual texture.
    for page in layout.pages().filter(|p| p.level > 0) {
        source.page(page)?;
    }
    Ok([0, 1, 2, 3].map(|m| {
        let kind = MAPS[m];
        match constants[m] {
            Some(t) if kind == MapKind::Height => TextureData::constant_height(u16::from_le_bytes([t[0], t[1]])),
            Some(t) => TextureData::constant_rgba(kind, t),
            None => TextureData::with_mips(kind, w, h, std::mem::take(&mut levels[m])),
        }
    }))
}

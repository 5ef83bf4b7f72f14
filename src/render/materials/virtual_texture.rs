//! The virtual texture on the GPU (shaders/material_vt.wgsl reads it): four physical caches
//! sharing one slot layout, the page table of every level laid out in one texture, and the
//! per-material driver that turns feedback into requests, finished pages into uploads, and
//! residency changes into page-table writes.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Result, bail};

use super::direct::{gpu_bytes, map_format};
use crate::render::base::pipeline::entry;
use crate::render::base::uniforms::SPECULAR_COLOR;
use crate::vt::cache::{DirtyRect, Entry, TableImage};
use crate::vt::layout::{PAGE_STORED, PageId, VtLayout, Wrap};
use crate::vt::policy::{PagePolicy, UploadPlan};
pub use crate::vt::policy::{VtConfig, VtFault, VtStats};
use crate::vt::source::{MAPS, PageData, PageSource, bytes_per_texel};

/// Levels the shader's page-table array holds (a 2^20 texture has 21): `VT_TABLE_LEVELS` in
/// material_vt.wgsl.
pub const TABLE_LEVELS: usize = 24;
/// A page-table entry: the slot's column and row (`TABLE_SLOT_BITS` each) and, from
/// `TABLE_LEVEL_SHIFT` up, the level of the page the slot holds (`VT_TABLE_*` in
/// material_vt.wgsl).
pub const TABLE_SLOT_BITS: u32 = 12;
pub const TABLE_LEVEL_SHIFT: u32 = 2 * TABLE_SLOT_BITS;

crate::gpu_struct! {
    /// Where one level's page table lies in the page-table texture, and its page grid.
    pub struct VtTableLevel {
        pub origin: [u32; 2],
        pub pages: [u32; 2],
    }
}

crate::gpu_struct! {
    /// A virtual material's uniforms (`VtUniforms` in material_vt.wgsl).
    pub struct VtUniforms {
        /// Multiplied by the specular map.
        pub specular_color: [f32; 3],
        /// Mip levels added to every lookup while the working set exceeds the cache.
        pub lod_bias: f32,
        /// Level-0 size in texels.
        pub size: [u32; 2],
        pub levels: u32,
        /// Cache slots per row (for the Rust side: page-table entries hold a slot's column
        /// and row already).
        pub slots_per_row: u32,
        /// The cache textures' size in texels.
        pub cache_size: [f32; 2],
        /// 1 when the texture clamps at its edges; else it repeats.
        pub clamp_edges: u32,
        /// This texture's id in the feedback.
        pub feedback_id: u32,
        /// The most anisotropic probes a lookup takes.
        pub max_probes: u32,
        pub _pad: [u32; 3],
        pub table: [VtTableLevel; TABLE_LEVELS],
    }
}

pub fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    // Compute too: displacement's domain pass reads heights through it.
    let v = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
    let cache = |binding| entry::texture_2d(binding, v, entry::FLOAT);
    let table = entry::texture_2d(5, v, wgpu::TextureSampleType::Uint);
    let entries = [entry::uniform(0, v), cache(1), cache(2), cache(3), cache(4), table, entry::filtering_sampler(6, v)];
    crate::render::base::pipeline::bind_group_layout(device, "virtual material", &entries)
}

/// Bilinear and clamped, no mips: the caches are read at level 0 only (the shader picks the
/// level by address and spreads anisotropic probes itself).
pub fn cache_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("virtual texture cache"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    })
}

/// The GPU side of one material's virtual texture: its caches, its page table and its
/// uniforms, which apply what its [`PagePolicy`] plans.
pub struct VirtualMaterial {
    pub name: String,
    /// Its texture id in the feedback, by which the frame hands it the pages it asked for.
    pub id: u32,
    policy: PagePolicy,
    caches: CacheTextures,
    table: PageTable,
    uniforms: VtUniforms,
    uniform_buffer: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    /// Bytes of the caches and the page table.
    gpu_bytes: u64,
}

/// The four physical caches in `MAPS` order, `slots_per_row` page slots a row.
struct CacheTextures {
    textures: Vec<wgpu::Texture>,
    /// Which maps stream; a constant map's cache was filled once.
    paged: [bool; 4],
    slots_per_row: u32,
}

/// The page table of every level, laid out in one texture.
struct PageTable {
    texture: wgpu::Texture,
    /// Where each level's table lies in the texture.
    origins: Vec<(u32, u32)>,
}

impl VtUniforms {
    /// The uniforms of a texture laid out as `layout`, whose page tables lie at
    /// `table_origins`, in caches of `cw` × `ch` texels holding `slots_per_row` slots a row.
    fn new(
        layout: &VtLayout,
        table_origins: &[(u32, u32)],
        (slots_per_row, cw, ch): (u32, u32, u32),
        (id, anisotropy): (u32, u16),
    ) -> Self {
        let mut table = [VtTableLevel { origin: [0; 2], pages: [0; 2] }; TABLE_LEVELS];
        for l in 0..layout.levels {
            let (x, y) = table_origins[l as usize];
            let (pw, ph) = layout.level_pages(l);
            table[l as usize] = VtTableLevel { origin: [x, y], pages: [pw, ph] };
        }
        VtUniforms {
            specular_color: SPECULAR_COLOR,
            lod_bias: 0.0,
            size: [layout.width, layout.height],
            levels: layout.levels,
            slots_per_row,
            cache_size: [cw as f32, ch as f32],
            clamp_edges: u32::from(layout.wrap == Wrap::Clamp),
            feedback_id: id,
            max_probes: u32::from(anisotropy.max(1)),
            _pad: [0; 3],
            table,
        }
    }
}

impl CacheTextures {
    /// `cw` × `ch` texels each; a constant map's cache is filled with its texel once and
    /// never streams.
    fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        (cw, ch, slots_per_row): (u32, u32, u32),
        constants: &[Option<[u8; 4]>; 4],
        has_16bit_norm: bool,
    ) -> Self {
        let textures = MAPS
            .iter()
            .enumerate()
            .map(|(m, &kind)| {
                let format = map_format(kind, has_16bit_norm);
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(&format!("vt {} cache", kind.label())),
                    size: wgpu::Extent3d { width: cw, height: ch, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                if let Some(c) = constants[m] {
                    let texel = &c[..bytes_per_texel(kind)];
                    let bytes: Vec<u8> = texel.iter().copied().cycle().take(texel.len() * (cw * ch) as usize).collect();
                    write_region(queue, &texture, (0, 0), (cw, ch), &gpu_bytes(format, &bytes), bytes_per_texel(kind));
                }
                texture
            })
            .collect();
        Self { textures, paged: constants.map(|c| c.is_none()), slots_per_row }
    }

    fn upload(&self, queue: &wgpu::Queue, slot: u32, data: &PageData) {
        let spr = self.slots_per_row;
        let origin = ((slot % spr) * PAGE_STORED, (slot / spr) * PAGE_STORED);
        for (m, texture) in self.textures.iter().enumerate() {
            if let (true, Some(bytes)) = (self.paged[m], &data.maps[m]) {
                let bytes = gpu_bytes(texture.format(), bytes);
                write_region(queue, texture, origin, (PAGE_STORED, PAGE_STORED), &bytes, bytes_per_texel(MAPS[m]));
            }
        }
    }
}

impl PageTable {
    fn new(device: &wgpu::Device, layout: &VtLayout) -> Self {
        let (origins, (tw, th)) = layout.table_layout();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("vt page table"),
            size: wgpu::Extent3d { width: tw, height: th, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Uint,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        Self { texture, origins }
    }

    /// Writes `rect` of its level from `entries` (that level's, row-major over `pw` pages a
    /// row). The GPU's texel: the slot's column and row in the cache (so the shader needs no
    /// integer division to find it) and the level of the page it holds.
    fn write(&self, queue: &wgpu::Queue, rect: DirtyRect, (entries, pw): (&[Entry], u32), slots_per_row: u32) {
        let texel = |e: &Entry| {
            (e.slot % slots_per_row)
                | ((e.slot / slots_per_row) << TABLE_SLOT_BITS)
                | (u32::from(e.level) << TABLE_LEVEL_SHIFT)
        };
        let DirtyRect { level, x0, y0, x1, y1 } = rect;
        let rows: Vec<u8> = (y0..y1)
            .flat_map(|y| {
                entries[(y * pw + x0) as usize..(y * pw + x1) as usize].iter().flat_map(|e| texel(e).to_le_bytes())
            })
            .collect();
        let (ox, oy) = self.origins[level as usize];
        write_region(queue, &self.texture, (ox + x0, oy + y0), (x1 - x0, y1 - y0), &rows, 4);
    }
}

/// A virtual material's bind group (material_vt.wgsl's group 1).
fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    uniforms: &wgpu::Buffer,
    (caches, page_table): (&[wgpu::Texture], &wgpu::Texture),
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    let views: Vec<wgpu::TextureView> = caches.iter().map(|t| t.create_view(&Default::default())).collect();
    let table_view = page_table.create_view(&Default::default());
    let mut resources = vec![uniforms.as_entire_binding()];
    resources.extend(views.iter().chain([&table_view]).map(wgpu::BindingResource::TextureView));
    resources.push(wgpu::BindingResource::Sampler(sampler));
    crate::render::base::pipeline::bind_group(device, "virtual material", layout, resources)
}

impl VirtualMaterial {
    /// Makes the feedback name this texture `id` instead of its own (a known fault that
    /// tests switch on, see `FeedbackFault::TextureIdZeroed`).
    pub fn set_feedback_id(&mut self, queue: &wgpu::Queue, id: u32) {
        self.uniforms.feedback_id = id;
        self.write_uniforms(queue);
    }

    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        bind_layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        source: Arc<dyn PageSource>,
        config: VtConfig,
        (id, anisotropy): (u32, u16),
        has_16bit_norm: bool,
    ) -> Result<Self> {
        let layout = source.layout().clone();
        if layout.levels as usize > TABLE_LEVELS {
            bail!("{}: {} levels, more than the page table holds ({TABLE_LEVELS})", source.describe(), layout.levels);
        }
        let slots_per_row = (f64::from(config.slots).sqrt().ceil() as u32).max(1);
        let (cw, ch) = (slots_per_row * PAGE_STORED, config.slots.div_ceil(slots_per_row) * PAGE_STORED);
        let max = device.limits().max_texture_dimension_2d;
        if cw > max || ch > max {
            bail!("a cache of {} slots needs {cw}×{ch} texels, more than this GPU's {max}", config.slots);
        }
        let (policy, pinned) = PagePolicy::new(source.clone(), config)?;
        let caches = CacheTextures::new(device, queue, (cw, ch, slots_per_row), &source.constants(), has_16bit_norm);
        let table = PageTable::new(device, &layout);
        let uniforms = VtUniforms::new(&layout, &table.origins, (slots_per_row, cw, ch), (id, anisotropy));
        let uniform_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vt uniforms"),
            size: std::mem::size_of::<VtUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = bind_group(device, bind_layout, &uniform_buffer, (&caches.textures, &table.texture), sampler);
        let table_size = table.texture.size();
        let gpu_bytes = MAPS.iter().map(|&k| u64::from(cw) * u64::from(ch) * bytes_per_texel(k) as u64).sum::<u64>()
            + u64::from(table_size.width) * u64::from(table_size.height) * 4;
        let vm = Self {
            name: source.describe(),
            id,
            policy,
            caches,
            table,
            uniforms,
            uniform_buffer,
            bind_group,
            gpu_bytes,
        };
        vm.write_uniforms(queue);
        vm.apply(queue, pinned);
        Ok(vm)
    }

    fn write_uniforms(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.uniform_buffer, 0, bytemuck::bytes_of(&self.uniforms));
    }

    /// Carries out what the policy planned: page uploads, page-table writes, the LOD bias.
    fn apply(&self, queue: &wgpu::Queue, plan: UploadPlan) {
        for (slot, data) in &plan.pages {
            self.caches.upload(queue, *slot, data);
        }
        for rect in plan.table {
            let level = u32::from(rect.level);
            let entries = (self.policy.level_entries(level), self.policy.layout().level_pages(level).0);
            self.table.write(queue, rect, entries, self.caches.slots_per_row);
        }
    }

    /// The counters of the policy, and the GPU bytes.
    pub fn stats(&self) -> VtStats {
        VtStats { gpu_bytes: self.gpu_bytes, ..self.policy.stats() }
    }

    /// Frames from request to upload of every page streamed so far.
    pub fn latencies(&self) -> &[u32] {
        self.policy.latencies()
    }

    /// The page table as a picture (see `Residency::table_image`), at most `max_width` wide.
    pub fn table_image(&self, max_width: u32) -> TableImage {
        self.policy.table_image(max_width)
    }

    /// The colour cache, for showing it as an image.
    pub fn color_cache_view(&self) -> wgpu::TextureView {
        self.caches.textures[0].create_view(&Default::default())
    }

    pub fn layout(&self) -> &VtLayout {
        self.policy.layout()
    }

    pub fn lod_bias(&self) -> f32 {
        self.uniforms.lod_bias
    }

    /// One frame's policy step after its feedback arrived (see [`PagePolicy::update`]), applied.
    pub fn update(&mut self, queue: &wgpu::Queue, wanted: Option<&HashMap<PageId, u32>>, wait: Option<Duration>) {
        let mut plan = self.policy.update(wanted, wait);
        if let Some(bias) = plan.lod_bias.take() {
            self.uniforms.lod_bias = bias;
            self.write_uniforms(queue);
        }
        self.apply(queue, plan);
    }

    /// Nothing missing in the last feedback and nothing on its way.
    pub fn settled(&self) -> bool {
        self.policy.settled()
    }
}

fn write_region(
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    at: (u32, u32),
    size: (u32, u32),
    bytes: &[u8],
    bpt: usize,
) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x: at.0, y: at.1, z: 0 },
            aspect: wgpu::TextureAspect::All,
        },
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(size.0 * bpt as u32),
            rows_per_image: Some(size.1),
        },
        wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
    );
}

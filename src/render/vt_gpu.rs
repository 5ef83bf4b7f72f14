//! The virtual texture on the GPU (shaders/material_vt.wgsl reads it): four physical caches
//! sharing one slot layout, the page table of every level laid out in one texture, and the
//! per-material driver that turns feedback into requests, finished pages into uploads, and
//! residency changes into page-table writes.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Result, bail};

use super::material_gpu::{gpu_bytes, map_format};
use super::uniforms::SPECULAR_COLOR;
use crate::vt::cache::{Entry, InsertError, Residency, TableImage, plan_requests};
use crate::vt::layout::{PAGE_STORED, PageId, VtLayout, Wrap};
use crate::vt::source::{MAPS, PageData, PageSource, bytes_per_texel};
use crate::vt::streamer::Streamer;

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
        }
    }
}

pub fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let v = wgpu::ShaderStages::VERTEX_FRAGMENT;
    let texture = |binding, sample_type| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: v,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    let float = wgpu::TextureSampleType::Float { filterable: true };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("virtual material"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: v,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            texture(1, float),
            texture(2, float),
            texture(3, float),
            texture(4, float),
            texture(5, wgpu::TextureSampleType::Uint),
            wgpu::BindGroupLayoutEntry {
                binding: 6,
                visibility: v,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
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
    /// Bytes of the caches and the page table.
    pub gpu_bytes: u64,
}

/// One material's virtual texture: residency, loader, and GPU resources.
pub struct VirtualMaterial {
    pub name: String,
    pub id: u32,
    layout: VtLayout,
    residency: Residency,
    streamer: Streamer,
    config: VtConfig,
    caches: Vec<wgpu::Texture>,
    /// Which maps stream; a constant map's cache was filled once.
    paged: [bool; 4],
    page_table: wgpu::Texture,
    table_origins: Vec<(u32, u32)>,
    uniforms: VtUniforms,
    uniform_buffer: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    slots_per_row: u32,
    frame: u64,
    /// Frames in a row the working set fitted in half the cache, for lowering the LOD bias.
    roomy_frames: u32,
    /// When each page in flight was first asked for, for fault latency.
    requested_at: HashMap<PageId, u64>,
    /// Frames from request to upload of every page streamed so far.
    pub latencies: Vec<u32>,
    pub stats: VtStats,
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

/// The four physical caches, `cw` × `ch` texels each, in `MAPS` order; a constant map's cache
/// is filled with its texel once and never streams.
fn create_caches(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    (cw, ch): (u32, u32),
    constants: &[Option<[u8; 4]>; 4],
    has_16bit_norm: bool,
) -> Vec<wgpu::Texture> {
    MAPS.iter()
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
        .collect()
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
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("virtual material"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&views[0]) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&views[1]) },
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&views[2]) },
            wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&views[3]) },
            wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&table_view) },
            wgpu::BindGroupEntry { binding: 6, resource: wgpu::BindingResource::Sampler(sampler) },
        ],
    })
}

impl VirtualMaterial {
    /// Makes the feedback name this texture `id` instead of its own (a known fault that
    /// tests switch on, see `FeedbackFault::TextureIdZeroed`).
    pub fn set_feedback_id(&mut self, queue: &wgpu::Queue, id: u32) {
        self.uniforms.feedback_id = id;
        queue.write_buffer(&self.uniform_buffer, 0, bytemuck::bytes_of(&self.uniforms));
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
        let (residency, pinned) = Residency::new(layout.clone(), config.slots, config.protect_frames)
            .map_err(|e| anyhow::anyhow!("{}: {e}", source.describe()))?;
        let slots_per_row = (f64::from(config.slots).sqrt().ceil() as u32).max(1);
        let rows = config.slots.div_ceil(slots_per_row);
        let (cw, ch) = (slots_per_row * PAGE_STORED, rows * PAGE_STORED);
        let max = device.limits().max_texture_dimension_2d;
        if cw > max || ch > max {
            bail!("a cache of {} slots needs {cw}×{ch} texels, more than this GPU's {max}", config.slots);
        }
        let constants = source.constants();
        let caches = create_caches(device, queue, (cw, ch), &constants, has_16bit_norm);
        let (table_origins, (tw, th)) = layout.table_layout();
        let page_table = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("vt page table"),
            size: wgpu::Extent3d { width: tw, height: th, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Uint,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let uniforms = VtUniforms::new(&layout, &table_origins, (slots_per_row, cw, ch), (id, anisotropy));
        let uniform_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vt uniforms"),
            size: std::mem::size_of::<VtUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&uniform_buffer, 0, bytemuck::bytes_of(&uniforms));
        let bind_group = bind_group(device, bind_layout, &uniform_buffer, (&caches, &page_table), sampler);
        let gpu_bytes = MAPS.iter().map(|&k| u64::from(cw) * u64::from(ch) * bytes_per_texel(k) as u64).sum::<u64>()
            + u64::from(tw) * u64::from(th) * 4;
        let streamer = Streamer::new(source.clone(), config.loader_threads);
        let mut vm = Self {
            name: source.describe(),
            id,
            layout,
            residency,
            streamer,
            config,
            caches,
            paged: constants.map(|c| c.is_none()),
            page_table,
            table_origins,
            uniforms,
            uniform_buffer,
            bind_group,
            slots_per_row,
            frame: 0,
            roomy_frames: 0,
            requested_at: HashMap::new(),
            latencies: Vec::new(),
            stats: VtStats { capacity: config.slots, gpu_bytes, ..Default::default() },
        };
        vm.pin(queue, source.as_ref(), pinned)?;
        Ok(vm)
    }

    /// The pinned coarsest levels load now, on this thread: every lookup must resolve from the
    /// first frame on.
    fn pin(&mut self, queue: &wgpu::Queue, source: &dyn PageSource, pinned: Vec<PageId>) -> Result<()> {
        for page in pinned {
            let data = source.page(page)?;
            let (slot, _) = self.residency.insert(page, 0).map_err(|e| anyhow::anyhow!("pinning {page:?}: {e:?}"))?;
            self.upload(queue, slot, &data);
        }
        self.residency.take_dirty();
        for l in 0..self.layout.levels {
            let (pw, ph) = self.layout.level_pages(l);
            self.write_table(queue, l, (0, 0, pw, ph));
        }
        self.stats.resident_pages = self.residency.resident_count();
        Ok(())
    }

    fn upload(&self, queue: &wgpu::Queue, slot: u32, data: &PageData) {
        let origin = ((slot % self.slots_per_row) * PAGE_STORED, (slot / self.slots_per_row) * PAGE_STORED);
        for (m, texture) in self.caches.iter().enumerate() {
            if let (true, Some(bytes)) = (self.paged[m], &data.maps[m]) {
                let bytes = gpu_bytes(texture.format(), bytes);
                write_region(queue, texture, origin, (PAGE_STORED, PAGE_STORED), &bytes, bytes_per_texel(MAPS[m]));
            }
        }
    }

    fn write_table(&self, queue: &wgpu::Queue, level: u32, (x0, y0, x1, y1): (u32, u32, u32, u32)) {
        let (pw, _) = self.layout.level_pages(level);
        let entries = self.residency.level_entries(level);
        // The GPU's texel: the slot's column and row in the cache (so the shader needs no
        // integer division to find it) and the level of the page it holds.
        let spr = self.slots_per_row;
        let texel = |e: &Entry| {
            (e.slot % spr) | ((e.slot / spr) << TABLE_SLOT_BITS) | (u32::from(e.level) << TABLE_LEVEL_SHIFT)
        };
        let rows: Vec<u8> = (y0..y1)
            .flat_map(|y| {
                entries[(y * pw + x0) as usize..(y * pw + x1) as usize].iter().flat_map(|e| texel(e).to_le_bytes())
            })
            .collect();
        let (ox, oy) = self.table_origins[level as usize];
        write_region(queue, &self.page_table, (ox + x0, oy + y0), (x1 - x0, y1 - y0), &rows, 4);
    }

    /// The page table as a picture (see [`Residency::table_image`]), at most `max_width` wide.
    pub fn table_image(&self, max_width: u32) -> TableImage {
        self.residency.table_image(max_width)
    }

    /// The colour cache, for showing it as an image.
    pub fn color_cache_view(&self) -> wgpu::TextureView {
        self.caches[0].create_view(&Default::default())
    }

    pub fn layout(&self) -> &VtLayout {
        &self.layout
    }

    pub fn lod_bias(&self) -> f32 {
        self.uniforms.lod_bias
    }

    /// One frame's bookkeeping after its feedback arrived (`wanted`: page → pixels, or `None`
    /// when no feedback came back this frame). With `wait`, blocks up to that long for pages in
    /// flight (headless settling); the viewer never waits.
    pub fn update(&mut self, queue: &wgpu::Queue, wanted: Option<&HashMap<PageId, u32>>, wait: Option<Duration>) {
        self.frame += 1;
        let frame = self.frame;
        if let Some(wanted) = wanted {
            // Ancestors count with their descendants: trilinear reads the level above, and a
            // resident parent is the best fallback while the page itself streams.
            let mut closure: HashMap<PageId, u32> = HashMap::new();
            for (&p, &n) in wanted {
                let mut page = Some(p);
                while let Some(q) = page.filter(|q| self.layout.contains(*q)) {
                    *closure.entry(q).or_default() += n;
                    page = q.parent();
                }
            }
            let mut hits = 0;
            for &p in closure.keys() {
                if self.residency.is_resident(p) {
                    self.residency.touch(p, frame);
                    hits += 1;
                }
            }
            let missing = plan_requests(&closure, &self.residency, usize::MAX);
            self.stats.faults_last_frame = missing.len();
            self.stats.faults_total += missing.len() as u64;
            self.stats.hit_rate = if closure.is_empty() { 1.0 } else { f64::from(hits) / closure.len() as f64 };
            let plan = &missing[..missing.len().min(self.config.requests_per_frame)];
            for p in self.streamer.replace_queue(plan) {
                self.requested_at.entry(p).or_insert(frame);
            }
            // A page dropped from the plan before a worker took it was never served.
            let streamer = &self.streamer;
            self.requested_at.retain(|p, _| streamer.is_waiting(*p));
            self.adjust_lod_bias(queue, closure.len());
        }
        let (mut uploads, mut bytes) = (0, 0);
        while uploads < self.config.uploads_per_frame && bytes < self.config.upload_bytes_per_frame {
            let Some((page, data)) = self.streamer.finished(1, wait.filter(|_| uploads == 0)).pop() else { break };
            let data = match data {
                Ok(d) => d,
                Err(e) => {
                    self.requested_at.remove(&page);
                    log::error!("{e:#}");
                    continue;
                }
            };
            match self.residency.insert(page, frame) {
                Ok((slot, evicted)) => {
                    self.stats.evictions_total += u64::from(evicted.is_some());
                    self.upload(queue, slot, &data);
                    uploads += 1;
                    bytes += data.maps.iter().flatten().map(Vec::len).sum::<usize>();
                    if let Some(at) = self.requested_at.remove(&page) {
                        self.latencies.push((frame - at) as u32);
                    }
                }
                // Everything is in use: the page is dropped and asked for again later, and the
                // LOD bias rises until the working set fits.
                Err(InsertError::CacheFull) | Err(InsertError::AlreadyResident) => {
                    self.requested_at.remove(&page);
                }
            }
        }
        for r in self.residency.take_dirty() {
            self.write_table(queue, u32::from(r.level), (r.x0, r.y0, r.x1, r.y1));
        }
        self.stats.uploads_last_frame = uploads;
        self.stats.uploads_total += uploads as u64;
        self.stats.resident_pages = self.residency.resident_count();
        self.stats.in_flight = self.streamer.in_flight();
        self.stats.lod_bias = self.lod_bias();
    }

    /// Raises the bias a level when the wanted pages fill 90 % of the cache, and lowers it
    /// after 30 frames below 45 %: the hysteresis keeps it from flickering between two levels.
    fn adjust_lod_bias(&mut self, queue: &wgpu::Queue, working_set: usize) {
        let capacity = self.config.slots as usize;
        let bias = self.lod_bias();
        let new = if working_set * 10 > capacity * 9 {
            self.roomy_frames = 0;
            (bias + 1.0).min(8.0)
        } else if working_set * 100 < capacity * 45 {
            self.roomy_frames += 1;
            if self.roomy_frames >= 30 && bias > 0.0 {
                self.roomy_frames = 0;
                bias - 1.0
            } else {
                bias
            }
        } else {
            self.roomy_frames = 0;
            bias
        };
        if new != bias {
            log::info!("{}: LOD bias {bias} → {new} ({working_set} pages wanted, {capacity} slots)", self.name);
            self.uniforms.lod_bias = new;
            queue.write_buffer(&self.uniform_buffer, 0, bytemuck::bytes_of(&self.uniforms));
        }
    }

    /// Nothing missing in the last feedback and nothing on its way.
    pub fn settled(&self) -> bool {
        self.stats.faults_last_frame == 0 && self.streamer.in_flight() == 0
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

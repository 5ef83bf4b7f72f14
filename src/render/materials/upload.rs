//! How a scene's materials reach the GPU, either way: as textures ([`GpuMaterial`]) or through
//! virtual textures ([`VirtualMaterial`]), with the layouts, sampler and adapter facts both need.

use std::sync::Arc;

use anyhow::Result;

use super::direct::{self, GpuMaterial};
use super::feedback::FeedbackFault;
use super::virtual_texture::{self, VirtualMaterial, VtConfig};
use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::vt::layout::Wrap;
use crate::vt::source::{MemorySource, PageSource};

/// The fewest cache slots a material gets when a scene's budget is shared out.
pub const MIN_MATERIAL_SLOTS: u32 = 16;

pub struct MaterialUploader {
    /// The direct material module's bind group (material_direct.wgsl's group 1).
    pub direct_layout: wgpu::BindGroupLayout,
    /// The virtual material module's (material_vt.wgsl's group 1).
    pub virtual_layout: wgpu::BindGroupLayout,
    cache_sampler: wgpu::Sampler,
    /// 1 (off) to 16: the virtual texture's own probes take it.
    anisotropy: u16,
    /// Heights keep 16 bits where the adapter filters R16Unorm.
    has_16bit_norm: bool,
    /// `FeedbackFault::TextureIdZeroed` is on.
    zero_feedback_ids: bool,
}

impl MaterialUploader {
    pub fn new(gpu: &GpuContext, anisotropy: u16, fault: Option<FeedbackFault>) -> Self {
        let device = &gpu.device;
        Self {
            direct_layout: direct::bind_group_layout(device),
            virtual_layout: virtual_texture::bind_group_layout(device),
            cache_sampler: virtual_texture::cache_sampler(device),
            anisotropy: anisotropy.clamp(1, 16),
            has_16bit_norm: gpu.has_feature(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM),
            zero_feedback_ids: fault == Some(FeedbackFault::TextureIdZeroed),
        }
    }

    /// Every material of `scene` as textures.
    pub fn direct(&self, gpu: &GpuContext, scene: &Scene) -> Vec<GpuMaterial> {
        let layout = &self.direct_layout;
        scene
            .materials
            .iter()
            .map(|m| GpuMaterial::new(&gpu.device, &gpu.queue, layout, m, self.has_16bit_norm))
            .collect()
    }

    /// Every material of `scene` through a virtual texture: from its own page source (a page
    /// file or the procedural rock) or paged from its decoded maps. `config.slots` is the
    /// scene's budget, shared out among its materials (each gets at least
    /// [`MIN_MATERIAL_SLOTS`]), so GPU memory stays fixed however many an OBJ brings.
    pub fn virtual_(&self, gpu: &GpuContext, scene: &Scene, config: VtConfig) -> Result<Vec<VirtualMaterial>> {
        let n = scene.materials.len().max(1) as u32;
        let config = VtConfig { slots: (config.slots / n).max(MIN_MATERIAL_SLOTS.min(config.slots)), ..config };
        if n > 1 {
            log::info!("virtual textures: {n} materials, {} cache slots each", config.slots);
        }
        let mut out = Vec::new();
        for (i, m) in scene.materials.iter().enumerate() {
            let source: Arc<dyn PageSource> = match &m.source {
                Some(s) => s.clone(),
                None => Arc::new(MemorySource::new(&m.name, m.maps(), Wrap::Repeat)?),
            };
            let mut vm = VirtualMaterial::new(
                &gpu.device,
                &gpu.queue,
                &self.virtual_layout,
                &self.cache_sampler,
                source,
                config,
                (i as u32, self.anisotropy),
                self.has_16bit_norm,
            )?;
            if self.zero_feedback_ids {
                vm.set_feedback_id(&gpu.queue, 0);
            }
            out.push(vm);
        }
        Ok(out)
    }
}

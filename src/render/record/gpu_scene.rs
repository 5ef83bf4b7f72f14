//! One scene's GPU resources, which every frame of that scene draws from.

use crate::render::base::mesh_gpu::GpuMesh;
use crate::render::materials::direct::GpuMaterial;
use crate::render::materials::virtual_texture::VirtualMaterial;
use crate::render::pipelines::pipeline_set::Variant;
use crate::render::pipelines::shaders::{Composition, MaterialVariant};
use crate::render::pipelines::techniques;
use crate::render::tess::displacement::DisplaceScene;
use crate::scene::Scene;
use crate::settings::{RenderSettings, SurfaceDetail};

/// One scene's GPU resources.
pub struct GpuScene {
    pub mesh: GpuMesh,
    /// The materials as textures; empty when the scene reads them through virtual textures.
    pub materials: Vec<GpuMaterial>,
    /// The materials as virtual textures (with `--vt on`), in the same order.
    pub virtual_materials: Vec<VirtualMaterial>,
    /// The first feedback copy drawn for this scene (earlier ones were another scene's).
    pub(in crate::render) feedback_since: u64,
    /// The displacement technique's per-scene data, or why this mesh cannot be displaced.
    pub displace: Result<DisplaceScene, String>,
    /// Per material, in order: its name and whether it has a height map.
    pub material_heights: Vec<(String, bool)>,
}

impl GpuScene {
    pub fn texture_bytes(&self) -> u64 {
        self.materials.iter().map(|m| m.bytes).sum::<u64>()
            + self.virtual_materials.iter().map(|m| m.stats().gpu_bytes).sum::<u64>()
    }

    pub fn is_virtual(&self) -> bool {
        !self.virtual_materials.is_empty()
    }

    /// What the log and the panel say when `detail` cannot be drawn as asked on some material
    /// (`techniques::fallback_note`).
    pub fn fallback_note(&self, detail: SurfaceDetail) -> Option<String> {
        techniques::fallback_note(detail, self.material_heights.iter().map(|(n, h)| (n.as_str(), *h)))
    }

    /// The pipelines this scene draws with under `settings`.
    pub(in crate::render) fn variant(&self, settings: &RenderSettings) -> Variant {
        let material = if self.is_virtual() { MaterialVariant::Virtual } else { MaterialVariant::Direct };
        let composition = Composition { material, lighting: settings.lighting };
        let specialised = match material {
            MaterialVariant::Direct => settings.lod_bias != 0.0,
            MaterialVariant::Virtual => settings.vt_debug != crate::settings::VtDebug::Off,
        };
        Variant { composition, specialised }
    }

    pub(in crate::render) fn material_group(&self, m: usize) -> &wgpu::BindGroup {
        match self.virtual_materials.get(m) {
            Some(v) => &v.bind_group,
            None => &self.materials[m].bind_group,
        }
    }

    /// Whether every virtual texture has what its last feedback asked for.
    pub fn virtual_textures_settled(&self) -> bool {
        self.virtual_materials.iter().all(VirtualMaterial::settled)
    }
}

/// Each material's name and whether it has a height map, for `GpuScene::material_heights`.
pub(in crate::render) fn material_heights(scene: &Scene) -> Vec<(String, bool)> {
    scene.materials.iter().map(|m| (m.name.clone(), m.has_height)).collect()
}

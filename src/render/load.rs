//! A scene from its spec to the GPU: the one path `render`, the viewer (at start and from the
//! panel), the soak and the tests take, so that they refuse the same scenes the same way.

use anyhow::{Result, bail};

use super::materials::virtual_texture::VtConfig;
use super::record::gpu_scene::GpuScene;
use super::renderer::{Renderer, RendererConfig};
use crate::gpu::GpuContext;
use crate::scene::{Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail};

/// What a front end (the viewer, `tessera render`) is asked to draw, and how: the command line
/// makes one from its options, a test from its own.
#[derive(Clone, Debug)]
pub struct SceneSetup {
    pub spec: SceneSpec,
    pub settings: RenderSettings,
    /// Virtual texture settings, or `None` for plain textures.
    pub vt: Option<VtConfig>,
    /// The window's or the image's size.
    pub width: u32,
    pub height: u32,
    /// The renderer's settings; its colour format is the front end's to set
    /// ([`SceneSetup::renderer_config`]).
    pub renderer: RendererConfig,
    /// Compare mode's right side and divider, where the frame starts split.
    pub compare: Option<super::record::compare::SplitChoice>,
    /// The wgpu backend to draw with.
    pub backend: crate::gpu::Backend,
}

impl SceneSetup {
    /// The renderer's settings for frames of `format`.
    pub fn renderer_config(&self, format: wgpu::TextureFormat) -> RendererConfig {
        RendererConfig { color_format: format, ..self.renderer.clone() }
    }
}

/// Refuses a material that exists only as pages without the virtual texture, and, where a
/// technique's `detail` is given, one the mesh cannot feed (normal mapping needs UVs). The viewer gives
/// none: it switches to Blinn-Phong instead.
pub fn check_scene_fits(scene: &Scene, detail: Option<SurfaceDetail>, virtual_textures: bool) -> Result<()> {
    if let Some(m) = scene.materials.iter().find(|m| m.virtual_only && !virtual_textures) {
        bail!("material {}: it exists only as a virtual texture; turn the virtual texture on (--vt on)", m.name);
    }
    if let Some(t) = detail.map(super::pipelines::techniques::info).filter(|t| !scene.mesh.has_uvs && t.needs_uvs) {
        bail!(
            "{}: the model has no texture coordinates (OBJ vt lines, glTF TEXCOORD_0), which {} needs; use --technique blinn-phong",
            scene.mesh.source.display(),
            t.name
        );
    }
    Ok(())
}

/// Uploads `scene`, through virtual textures when `vt` is set.
pub fn upload_scene(gpu: &GpuContext, renderer: &Renderer, scene: &Scene, vt: Option<VtConfig>) -> Result<GpuScene> {
    match vt {
        Some(config) => renderer.upload_scene_virtual(gpu, scene, config),
        None => Ok(renderer.upload_scene(gpu, scene)),
    }
}

/// Loads `spec`, checks it as [`check_scene_fits`] does, and uploads it.
pub fn load_scene(
    gpu: &GpuContext,
    renderer: &Renderer,
    spec: &SceneSpec,
    vt: Option<VtConfig>,
    detail: Option<SurfaceDetail>,
) -> Result<(Scene, GpuScene)> {
    let scene = Scene::load(spec)?;
    check_scene_fits(&scene, detail, vt.is_some())?;
    let gpu_scene = upload_scene(gpu, renderer, &scene, vt)?;
    Ok((scene, gpu_scene))
}

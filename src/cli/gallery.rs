//! `tessera gallery`'s options.

use std::path::PathBuf;

use clap::Args;

use super::values::*;
use crate::scene::{ModelChoice, SceneSpec};
use crate::settings::RenderSettings;

/// The gallery's field of view.
const GALLERY_FOV_DEG: f32 = 38.0;
/// The cube's view in the gallery, from near its side and just above its top: both faces
/// grazed, where the techniques differ most (head-on, their small cells look alike).
const GRAZING_VIEW: ([f32; 3], [f32; 3]) = ([2.6, 1.2, 0.8], [0.0, 0.5, 0.0]);

#[derive(Args, Debug, Clone)]
pub struct GalleryArgs {
    /// A bundled model (terrain, cube, cylinder, sphere), an OBJ file or a glTF file.
    #[arg(long, default_value = "cube", value_parser = parse_model, value_name = "NAME|PATH")]
    pub model: String,
    /// A bundled material, a folder of maps or a page file, as `--material` takes them
    /// elsewhere (generated materials need `--vt on`).
    #[arg(long, default_value = "bricks", value_name = "NAME|DIR|FILE.tvt")]
    pub material: String,
    /// Each cell's width in pixels.
    #[arg(long, default_value_t = 192, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub cell_width: u32,
    /// Each cell's height in pixels.
    #[arg(long, default_value_t = 144, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub cell_height: u32,
    /// Read the material through the virtual texture, or straight from textures.
    #[arg(long, value_enum, default_value_t = OnOff::Off)]
    pub vt: OnOff,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
}

impl GalleryArgs {
    pub fn options(&self) -> crate::gallery::GalleryOptions {
        let model = ModelChoice::parse(&self.model);
        let settings = RenderSettings {
            tess_mode: crate::settings::TessMode::Adaptive,
            displace_ratio: model.own_displace_ratio().unwrap_or(crate::settings::DEFAULT_DISPLACE_RATIO),
            ..Default::default()
        };
        let setup = crate::render::load::SceneSetup {
            spec: SceneSpec { model: model.clone(), material: Some(self.material.clone()), ..Default::default() },
            settings,
            vt: (self.vt == OnOff::On).then(crate::render::materials::virtual_texture::VtConfig::default),
            width: self.cell_width,
            height: self.cell_height,
            renderer: crate::render::RendererConfig::new(crate::render::HEADLESS_FORMAT),
            compare: None,
            backend: crate::gpu::Backend::Auto,
        };
        // Narrower than the viewer's 50°, so that the model fills its small cell.
        let mut camera = match model {
            ModelChoice::Builtin(crate::assets::models::BuiltinModel::Cube) => {
                let (eye, target) = GRAZING_VIEW;
                crate::scene::camera::Camera::looking_at(eye.into(), target.into(), 50f32.to_radians())
            }
            _ => model.default_camera(),
        };
        camera.set_fov_deg(GALLERY_FOV_DEG);
        crate::gallery::GalleryOptions { setup, camera, out: self.out.clone(), force: self.force }
    }
}

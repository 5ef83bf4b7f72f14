//! `tessera render`'s options.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::scene_args::SceneArgs;
use super::values::*;
use crate::scene::ModelChoice;
use crate::scene::camera::Camera;

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Also write what the frame did as JSON (triangles, technique, adapter, size, timings).
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Camera position (default 1.9,1.6,3.6: the model from the front, right and above; for
    /// the terrain 0,0.42,1.3, above its near edge).
    // A value may start with a minus sign that no number stands alone after (`-1.5,-0.8,1.2`).
    #[arg(long, value_parser = parse_point, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub camera: Option<[f32; 3]>,
    /// The point the camera looks at (default the origin, the model's centre; for the terrain
    /// 0,0,-0.35, across it).
    #[arg(long, value_parser = parse_point, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_at: Option<[f32; 3]>,
    /// Vertical field of view in degrees, 1..=170 (default 50).
    #[arg(long, value_parser = parse_fov, value_name = "DEG")]
    pub fov: Option<f32>,
}

impl RenderArgs {
    pub fn options(&self) -> Result<crate::headless::RenderOptions> {
        Ok(crate::headless::RenderOptions {
            setup: self.scene.setup(),
            out: self.out.clone(),
            stats: self.stats.clone(),
            force: self.force,
            camera: self.camera()?,
        })
    }

    /// The model's default camera, moved by whichever of `--camera`, `--look-at` and `--fov`
    /// are given.
    fn camera(&self) -> Result<Camera> {
        let model = ModelChoice::parse(&self.scene.model);
        let (default_position, default_target) = model.default_view();
        let default = model.default_camera();
        let position = self.camera.map_or(default_position, glam::Vec3::from);
        let target = self.look_at.map_or(default_target, glam::Vec3::from);
        if (target - position).length() < 1e-6 {
            bail!("--camera and --look-at: the camera cannot look at its own position ({position})");
        }
        let fov = self.fov.map_or(default.fov_y, f32::to_radians);
        Ok(Camera::looking_at(position, target, fov))
    }
}

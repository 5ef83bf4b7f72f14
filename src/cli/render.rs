//! `tessera render`'s options.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::scene_args::SceneArgs;
use super::values::*;
use crate::scene::ModelChoice;
use crate::scene::camera::Camera;
use crate::scene::path::CameraPath;

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The PNG to write; with --path, the folder the numbered frames go into.
    #[arg(long, value_name = "FILE.png|DIR")]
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
    /// Render every frame of a camera path instead of one view: `fly-through` (the bundled
    /// flight over the default scene) or a JSON file the viewer recorded (`R`). The frames go
    /// into the folder --out names, as frame-0000.png, frame-0001.png, ...
    #[arg(long, value_name = "fly-through|FILE.json", conflicts_with_all = ["camera", "look_at", "fov", "stats"])]
    pub path: Option<String>,
    /// With --path: frames a second, resampled between the path's own frames (default: one
    /// picture per recorded frame).
    #[arg(long, value_parser = parse_frame_rate, value_name = "N", requires = "path")]
    pub fps: Option<f32>,
    /// Print the frame's mean FLIP over the model against `truth` (displacement at uniform
    /// level 64, drawn at twice the size and box-filtered down, as `bench --techniques` holds
    /// every technique to) or against a PNG of the frame's size.
    #[arg(long, value_name = "truth|FILE.png", conflicts_with_all = ["path", "compare"])]
    pub flip_against: Option<PathBuf>,
    /// With --flip-against: write the FLIP map (magma: black none, yellow most) here.
    #[arg(long, value_name = "FILE.png", requires = "flip_against")]
    pub flip_map: Option<PathBuf>,
}

fn parse_frame_rate(s: &str) -> Result<f32, String> {
    parse_in(s, 0.01, 1000.0)
}

impl RenderArgs {
    /// Renders what the options ask: one frame, or with --path every frame of a path.
    pub fn run(&self) -> Result<()> {
        match &self.path {
            None => crate::headless::run_render(&self.options()?).map(|_| ()),
            Some(path) => {
                let cameras = CameraPath::load(path)?.cameras(self.fps);
                crate::headless::run_render_path(&self.scene.setup(), &cameras, &self.out, self.force).map(|_| ())
            }
        }
    }

    pub fn options(&self) -> Result<crate::headless::RenderOptions> {
        Ok(crate::headless::RenderOptions {
            setup: self.scene.setup(),
            out: self.out.clone(),
            stats: self.stats.clone(),
            force: self.force,
            camera: self.camera()?,
            flip_against: self.flip_against.as_ref().map(|p| match p.to_str() {
                Some("truth") => crate::headless::FlipAgainst::Truth,
                _ => crate::headless::FlipAgainst::Image(p.clone()),
            }),
            flip_map: self.flip_map.clone(),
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

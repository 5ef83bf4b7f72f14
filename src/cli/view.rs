//! `tessera view`'s options (the default command).

use std::path::PathBuf;

use clap::Args;

use super::scene_args::SceneArgs;

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Run this many frames, then exit (for scripted runs; see --screenshot).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// With --frames: save the last frame (panel included) to this PNG.
    #[arg(long, value_name = "FILE.png", requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Overwrite an existing --screenshot file.
    #[arg(long)]
    pub force: bool,
    /// Start with the panel hidden (F1 toggles it).
    #[arg(long)]
    pub no_panel: bool,
    /// Start with the error view on (T toggles it): the FLIP map against the geometric truth,
    /// once the camera stops.
    #[arg(long)]
    pub error_view: bool,
    /// Keep the frame time near this many milliseconds: frames over it coarsen adaptive
    /// tessellation (pixels a segment up to 16, then its triangle budget), and the detail
    /// comes back as frames have room; 0 turns it off.
    #[arg(long, default_value_t = 100.0, value_parser = parse_frame_target, value_name = "MS")]
    pub frame_target_ms: f32,
}

fn parse_frame_target(s: &str) -> Result<f32, String> {
    super::values::parse_in(s, 0.0, 10_000.0)
}

impl ViewArgs {
    pub fn options(&self) -> crate::app::ViewerOptions {
        crate::app::ViewerOptions {
            setup: self.scene.setup(),
            frames: self.frames,
            screenshot: self.screenshot.clone(),
            force: self.force,
            no_panel: self.no_panel,
            error_view: self.error_view,
            frame_target_ms: self.frame_target_ms,
        }
    }
}

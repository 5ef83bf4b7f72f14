//! `tessera bench`'s options.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::values::{ShadingArg, parse_technique};
use crate::assets::models::BuiltinModel;
use crate::settings::SurfaceDetail;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Frames per run (the thesis: 10240).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    /// Runs per case, averaged (the thesis: 10).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: Option<u32>,
    /// A fast pass: 1 frame, 1 run, 320×180.
    #[arg(long)]
    pub quick: bool,
    /// Frame width (default 640, or 320 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub width: Option<u32>,
    /// Frame height (default 360, or 180 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub height: Option<u32>,
    /// MSAA samples wanted.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub msaa: u32,
    /// Most anisotropic filtering taps (1: trilinear only), for both direct and virtual
    /// textures.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u16).range(1..=16))]
    pub anisotropy: u16,
    /// Write the results as JSON here.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json or --plot file.
    #[arg(long)]
    pub force: bool,
    /// Table 7.1 through the virtual texture (`on`, the default) or plain textures (`off`);
    /// `--vt` alone (or `compare`) instead runs virtual against direct textures on the same
    /// scenes, and a fly-through over the procedural rock (fault latency, uploads, hit rate).
    #[arg(long, value_enum, num_args = 0..=1, default_value_t = BenchVtArg::On, default_missing_value = "compare")]
    pub vt: BenchVtArg,
    /// Only these models' rows of Table 7.1 (comma-separated; default: all three).
    #[arg(long, value_delimiter = ',', value_parser = parse_builtin_model)]
    pub models: Vec<BuiltinModel>,
    /// How Table 7.1's displaced rows are shaded: forward, visibility, or auto (the visibility
    /// buffer where triangles average 2 pixels or less, as the viewer and `render` choose).
    /// --adaptive measures both paths.
    #[arg(long, value_enum, default_value_t = ShadingArg::Auto, conflicts_with_all = ["adaptive", "techniques"])]
    pub shading: ShadingArg,
    /// Instead of Table 7.1: adaptive tessellation at several target pixels per segment
    /// against uniform levels 16 and 64 and normal mapping (triangles, time, GPU time per
    /// pass, and FLIP against uniform 64 at twice the size), on the sphere and the cylinder
    /// unless --models says otherwise.
    #[arg(long, conflicts_with = "vt")]
    pub adaptive: bool,
    /// Instead of Table 7.1: every surface-detail technique with Blinn-Phong lighting (ms per
    /// frame, fps relative to normal mapping, and FLIP against displacement at uniform level
    /// 64 at twice the size), on the sphere and the cylinder unless --models says otherwise.
    #[arg(long, conflicts_with_all = ["vt", "adaptive"])]
    pub techniques: bool,
    /// With --techniques: also draw quality against cost as a scatter plot (PNG), one labelled
    /// point per technique and model.
    #[arg(long, value_name = "FILE.png", requires = "techniques")]
    pub plot: Option<PathBuf>,
    /// Instead of one table: every mode in turn (Table 7.1 with its adaptive row, --adaptive,
    /// --vt, --techniques), each as it runs alone, written into this folder as Markdown and
    /// JSON with the adapter's name, features and limits (report.md, report.json, and a pair
    /// per mode). An existing folder needs --force.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["adaptive", "techniques", "json", "plot"])]
    pub report: Option<PathBuf>,
    /// Instead of Table 7.1: fly the default scene (the terrain through the virtual texture)
    /// along this camera path, `fly-through` (the bundled one, which --adaptive times) or a
    /// JSON file the viewer recorded (`R`), and time each frame.
    #[arg(long, value_name = "fly-through|FILE.json", conflicts_with_all = ["adaptive", "techniques", "report", "vt", "models", "shading"])]
    pub path: Option<String>,
    /// With --path: the technique flown (default: displacement, the default scene's).
    #[arg(long, value_parser = parse_technique, value_name = "NAME", requires = "path")]
    pub technique: Option<SurfaceDetail>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchVtArg {
    On,
    Off,
    Compare,
}

fn parse_builtin_model(s: &str) -> Result<BuiltinModel, String> {
    BuiltinModel::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = BuiltinModel::ALL.iter().map(|m| m.name()).collect();
        format!("'{s}' is not a bundled model ({})", names.join(", "))
    })
}

impl BenchArgs {
    pub fn options(&self) -> crate::bench::BenchOptions {
        use crate::bench::BenchVt;
        crate::bench::BenchOptions {
            frames: self.frames,
            runs: self.runs,
            quick: self.quick,
            width: self.width,
            height: self.height,
            msaa: self.msaa,
            anisotropy: self.anisotropy,
            json: self.json.clone(),
            force: self.force,
            vt: match self.vt {
                BenchVtArg::On => BenchVt::On,
                BenchVtArg::Off => BenchVt::Off,
                BenchVtArg::Compare => BenchVt::Compare,
            },
            models: self.models.clone(),
            shading: self.shading.into(),
            adaptive: self.adaptive,
            techniques: self.techniques,
            report: self.report.clone(),
            plot: self.plot.clone(),
            path: self.path.clone(),
            path_technique: self.technique.unwrap_or(SurfaceDetail::Displacement),
        }
    }
}

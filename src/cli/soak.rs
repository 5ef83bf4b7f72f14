//! `tessera soak`'s options, and the run.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use crate::output::refuse_overwrite;

#[derive(Args, Debug, Clone)]
pub struct SoakArgs {
    /// Frames to render.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: u64,
    /// Seed of the path: equal seeds follow equal paths.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Shortest side of the offscreen target, which is resized every few frames.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub min_size: u32,
    /// Longest side of the offscreen target.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub max_size: u32,
    /// Virtual texture cache slots of each scene.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(2..=65536))]
    pub vt_slots: u32,
    /// MSAA samples wanted.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub msaa: u32,
    /// The most triangles a displaced frame may generate: the tessellation level is lowered
    /// on the meshes that would exceed it (the sphere stops at level 8 by default).
    #[arg(long, default_value_t = 500_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_triangles: u64,
    /// Shaders to start from instead of the built-in ones. They are copied into a temporary
    /// folder, where the broken edit is made; this folder is never written.
    #[arg(long, value_name = "DIR")]
    pub shader_dir: Option<PathBuf>,
    /// Also write the report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json file.
    #[arg(long)]
    pub force: bool,
    /// Leak memory or device objects every frame: the memory check's negative control.
    #[arg(long, value_enum, hide = true)]
    pub leak: Option<LeakArg>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LeakArg {
    Bytes,
    Objects,
}

impl SoakArgs {
    /// Runs the soak, prints its report (and writes it with --json), and fails if it failed.
    pub fn run(&self) -> Result<()> {
        if let Some(path) = &self.json {
            refuse_overwrite(path, self.force)?;
        }
        let config = crate::soak::SoakConfig {
            frames: self.frames,
            seed: self.seed,
            min_size: self.min_size,
            max_size: self.max_size,
            vt_slots: self.vt_slots,
            msaa: self.msaa,
            max_triangles: self.max_triangles,
            shader_dir: self.shader_dir.clone(),
            leak: self.leak.map(|l| match l {
                LeakArg::Bytes => crate::soak::Leak::Bytes,
                LeakArg::Objects => crate::soak::Leak::Objects,
            }),
        };
        let report = crate::soak::run(&config)?;
        print!("{}", report.summary());
        if let Some(path) = &self.json {
            let json = serde_json::to_string_pretty(&report)?;
            std::fs::write(path, json + "\n").map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
        }
        let failures = report.failures();
        if !failures.is_empty() {
            bail!("soak failed: {}", failures.join("; "));
        }
        Ok(())
    }
}

//! `tessera pattern`'s options, and the run.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::values::*;
use crate::output::refuse_overwrite;

#[derive(Args, Debug)]
pub struct PatternArgs {
    /// The inner level, 1..=64.
    #[arg(long, value_parser = parse_tess_level, value_name = "LEVEL")]
    pub inner: f32,
    /// The three outer levels, 1..=64 each; outer level i is the edge opposite corner i.
    #[arg(long, value_parser = parse_outer_levels, value_name = "A,B,C")]
    pub outer: OuterLevels,
    #[arg(long, value_enum, default_value_t = SpacingArg::Equal)]
    pub spacing: SpacingArg,
    /// Also draw the patch as SVG into this file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Overwrite an existing --svg file.
    #[arg(long)]
    pub force: bool,
}

/// `--outer A,B,C`.
#[derive(Clone, Copy, Debug)]
pub struct OuterLevels([f32; 3]);

fn parse_outer_levels(s: &str) -> Result<OuterLevels, String> {
    parse_three(s, "levels, not 3", parse_tess_level).map(OuterLevels)
}

impl PatternArgs {
    pub fn run(&self) -> Result<()> {
        use crate::tess::general::{TessLevels, tessellate};
        if let Some(path) = &self.svg {
            crate::output::check_output_path(path)?;
            refuse_overwrite(path, self.force)?;
        }
        let spacing = self.spacing.into();
        let [a, b, c] = self.outer.0;
        let pattern = tessellate(TessLevels { outer: self.outer.0, inner: self.inner }, spacing);
        let title = format!("{}, outer {a}, {b}, {c}, inner {}", spacing.glsl(), self.inner);
        println!("{title}: {} points, {} triangles", pattern.points.len(), pattern.triangles.len());
        if let Some(path) = &self.svg {
            std::fs::write(path, crate::tess::figure::svg(&pattern, &title))
                .with_context(|| format!("{}: cannot write", path.display()))?;
            println!("wrote {}", path.display());
        }
        Ok(())
    }
}

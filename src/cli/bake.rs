//! `tessera bake`'s options.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct BakeArgs {
    /// An image (it becomes the colour map; PNG and TIFF stream in strips), a material folder
    /// or bundled material name, `procedural:SIZE` for the procedural rock at SIZE² texels, or
    /// with --tiles a folder of tiles.
    #[arg(value_name = "IMAGE|DIR|NAME|procedural:SIZE")]
    pub input: String,
    /// INPUT is a folder of tiles in a grid, named by row and column (r0_c0.png, 0_1.png,
    /// x1_y0.png), baked as one image.
    #[arg(long)]
    pub tiles: bool,
    /// The page file to write.
    #[arg(long, value_name = "NAME.tvt")]
    pub out: PathBuf,
    /// Overwrite an existing page file.
    #[arg(long)]
    pub force: bool,
    /// What the borders of edge pages show: the opposite edge (tiling materials) or the edge
    /// texel.
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// The most memory the bake may hold, in GiB: an image streams in strips within it (its
    /// decoder's buffers too); a material folder is decoded whole within it.
    #[arg(long, default_value_t = 1.0, value_parser = parse_memory)]
    pub max_memory: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WrapArg {
    Repeat,
    Clamp,
}

fn parse_memory(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= 1024.0 { Ok(v) } else { Err(format!("{v} is not in (0, 1024] GiB")) }
}

impl BakeArgs {
    pub fn options(&self) -> crate::bake::BakeOptions {
        crate::bake::BakeOptions {
            input: self.input.clone(),
            tiles: self.tiles,
            out: self.out.clone(),
            force: self.force,
            wrap: match self.wrap {
                WrapArg::Repeat => crate::vt::layout::Wrap::Repeat,
                WrapArg::Clamp => crate::vt::layout::Wrap::Clamp,
            },
            max_memory: self.max_memory,
        }
    }
}

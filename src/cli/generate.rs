//! `tessera gen-assets` and `tessera gen-image`'s options.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct GenAssetsArgs {
    /// Folder to write `models/` and `materials/` into.
    #[arg(long, default_value = "assets")]
    pub out: PathBuf,
    /// Material texture size in texels (the thesis' 1024).
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub size: u32,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug, Clone)]
pub struct GenImageArgs {
    /// Width × height in texels, such as 65536x32768.
    #[arg(value_name = "WxH", value_parser = parse_image_size)]
    pub size: (u32, u32),
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

fn parse_image_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(|| format!("'{s}' is not WxH"))?;
    let side = |t: &str| match t.trim().parse::<u32>() {
        Ok(v) if (1..=1 << 20).contains(&v) => Ok(v),
        _ => Err(format!("'{t}' is not a side of 1 to 1048576 texels")),
    };
    Ok((side(w)?, side(h)?))
}

impl GenImageArgs {
    pub fn run(&self) -> anyhow::Result<()> {
        let (w, h) = self.size;
        let bar = indicatif::ProgressBar::new(u64::from(h));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows, {elapsed} elapsed, {eta} left")
                .map_err(|e| anyhow::anyhow!("progress bar: {e}"))?,
        );
        let result = crate::assets::big_image::write_png(&self.out, w, h, self.force, |y| {
            if y % 256 == 0 || y == h {
                bar.set_position(u64::from(y));
            }
        });
        bar.finish_and_clear();
        result?;
        println!("wrote {} ({w}×{h})", self.out.display());
        Ok(())
    }
}

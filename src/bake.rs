//! `tessera bake`: an image, a material folder (or bundled name) or the procedural rock into a
//! `.tvt` page file, with a progress bar.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

use crate::output::refuse_overwrite;
use crate::scene::material::MaterialSpec;
use crate::vt::layout::Wrap;
use crate::vt::page_file;
use crate::vt::source::{MemorySource, PageSource};

/// What `tessera bake` does: `input` into the page file `out`.
#[derive(Debug, Clone)]
pub struct BakeOptions {
    /// An image (it becomes the colour map), a material folder or bundled material name, or
    /// `procedural:SIZE` for the procedural rock at SIZE² texels.
    pub input: String,
    pub out: PathBuf,
    /// Overwrite an existing page file.
    pub force: bool,
    /// What the borders of edge pages show.
    pub wrap: Wrap,
    /// Refuse inputs whose decoded maps would need more memory than this (GiB).
    pub max_memory: f64,
}

/// Bytes the decoded maps of a `w` × `h` image take while baking: RGBA8 plus its mips, and
/// the decoder's own copy.
fn decoded_bytes(w: u32, h: u32) -> f64 {
    f64::from(w) * f64::from(h) * 4.0 * (4.0 / 3.0 + 1.0)
}

fn check_image(path: &Path, max_gib: f64) -> Result<()> {
    let (w, h) = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| anyhow!("{}: cannot open image: {e}", path.display()))?
        .into_dimensions()
        .map_err(|e| anyhow!("{}: cannot read the image's size: {e}", path.display()))?;
    let need = decoded_bytes(w, h) / f64::from(1u32 << 30);
    if need > max_gib {
        bail!(
            "{}: a {w}×{h} image needs about {need:.1} GiB to bake in memory, more than --max-memory {max_gib} GiB; split it into smaller images or raise the limit",
            path.display()
        );
    }
    Ok(())
}

/// The source `input` names.
pub fn source_for(input: &str, wrap: Wrap, max_gib: f64) -> Result<Box<dyn PageSource>> {
    if input.contains(':')
        && let Some(generated) = crate::vt::Generated::parse(input)
    {
        return generated?.bake_source(wrap);
    }
    let path = Path::new(input);
    let spec = if path.is_file() {
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| input.into());
        MaterialSpec { name, color: Some(path.to_path_buf()), ..Default::default() }
    } else {
        MaterialSpec::resolve(input)?
    };
    for p in [&spec.color, &spec.normal, &spec.specular, &spec.height].into_iter().flatten() {
        check_image(p, max_gib)?;
    }
    let material = spec.load()?;
    Ok(Box::new(MemorySource::new(&material.name, material.maps(), wrap)?))
}

pub fn run(args: &BakeOptions) -> Result<()> {
    refuse_overwrite(&args.out, args.force)?;
    let source = source_for(&args.input, args.wrap, args.max_memory)?;
    let layout = source.layout();
    let pages = layout.page_count();
    eprintln!(
        "baking {} into {}: {} levels, {pages} pages of each map",
        source.describe(),
        args.out.display(),
        layout.levels
    );
    let bar = indicatif::ProgressBar::new(pages);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} pages, {elapsed} elapsed, {eta} left")
            .map_err(|e| anyhow!("progress bar: {e}"))?,
    );
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let result = page_file::write(source.as_ref(), &args.out, threads, |n| bar.inc(n));
    bar.finish_and_clear();
    result?;
    let bytes = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    println!("wrote {} ({pages} pages, {:.1} MiB)", args.out.display(), bytes as f64 / f64::from(1u32 << 20));
    Ok(())
}

//! `tessera bake`: an image, a folder of tiles, a material folder (or bundled name) or a
//! generated material into a `.tvt` page file, with a progress bar.
//!
//! One image, or a folder of tiles, streams: rows are decoded a strip at a time
//! (`rows.rs`) and cut into pages level by level as they come (`pyramid.rs`), so memory is set
//! by the image's width and `--max-memory`, not by its size. A material folder is decoded whole
//! (its maps share one layout), within `--max-memory`.

pub mod pyramid;
pub mod rows;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, anyhow, bail};

use crate::output::refuse_overwrite;
use crate::scene::material::{DEFAULT_SPECULAR, FLAT_NORMAL, MaterialSpec};
use crate::vt::layout::{PageId, VtLayout, Wrap};
use crate::vt::page_file::{self, PageWriter};
use crate::vt::source::{MemorySource, PageData, PageSource};
use pyramid::{PageSink, Pyramid};
use rows::RowSource;

/// What `tessera bake` does: `input` into the page file `out`.
#[derive(Debug, Clone)]
pub struct BakeOptions {
    /// An image (it becomes the colour map), a material folder or bundled material name, or
    /// `procedural:SIZE` for the procedural rock at SIZE² texels; with `tiles`, a folder of
    /// tiles.
    pub input: String,
    /// `input` is a folder of tiles in a grid (`rows::TileGrid`).
    pub tiles: bool,
    pub out: PathBuf,
    /// Overwrite an existing page file.
    pub force: bool,
    /// What the borders of edge pages show.
    pub wrap: Wrap,
    /// The most memory the bake may hold (GiB): strips, the decoder's buffers, a material
    /// decoded whole.
    pub max_memory: f64,
}

fn gib(v: f64) -> u64 {
    (v * f64::from(1u32 << 30)) as u64
}

/// Bytes the decoded maps of a `w` × `h` image take while baking: RGBA8 plus its mips, and
/// the decoder's own copy.
fn decoded_bytes(w: u32, h: u32) -> f64 {
    f64::from(w) * f64::from(h) * 4.0 * (4.0 / 3.0 + 1.0)
}

fn check_image(path: &Path, max_gib: f64) -> Result<()> {
    let (w, h) = rows::image_size(path)?;
    let need = decoded_bytes(w, h) / f64::from(1u32 << 30);
    if need > max_gib {
        bail!(
            "{}: a {w}×{h} map of a material folder needs about {need:.1} GiB to bake in memory, more than --max-memory {max_gib} GiB; bake it alone (one image streams) or raise the limit",
            path.display()
        );
    }
    Ok(())
}

/// The source `input` names, decoded whole: a generated material, or a material (an image
/// alone becomes its colour map). This is the in-memory bake; [`run`] streams single images.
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

/// The stand-ins of a material that is one colour map: what `MaterialSpec::load` gives an
/// image alone (a flat normal, the constant specular, no height).
fn colour_only_constants() -> [Option<[u8; 4]>; 4] {
    let s = DEFAULT_SPECULAR;
    [None, Some(FLAT_NORMAL), Some([s, s, s, 255]), Some([0; 4])]
}

/// The rows a streaming bake reads, if `options` names one image or a tile folder.
fn row_source(options: &BakeOptions) -> Result<Option<Box<dyn RowSource>>> {
    let path = Path::new(&options.input);
    let budget = gib(options.max_memory);
    if options.tiles {
        if !path.is_dir() {
            bail!("{}: --tiles wants a folder of tiles", path.display());
        }
        return Ok(Some(Box::new(rows::TileGrid::open(path, budget)?)));
    }
    if !path.is_file() {
        return Ok(None);
    }
    Ok(Some(rows::open_rows(path, budget)?))
}

/// Streams `rows` into the page file `out`: one decoding thread, the pyramid on this one.
pub fn stream(
    mut rows: Box<dyn RowSource>,
    out: &Path,
    wrap: Wrap,
    max_memory: u64,
    progress: &mut dyn FnMut(&Progress),
) -> Result<()> {
    let (w, h) = rows.size();
    let layout = VtLayout::new(w, h, wrap).map_err(|e| anyhow!("{}: {e}", rows.describe()))?;
    let queue_rows: u32 = 32;
    // The reader's own buffers count too: a TIFF's band, an image read whole.
    let need = pyramid::held_bytes(w, h) + rows.held_bytes() + u64::from(queue_rows + 2) * u64::from(w) * 4;
    if need > max_memory {
        bail!(
            "{}: baking a {w}×{h} image in strips needs {}, more than --max-memory ({})",
            rows.describe(),
            size_text(need),
            size_text(max_memory)
        );
    }
    let mut writer = PageWriter::create(out, &layout, colour_only_constants())?;
    let mut sink = Sink { writer: &mut writer, progress, state: Progress::new(&layout) };
    let mut pyramid = Pyramid::new(&layout);
    let (send, receive) = std::sync::mpsc::sync_channel::<Result<Vec<u8>>>(queue_rows as usize);
    std::thread::scope(|s| -> Result<()> {
        s.spawn(move || {
            for _ in 0..h {
                let mut row = vec![0u8; w as usize * 4];
                let read = rows.next_row(&mut row).map(|()| row);
                let failed = read.is_err();
                if send.send(read).is_err() || failed {
                    return;
                }
            }
        });
        for _ in 0..h {
            let row = receive.recv().map_err(|_| anyhow!("the image reader stopped"))??;
            sink.state.rows += 1;
            pyramid.push(row, &mut sink)?;
        }
        Ok(())
    })?;
    writer.finish()
}

/// How far a streaming bake is.
pub struct Progress {
    pub pages: u64,
    pub total_pages: u64,
    /// The level of the page written last.
    pub level: u32,
    pub levels: u32,
    /// Level-0 rows read, of `height`.
    pub rows: u32,
    pub width: u32,
    pub height: u32,
    pub started: Instant,
}

impl Progress {
    fn new(layout: &VtLayout) -> Self {
        Self {
            pages: 0,
            total_pages: layout.page_count(),
            level: 0,
            levels: layout.levels,
            rows: 0,
            width: layout.width,
            height: layout.height,
            started: Instant::now(),
        }
    }

    /// Megapixels of the image read a second.
    pub fn megapixels_per_second(&self) -> f64 {
        f64::from(self.rows) * f64::from(self.width) / 1e6 / self.started.elapsed().as_secs_f64().max(1e-3)
    }
}

struct Sink<'a> {
    writer: &'a mut PageWriter,
    progress: &'a mut dyn FnMut(&Progress),
    state: Progress,
}

impl PageSink for Sink<'_> {
    fn page(&mut self, page: PageId, data: PageData) -> Result<()> {
        self.writer.add(page, &data)?;
        self.state.pages += 1;
        self.state.level = u32::from(page.level);
        (self.progress)(&self.state);
        Ok(())
    }
}

/// Bytes as MiB, or KiB below one MiB.
fn size_text(bytes: u64) -> String {
    if bytes < 1 << 20 {
        format!("{:.1} KiB", bytes as f64 / 1024.0)
    } else {
        format!("{:.1} MiB", bytes as f64 / f64::from(1u32 << 20))
    }
}

fn progress_bar(pages: u64) -> Result<indicatif::ProgressBar> {
    let bar = indicatif::ProgressBar::new(pages);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} pages · {msg} · {elapsed} elapsed, {eta} left")
            .map_err(|e| anyhow!("progress bar: {e}"))?,
    );
    Ok(bar)
}

pub fn run(args: &BakeOptions) -> Result<()> {
    refuse_overwrite(&args.out, args.force)?;
    let started = Instant::now();
    if let Some(rows) = row_source(args)? {
        let (w, h) = rows.size();
        let layout = VtLayout::new(w, h, args.wrap).map_err(|e| anyhow!("{}: {e}", rows.describe()))?;
        eprintln!(
            "baking {} ({w}×{h}) into {} in strips: {} levels, {} pages",
            rows.describe(),
            args.out.display(),
            layout.levels,
            layout.page_count()
        );
        let bar = progress_bar(layout.page_count())?;
        let mut shown = Instant::now();
        let mut report = |p: &Progress| {
            if p.pages == p.total_pages || shown.elapsed().as_millis() >= 100 {
                shown = Instant::now();
                bar.set_position(p.pages);
                bar.set_message(format!("level {} of {} · {:.1} MP/s", p.level, p.levels, p.megapixels_per_second()));
            }
        };
        let result = stream(rows, &args.out, args.wrap, gib(args.max_memory), &mut report);
        bar.finish_and_clear();
        result?;
        return report_written(&args.out, layout.page_count(), f64::from(w) * f64::from(h), started);
    }
    let source = source_for(&args.input, args.wrap, args.max_memory)?;
    let layout = source.layout();
    let pages = layout.page_count();
    eprintln!(
        "baking {} into {}: {} levels, {pages} pages of each map",
        source.describe(),
        args.out.display(),
        layout.levels
    );
    let bar = progress_bar(pages)?;
    bar.set_message("in memory");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let result = page_file::write(source.as_ref(), &args.out, threads, |n| bar.inc(n));
    bar.finish_and_clear();
    result?;
    report_written(&args.out, pages, f64::from(layout.width) * f64::from(layout.height), started)
}

fn report_written(out: &Path, pages: u64, texels: f64, started: Instant) -> Result<()> {
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "wrote {} ({pages} pages, {:.1} MiB) in {seconds:.1} s, {:.1} megapixels a second",
        out.display(),
        bytes as f64 / f64::from(1u32 << 20),
        texels / 1e6 / seconds.max(1e-3)
    );
    Ok(())
}

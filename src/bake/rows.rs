//! Images read from the top a row at a time, as RGBA8, so that a bake holds a strip of the
//! image rather than the image: PNG row by row, TIFF strip by strip or a row of tiles at a time,
//! a folder of tiles a row of tiles at a time, and anything else (JPEG, an interlaced PNG)
//! decoded whole where it fits the memory budget.
//!
//! Every reader converts to RGBA8 as the `image` crate's `into_rgba8` does (grey to grey, no
//! alpha to 255, 16 bits to 8 by rounding), so a streamed bake equals an in-memory one.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

/// An image, top row first.
pub trait RowSource: Send {
    /// Width and height in texels.
    fn size(&self) -> (u32, u32);
    /// The next row's RGBA8 texels into `row` (width × 4 bytes). Called `height` times.
    fn next_row(&mut self, row: &mut [u8]) -> Result<()>;
    /// What messages call the source.
    fn describe(&self) -> String;
    /// Bytes the reader holds while it reads (its rows, bands or whole image), for the bake's
    /// memory budget.
    fn held_bytes(&self) -> u64;
}

/// 16 bits to 8, as `image` converts (round(c · 255 / 65535)).
fn narrow(c: u16) -> u8 {
    ((u32::from(c) + 128) / 257) as u8
}

/// Samples of one row (`channels` per texel: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA) into RGBA8.
fn to_rgba8(samples: impl Iterator<Item = u8>, channels: usize, row: &mut [u8]) {
    let mut samples = samples;
    for texel in row.chunks_exact_mut(4) {
        let mut s = [0u8; 4];
        for v in s.iter_mut().take(channels) {
            *v = samples.next().unwrap_or(0);
        }
        texel.copy_from_slice(&match channels {
            1 => [s[0], s[0], s[0], 255],
            2 => [s[0], s[0], s[0], s[1]],
            3 => [s[0], s[1], s[2], 255],
            _ => s,
        });
    }
}

/// A non-interlaced PNG, row by row through the `png` crate, its buffers capped at `max_bytes`.
pub struct PngRows {
    path: PathBuf,
    reader: png::Reader<BufReader<File>>,
    size: (u32, u32),
    channels: usize,
    sixteen: bool,
    y: u32,
}

impl PngRows {
    /// `Ok(None)` for an interlaced PNG, whose rows come in passes: read it whole instead.
    pub fn open(path: &Path, max_bytes: u64) -> Result<Option<Self>> {
        let fail = |e: &dyn std::fmt::Display| anyhow!("{}: cannot read the PNG: {e}", path.display());
        let file = File::open(path).map_err(|e| fail(&e))?;
        let mut decoder = png::Decoder::new(BufReader::with_capacity(1 << 20, file));
        decoder.set_limits(png::Limits { bytes: usize::try_from(max_bytes).unwrap_or(usize::MAX) });
        decoder.set_transformations(png::Transformations::EXPAND);
        let reader = decoder.read_info().map_err(|e| fail(&e))?;
        let info = reader.info();
        if info.interlaced {
            return Ok(None);
        }
        let size = (info.width, info.height);
        let (color, depth) = reader.output_color_type();
        let channels = match color {
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Indexed => bail!("{}: a palette PNG the decoder did not expand", path.display()),
        };
        let sixteen = depth == png::BitDepth::Sixteen;
        Ok(Some(Self { path: path.to_path_buf(), reader, size, channels, sixteen, y: 0 }))
    }
}

impl RowSource for PngRows {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn next_row(&mut self, row: &mut [u8]) -> Result<()> {
        let y = self.y;
        let data = match self.reader.next_row() {
            Ok(Some(r)) => r.data(),
            Ok(None) => bail!("{}: the PNG ends at row {y} of {}", self.path.display(), self.size.1),
            Err(e) => bail!("{}: row {y} of the PNG cannot be decoded: {e}", self.path.display()),
        };
        if self.sixteen {
            to_rgba8(data.chunks_exact(2).map(|b| narrow(u16::from_be_bytes([b[0], b[1]]))), self.channels, row);
        } else {
            to_rgba8(data.iter().copied(), self.channels, row);
        }
        self.y += 1;
        Ok(())
    }

    fn describe(&self) -> String {
        self.path.display().to_string()
    }

    /// The decoder's current and previous rows, at up to 16 bits and 4 channels.
    fn held_bytes(&self) -> u64 {
        u64::from(self.size.0) * 8 * 2
    }
}

/// A TIFF, a strip (or a row of tiles) at a time, through the `tiff` crate: chunky 8- or 16-bit
/// grey, grey + alpha, RGB or RGBA.
pub struct TiffRows {
    path: PathBuf,
    decoder: tiff::decoder::Decoder<BufReader<File>>,
    size: (u32, u32),
    channels: usize,
    sixteen: bool,
    /// Rows per chunk, and chunks across (1 for strips).
    chunk: (u32, u32),
    across: u32,
    /// The decoded band of chunk rows holding row `band_start`.., RGBA8.
    band: Vec<u8>,
    band_start: u32,
    band_rows: u32,
    y: u32,
}

impl TiffRows {
    /// `Ok(None)` for a TIFF this reader does not stream (planar, palette, CMYK, floats): read
    /// it whole instead.
    pub fn open(path: &Path, max_bytes: u64) -> Result<Option<Self>> {
        use tiff::ColorType;
        let fail = |e: &dyn std::fmt::Display| anyhow!("{}: cannot read the TIFF: {e}", path.display());
        let file = File::open(path).map_err(|e| fail(&e))?;
        let mut limits = tiff::decoder::Limits::default();
        limits.decoding_buffer_size = usize::try_from(max_bytes).unwrap_or(usize::MAX);
        let mut decoder = tiff::decoder::Decoder::new(BufReader::with_capacity(1 << 20, file))
            .map_err(|e| fail(&e))?
            .with_limits(limits);
        let size = decoder.dimensions().map_err(|e| fail(&e))?;
        let (channels, bits) = match decoder.colortype().map_err(|e| fail(&e))? {
            ColorType::Gray(b) => (1, b),
            ColorType::GrayA(b) => (2, b),
            ColorType::RGB(b) => (3, b),
            ColorType::RGBA(b) => (4, b),
            _ => return Ok(None),
        };
        let planar = decoder.find_tag_unsigned::<u16>(tiff::tags::Tag::PlanarConfiguration).map_err(|e| fail(&e))?;
        if !matches!(bits, 8 | 16) || planar.is_some_and(|p| p != 1) || size.0 == 0 || size.1 == 0 {
            return Ok(None);
        }
        let (cw, ch) = decoder.chunk_dimensions();
        if cw == 0 || ch == 0 {
            bail!("{}: the TIFF's strips or tiles are {cw}×{ch}", path.display());
        }
        let across = match decoder.get_chunk_type() {
            tiff::decoder::ChunkType::Strip => 1,
            tiff::decoder::ChunkType::Tile => size.0.div_ceil(cw),
        };
        let rows = Self {
            path: path.to_path_buf(),
            decoder,
            size,
            channels,
            sixteen: bits == 16,
            chunk: (cw, ch),
            across,
            band: Vec::new(),
            band_start: 0,
            band_rows: 0,
            y: 0,
        };
        Ok(Some(rows))
    }

    /// Decodes the band of chunks holding row `self.y`.
    fn read_band(&mut self) -> Result<()> {
        let (w, h) = self.size;
        let (cw, ch) = self.chunk;
        let band = self.y / ch;
        let rows = ch.min(h - band * ch);
        let mut out = vec![0u8; w as usize * rows as usize * 4];
        for c in 0..self.across {
            let index = band * self.across + c;
            let data = self.decoder.read_chunk(index).map_err(|e| {
                anyhow!(
                    "{}: rows {} to {} of the TIFF cannot be decoded: {e}",
                    self.path.display(),
                    band * ch,
                    band * ch + rows
                )
            })?;
            let samples: Vec<u8> = match data {
                tiff::decoder::DecodingResult::U8(v) if !self.sixteen => v,
                tiff::decoder::DecodingResult::U16(v) if self.sixteen => v.into_iter().map(narrow).collect(),
                _ => bail!("{}: a TIFF chunk of an unexpected sample type", self.path.display()),
            };
            // The decoder gives a chunk's texels inside the image only (an edge tile cropped);
            // strips span the width.
            let x0 = c * cw;
            let data_w = self.decoder.chunk_data_dimensions(index).0;
            let cols = data_w.min(w - x0) as usize;
            let stride = data_w as usize * self.channels;
            for r in 0..rows as usize {
                let src = samples.get(r * stride..r * stride + cols * self.channels).ok_or_else(|| {
                    anyhow!(
                        "{}: a TIFF chunk shorter than its rows (row {})",
                        self.path.display(),
                        band * ch + r as u32
                    )
                })?;
                let dst = (r * w as usize + x0 as usize) * 4;
                to_rgba8(src.iter().copied(), self.channels, &mut out[dst..dst + cols * 4]);
            }
        }
        self.band = out;
        self.band_start = band * ch;
        self.band_rows = rows;
        Ok(())
    }
}

impl RowSource for TiffRows {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn next_row(&mut self, row: &mut [u8]) -> Result<()> {
        if self.y >= self.band_start + self.band_rows {
            self.read_band()?;
        }
        let r = (self.y - self.band_start) as usize * row.len();
        row.copy_from_slice(&self.band[r..r + row.len()]);
        self.y += 1;
        Ok(())
    }

    fn describe(&self) -> String {
        self.path.display().to_string()
    }

    /// A band (a strip, or a row of tiles) in RGBA8, and one chunk's samples being converted.
    fn held_bytes(&self) -> u64 {
        u64::from(self.size.0) * u64::from(self.chunk.1) * 4 * 2
    }
}

/// An image decoded whole, its rows handed out.
pub struct MemoryRows {
    name: String,
    image: image::RgbaImage,
    y: u32,
}

impl MemoryRows {
    pub fn new(name: String, image: image::RgbaImage) -> Self {
        Self { name, image, y: 0 }
    }
}

impl RowSource for MemoryRows {
    fn size(&self) -> (u32, u32) {
        self.image.dimensions()
    }

    fn next_row(&mut self, row: &mut [u8]) -> Result<()> {
        let start = self.y as usize * row.len();
        row.copy_from_slice(&self.image.as_raw()[start..start + row.len()]);
        self.y += 1;
        Ok(())
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    fn held_bytes(&self) -> u64 {
        self.image.as_raw().len() as u64
    }
}

/// A folder of tiles in a regular grid, read a row of tiles at a time, each tile streamed as
/// its own image. Tiles are named by row and column, counted from 0 at the top left, as tile
/// exporters write them: any stem ending in two numbers, `r{ROW}_c{COL}`, `{ROW}_{COL}`,
/// `tile-{ROW}-{COL}` (the first number is the row, `x`/`y` naming puts the column first:
/// `x{COL}_y{ROW}`). Every tile of a row has that row's height and every tile of a column that
/// column's width; all but the last row and column must be the same size.
pub struct TileGrid {
    dir: PathBuf,
    /// `tiles[row][col]`.
    tiles: Vec<Vec<PathBuf>>,
    widths: Vec<u32>,
    heights: Vec<u32>,
    max_bytes: u64,
    open: Vec<Box<dyn RowSource>>,
    tile_row: usize,
    y_in_tile: u32,
    scratch: Vec<u8>,
}

/// The (row, column) a tile's file stem names.
pub fn tile_position(stem: &str) -> Option<(usize, usize)> {
    let lower = stem.to_ascii_lowercase();
    let mut numbers: Vec<(usize, char)> = Vec::new();
    let chars: Vec<char> = lower.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_ascii_digit() {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            let text: String = chars[start..i].iter().collect();
            let tag = if start > 0 { chars[start - 1] } else { ' ' };
            numbers.push((text.parse().ok()?, tag));
        } else {
            i += 1;
        }
    }
    let [.., (a, ta), (b, tb)] = numbers.as_slice() else { return None };
    Some(if *ta == 'x' && *tb == 'y' { (*b, *a) } else { (*a, *b) })
}

impl TileGrid {
    pub fn open(dir: &Path, max_bytes: u64) -> Result<Self> {
        let entries =
            std::fs::read_dir(dir).map_err(|e| anyhow!("{}: cannot read the tile folder: {e}", dir.display()))?;
        let mut found: Vec<((usize, usize), PathBuf)> = Vec::new();
        for e in entries.filter_map(|e| e.ok().map(|e| e.path())) {
            let ext = e.extension().and_then(|x| x.to_str()).unwrap_or("").to_ascii_lowercase();
            if !["png", "tif", "tiff", "jpg", "jpeg"].contains(&ext.as_str()) {
                continue;
            }
            let Some(pos) = e.file_stem().and_then(|s| s.to_str()).and_then(tile_position) else { continue };
            found.push((pos, e));
        }
        if found.is_empty() {
            bail!("{}: no tiles (images named by row and column, such as r0_c0.png)", dir.display());
        }
        let rows = found.iter().map(|((r, _), _)| r + 1).max().unwrap_or(0);
        let cols = found.iter().map(|((_, c), _)| c + 1).max().unwrap_or(0);
        if rows * cols > 1 << 20 {
            bail!("{}: a grid of {rows}×{cols} tiles is more than tessera reads", dir.display());
        }
        let mut tiles: Vec<Vec<Option<PathBuf>>> = vec![vec![None; cols]; rows];
        for ((r, c), p) in found {
            if let Some(other) = tiles[r][c].replace(p.clone()) {
                bail!("{}: two tiles at row {r}, column {c}: {} and {}", dir.display(), other.display(), p.display());
            }
        }
        let tiles: Vec<Vec<PathBuf>> = tiles
            .into_iter()
            .enumerate()
            .map(|(r, row)| {
                row.into_iter()
                    .enumerate()
                    .map(|(c, p)| {
                        p.ok_or_else(|| anyhow!("{}: the tile at row {r}, column {c} is missing", dir.display()))
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<_>>()?;
        let widths: Vec<u32> = (0..cols).map(|c| image_size(&tiles[0][c]).map(|s| s.0)).collect::<Result<_>>()?;
        let heights: Vec<u32> = (0..rows).map(|r| image_size(&tiles[r][0]).map(|s| s.1)).collect::<Result<_>>()?;
        for (r, row) in tiles.iter().enumerate() {
            for (c, p) in row.iter().enumerate() {
                let (w, h) = image_size(p)?;
                // Every column but the last is as wide as the first; the last as its top tile.
                let want_w = if c + 1 < cols { widths[0] } else { widths[c] };
                let want_h = if r + 1 < rows { heights[0] } else { heights[r] };
                if (w, h) != (want_w, want_h) {
                    bail!(
                        "{}: the tile at row {r}, column {c} is {w}×{h}, where the grid wants {want_w}×{want_h} (every tile the first's size, but the last row's and column's)",
                        p.display()
                    );
                }
            }
        }
        let mut grid = Self {
            dir: dir.to_path_buf(),
            tiles,
            widths,
            heights,
            max_bytes,
            open: Vec::new(),
            tile_row: 0,
            y_in_tile: 0,
            scratch: Vec::new(),
        };
        grid.open_row(0)?;
        Ok(grid)
    }

    fn open_row(&mut self, r: usize) -> Result<()> {
        let per_tile = self.max_bytes / self.widths.len() as u64;
        self.open = self.tiles[r].iter().map(|p| open_rows(p, per_tile)).collect::<Result<_>>()?;
        self.tile_row = r;
        self.y_in_tile = 0;
        Ok(())
    }
}

impl RowSource for TileGrid {
    fn size(&self) -> (u32, u32) {
        (self.widths.iter().sum(), self.heights.iter().sum())
    }

    fn next_row(&mut self, row: &mut [u8]) -> Result<()> {
        if self.y_in_tile == self.heights[self.tile_row] {
            self.open_row(self.tile_row + 1)?;
        }
        let mut x = 0usize;
        for (c, tile) in self.open.iter_mut().enumerate() {
            let bytes = self.widths[c] as usize * 4;
            self.scratch.resize(bytes, 0);
            tile.next_row(&mut self.scratch)?;
            row[x..x + bytes].copy_from_slice(&self.scratch);
            x += bytes;
        }
        self.y_in_tile += 1;
        Ok(())
    }

    fn describe(&self) -> String {
        let rows = self.tiles.len();
        format!("{} ({rows}×{} tiles)", self.dir.display(), self.widths.len())
    }

    /// The open row of tiles' readers, and a tile row's copy.
    fn held_bytes(&self) -> u64 {
        self.open.iter().map(|t| t.held_bytes()).sum::<u64>() + u64::from(self.widths[0]) * 4
    }
}

/// Rows of one image file: streamed where its format allows, else decoded whole if it fits
/// `max_bytes`.
pub fn open_rows(path: &Path, max_bytes: u64) -> Result<Box<dyn RowSource>> {
    let mut warnings = Vec::new();
    crate::scene::material::check_image_file(path, crate::texture::MapKind::Color, &mut warnings)?;
    for w in warnings {
        log::warn!("{w}");
    }
    let format = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| anyhow!("{}: cannot open image: {e}", path.display()))?
        .format();
    match format {
        Some(image::ImageFormat::Png) => {
            if let Some(rows) = PngRows::open(path, max_bytes)? {
                return Ok(Box::new(rows));
            }
        }
        Some(image::ImageFormat::Tiff) => {
            if let Some(rows) = TiffRows::open(path, max_bytes)? {
                return Ok(Box::new(rows));
            }
        }
        _ => {}
    }
    decode_whole(path, max_bytes)
}

/// A JPEG, an interlaced PNG or another format read whole, within `max_bytes`: the decoder's
/// own allocation is capped by it.
fn decode_whole(path: &Path, max_bytes: u64) -> Result<Box<dyn RowSource>> {
    let mut reader = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| anyhow!("{}: cannot open image: {e}", path.display()))?;
    let (w, h) = image_size(path)?;
    // The decoded image, and its RGBA8 copy.
    let need = u64::from(w) * u64::from(h) * 8;
    if need > max_bytes {
        bail!(
            "{}: a {w}×{h} image in this format is decoded whole, which needs {} MiB, more than --max-memory ({} MiB); save it as a non-interlaced PNG or a TIFF to bake it in strips",
            path.display(),
            need >> 20,
            max_bytes >> 20
        );
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(max_bytes);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| anyhow!("{}: cannot decode the image: {e}", path.display()))?;
    Ok(Box::new(MemoryRows::new(path.display().to_string(), image.into_rgba8())))
}

/// The size an image's header gives, without decoding.
pub fn image_size(path: &Path) -> Result<(u32, u32)> {
    image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| anyhow!("{}: cannot open image: {e}", path.display()))?
        .into_dimensions()
        .map_err(|e| anyhow!("{}: cannot read the image's size: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_are_found_by_row_and_column() {
        assert_eq!(tile_position("r3_c12"), Some((3, 12)));
        assert_eq!(tile_position("map_0_1"), Some((0, 1)));
        assert_eq!(tile_position("tile-07-002"), Some((7, 2)));
        assert_eq!(tile_position("x4_y9"), Some((9, 4)));
        assert_eq!(tile_position("mosaic2024_r1_c5"), Some((1, 5)));
        assert_eq!(tile_position("preview"), None);
        assert_eq!(tile_position("7"), None);
    }

    #[test]
    fn sixteen_bits_narrow_as_the_image_crate_does() {
        for c in [0u16, 1, 128, 129, 257, 32767, 65534, 65535] {
            let via_image = image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(1, 1, image::Luma([c]));
            let expected = image::DynamicImage::ImageLuma16(via_image).into_rgba8().get_pixel(0, 0).0[0];
            assert_eq!(narrow(c), expected, "{c}");
        }
    }
}

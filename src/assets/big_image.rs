//! `tessera gen-image`: a large test image for the streaming bake, written row by row so that
//! an image of any size takes one row of memory. The picture: broad colour gradients (so every
//! mip level shows something), a grid of lines every 1024 and 128 texels (page boundaries),
//! and fine hash noise (so no two pages are alike and compression has work to do).

use std::io::BufWriter;
use std::path::Path;

use anyhow::{Result, anyhow, bail};

/// The texel at (x, y) of a `w` × `h` image, RGB.
pub fn texel(x: u32, y: u32, w: u32, h: u32) -> [u8; 3] {
    let u = f64::from(x) / f64::from(w.max(1));
    let v = f64::from(y) / f64::from(h.max(1));
    let noise =
        (x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77)).rotate_left(13).wrapping_mul(0xC2B2_AE35) >> 27;
    let line = if x.is_multiple_of(1024) || y.is_multiple_of(1024) {
        90
    } else if x.is_multiple_of(128) || y.is_multiple_of(128) {
        40
    } else {
        0
    };
    let r = 40.0 + 170.0 * u;
    let g = 40.0 + 170.0 * v;
    let b = 120.0 + 100.0 * ((u * 37.0).sin() * (v * 23.0).cos());
    [r, g, b].map(|c| (c as u32 + noise + line).min(255) as u8)
}

/// Writes the `w` × `h` test image as an 8-bit RGB PNG (fast compression), one row at a time.
pub fn write_png(path: &Path, w: u32, h: u32, force: bool, mut progress: impl FnMut(u32)) -> Result<()> {
    crate::output::refuse_overwrite(path, force)?;
    if w == 0 || h == 0 {
        bail!("{w}×{h}: an image needs a non-zero size");
    }
    let fail = |e: &dyn std::fmt::Display| anyhow!("{}: cannot write: {e}", path.display());
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    let mut encoder = png::Encoder::new(BufWriter::with_capacity(1 << 20, file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
    let mut stream = writer.stream_writer().map_err(|e| fail(&e))?;
    let mut row = vec![0u8; w as usize * 3];
    for y in 0..h {
        for (x, t) in row.chunks_exact_mut(3).enumerate() {
            t.copy_from_slice(&texel(x as u32, y, w, h));
        }
        std::io::Write::write_all(&mut stream, &row).map_err(|e| fail(&e))?;
        progress(y + 1);
    }
    stream.finish().map_err(|e| fail(&e))?;
    Ok(())
}

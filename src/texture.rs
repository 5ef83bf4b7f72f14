//! Decoded texture images with their mip chains, ready to upload. PNG and JPEG, 8 or 16 bits,
//! any size. Images are kept in their stored orientation (row 0 = top); the one vertical flip
//! between OBJ and GPU conventions happens on the UVs in `mesh.rs`.

use std::io::{BufRead, Seek};
use std::path::Path;

use anyhow::{Result, anyhow, bail};

/// The most texels a map may have: 16384², the largest 2D texture most GPUs (and lavapipe)
/// take. Such a map is 1 GiB as RGBA8 and a third more with its mips; the decoder's own buffer
/// is held to the `image` crate's default limit of 512 MiB besides.
pub const MAX_TEXELS: u64 = 1 << 28;

/// What a map holds decides its pixel format and how its mips are filtered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapKind {
    /// sRGB albedo: mips are averaged in linear light.
    Color,
    /// Tangent-space normals (linear): mips average the vectors and renormalise them.
    Normal,
    /// Linear specular intensity.
    Specular,
    /// Linear 16-bit height: 8-bit files are widened, 16-bit files keep every bit.
    Height,
}

impl MapKind {
    /// Bytes of one texel: a 16-bit height, or RGBA8.
    pub fn bytes_per_texel(self) -> usize {
        if self == MapKind::Height { 2 } else { 4 }
    }

    pub fn label(self) -> &'static str {
        match self {
            MapKind::Color => "colour",
            MapKind::Normal => "normal",
            MapKind::Specular => "specular",
            MapKind::Height => "height",
        }
    }
}

/// A texture and its mip chain. Colour, normal and specular maps are RGBA8 (4 bytes a texel);
/// height maps are one u16 a texel, stored little-endian.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    pub kind: MapKind,
    pub width: u32,
    pub height: u32,
    /// Level 0 first; each level's bytes tightly packed, rows top to bottom.
    pub mips: Vec<Vec<u8>>,
}

impl TextureData {
    pub fn bytes_per_texel(&self) -> u32 {
        self.kind.bytes_per_texel() as u32
    }

    pub fn mip_size(&self, level: usize) -> (u32, u32) {
        ((self.width >> level).max(1), (self.height >> level).max(1))
    }

    pub fn load(path: &Path, kind: MapKind) -> Result<Self> {
        let file = std::fs::File::open(path)
            .map_err(|e| anyhow!("{}: cannot open {} map: {e}", path.display(), kind.label()))?;
        Self::from_reader(std::io::BufReader::new(file), kind, path)
    }

    /// [`load`](Self::load) from bytes in memory; `path` names them in messages.
    pub fn from_bytes(bytes: &[u8], kind: MapKind, path: &Path) -> Result<Self> {
        Self::from_reader(std::io::Cursor::new(bytes), kind, path)
    }

    /// Decodes a PNG, JPEG, TIFF or OpenEXR image (the format told by its first bytes, else by
    /// `path`'s extension); a height map keeps 16 bits (a float one is clamped to 0..1). The size in its header is checked before anything is decoded: against
    /// [`MAX_TEXELS`], and against the most texels the reader's length can hold. The decoder's
    /// own buffer is checked against the `image` crate's default allocation limit (512 MiB), as
    /// `ImageReader::decode` checks it.
    pub fn from_reader<R: BufRead + Seek>(mut reader: R, kind: MapKind, path: &Path) -> Result<Self> {
        use image::ImageDecoder as _;
        let fail =
            |what: &str, e: &dyn std::fmt::Display| anyhow!("{}: {what} {} map: {e}", path.display(), kind.label());
        let start = reader.stream_position().map_err(|e| fail("cannot read", &e))?;
        let bytes = reader.seek(std::io::SeekFrom::End(0)).map_err(|e| fail("cannot read", &e))? - start;
        reader.seek(std::io::SeekFrom::Start(start)).map_err(|e| fail("cannot read", &e))?;
        let mut reader = image::ImageReader::new(reader);
        // As `ImageReader::open` does: the extension names the format unless the bytes tell.
        if let Ok(format) = image::ImageFormat::from_path(path) {
            reader.set_format(format);
        }
        let reader = reader.with_guessed_format().map_err(|e| fail("cannot read", &e))?;
        let format = reader.format();
        let mut decoder = reader.into_decoder().map_err(|e| fail("cannot decode", &e))?;
        let (width, height) = decoder.dimensions();
        if width == 0 || height == 0 {
            bail!("{}: the {} map is {width}×{height} texels, an empty image", path.display(), kind.label());
        }
        if u64::from(width) * u64::from(height) > MAX_TEXELS {
            bail!(
                "{}: the {} map is {width}×{height} texels, more than the {MAX_TEXELS} (16384²) this tessera loads",
                path.display(),
                kind.label()
            );
        }
        // A small file claiming a large image would still be decoded, into a buffer of the
        // claimed size: JPEG decoders fill in what the data lacks. No file holds more texels per
        // byte than these: a Huffman-coded JPEG spends at least a bit on each 8×8 block, and
        // deflate (PNG) compresses at most 1032:1, on 1-bit texels.
        let most_per_byte = match format {
            Some(image::ImageFormat::Jpeg) => 512,
            _ => 8 * 1032,
        };
        if u64::from(width) * u64::from(height) > bytes.saturating_mul(most_per_byte) {
            bail!(
                "{}: the {} map claims {width}×{height} texels, more than {bytes} bytes of {} can hold; \
                 the file is truncated or damaged",
                path.display(),
                kind.label(),
                format.and_then(|f| f.extensions_str().first().copied()).unwrap_or("image"),
            );
        }
        // As `ImageReader::decode` does (`into_decoder` does not): the decoded buffer must fit
        // the allocation limit.
        let mut limits = image::Limits::default();
        limits.reserve(decoder.total_bytes()).map_err(|e| fail("cannot decode", &e))?;
        decoder.set_limits(limits).map_err(|e| fail("cannot decode", &e))?;
        let img = image::DynamicImage::from_decoder(decoder).map_err(|e| fail("cannot decode", &e))?;
        Ok(Self::from_owned_image(img, kind))
    }

    /// [`from_image`](Self::from_image) that consumes the image, so an image already in the
    /// map's layout is not copied.
    pub fn from_owned_image(img: image::DynamicImage, kind: MapKind) -> Self {
        let (width, height) = (img.width(), img.height());
        let base = match kind {
            MapKind::Height => img.into_luma16().as_raw().iter().flat_map(|h| h.to_le_bytes()).collect(),
            _ => img.into_rgba8().into_raw(),
        };
        Self::with_mips(kind, width, height, base)
    }

    pub fn from_image(img: &image::DynamicImage, kind: MapKind) -> Self {
        let (width, height) = (img.width(), img.height());
        let base = match kind {
            MapKind::Height => {
                let luma = img.to_luma16();
                luma.as_raw().iter().flat_map(|h| h.to_le_bytes()).collect()
            }
            _ => img.to_rgba8().into_raw(),
        };
        Self::with_mips(kind, width, height, base)
    }

    /// A DirectX normal map as OpenGL's: every level's green turned over (255 − g), which is
    /// v negated, exactly, in the 8-bit encoding; so each level stays the average of the one
    /// below, renormalised.
    pub fn flip_green(&mut self) {
        debug_assert_eq!(self.kind, MapKind::Normal);
        for level in &mut self.mips {
            for texel in level.chunks_exact_mut(4) {
                texel[1] = 255 - texel[1];
            }
        }
    }

    /// Every level's colour channels turned over (255 − c): a roughness map as a specular map.
    pub fn invert_rgb(&mut self) {
        debug_assert_ne!(self.kind, MapKind::Height);
        for level in &mut self.mips {
            for texel in level.chunks_exact_mut(4) {
                for c in &mut texel[..3] {
                    *c = 255 - *c;
                }
            }
        }
    }

    /// Every level's alpha from `other`'s red, level by level (the two the same size).
    pub fn set_alpha_from_red(&mut self, other: &TextureData) {
        debug_assert_eq!((self.width, self.height, self.mips.len()), (other.width, other.height, other.mips.len()));
        for (level, from) in self.mips.iter_mut().zip(&other.mips) {
            for (texel, source) in level.chunks_exact_mut(4).zip(from.chunks_exact(4)) {
                texel[3] = source[0];
            }
        }
    }

    /// Every level's alpha set to `a`.
    pub fn fill_alpha(&mut self, a: u8) {
        for level in &mut self.mips {
            for texel in level.chunks_exact_mut(4) {
                texel[3] = a;
            }
        }
    }

    /// A 1×1 texture of one value, for maps a material does not have.
    pub fn constant_rgba(kind: MapKind, rgba: [u8; 4]) -> Self {
        Self { kind, width: 1, height: 1, mips: vec![rgba.to_vec()] }
    }

    pub fn constant_height(value: u16) -> Self {
        Self { kind: MapKind::Height, width: 1, height: 1, mips: vec![value.to_le_bytes().to_vec()] }
    }

    pub fn with_mips(kind: MapKind, width: u32, height: u32, base: Vec<u8>) -> Self {
        let mut mips = vec![base];
        let (mut w, mut h) = (width, height);
        while w > 1 || h > 1 {
            let next = downsample(kind, mips.last().expect("level 0 exists"), w, h);
            w = (w / 2).max(1);
            h = (h / 2).max(1);
            mips.push(next);
        }
        Self { kind, width, height, mips }
    }

    /// The height at texel (x, y) of level 0, in 0..=1.
    pub fn height_at(&self, x: u32, y: u32) -> f32 {
        debug_assert_eq!(self.kind, MapKind::Height);
        let i = ((y * self.width + x) * 2) as usize;
        f32::from(u16::from_le_bytes([self.mips[0][i], self.mips[0][i + 1]])) / 65535.0
    }
}

/// An sRGB-encoded byte as linear light, 0..=1.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Linear light (clamped to 0..=1) as the nearest sRGB-encoded byte.
pub fn linear_to_srgb(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let c = if l <= 0.003_130_8 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    (c * 255.0 + 0.5) as u8
}

/// One mip step. Each destination texel averages the 2×2 (or, along an odd or unit axis,
/// smaller) block under it; odd sizes drop their last row or column, as GPUs size mips.
fn downsample(kind: MapKind, src: &[u8], w: u32, h: u32) -> Vec<u8> {
    let (dw, dh) = ((w / 2).max(1), (h / 2).max(1));
    let bpt = kind.bytes_per_texel();
    let row = |y: u32| &src[(y * w) as usize * bpt..((y + 1) * w) as usize * bpt];
    let mut out = Vec::with_capacity(dw as usize * dh as usize * bpt);
    for y in 0..dh {
        let below = (h > 1).then(|| row(2 * y + 1));
        out.extend_from_slice(&downsample_row(kind, row(if h > 1 { 2 * y } else { 0 }), below, w));
    }
    out
}

/// One row of the next mip level: from the rows `above` and `below` of a level `w` texels wide,
/// or from `above` alone where the level is one row high. [`TextureData::with_mips`] makes
/// every level this way, and a streaming bake makes its levels from the same function, so both
/// agree to the bit.
pub fn downsample_row(kind: MapKind, above: &[u8], below: Option<&[u8]>, w: u32) -> Vec<u8> {
    static SRGB_LUT: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let srgb_lut = SRGB_LUT.get_or_init(|| (0..=255u8).map(srgb_to_linear).collect());
    let dw = (w / 2).max(1);
    let bpt = kind.bytes_per_texel();
    let rows: Vec<&[u8]> = std::iter::once(above).chain(below).collect();
    let mut out = Vec::with_capacity(dw as usize * bpt);
    for x in 0..dw {
        let xs: &[u32] = if w > 1 { &[2 * x, 2 * x + 1] } else { &[0] };
        let n = (xs.len() * rows.len()) as f32;
        let texels =
            rows.iter().flat_map(|&r| xs.iter().map(move |&sx| &r[sx as usize * bpt..(sx as usize + 1) * bpt]));
        match kind {
            MapKind::Height => {
                let sum: f32 = texels.map(|t| f32::from(u16::from_le_bytes([t[0], t[1]]))).sum();
                out.extend_from_slice(&((sum / n).round() as u16).to_le_bytes());
            }
            MapKind::Color => {
                let mut acc = [0f32; 4];
                for t in texels {
                    for c in 0..3 {
                        acc[c] += srgb_lut[t[c] as usize];
                    }
                    acc[3] += f32::from(t[3]);
                }
                out.extend((0..3).map(|c| linear_to_srgb(acc[c] / n)));
                out.push((acc[3] / n).round() as u8);
            }
            MapKind::Normal => {
                let mut v = glam::Vec3::ZERO;
                let mut a = 0.0;
                for t in texels {
                    v += glam::Vec3::new(f32::from(t[0]), f32::from(t[1]), f32::from(t[2])) / 127.5 - 1.0;
                    a += f32::from(t[3]);
                }
                let v = v.try_normalize().unwrap_or(glam::Vec3::Z);
                out.extend(v.to_array().map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8));
                out.push((a / n).round() as u8);
            }
            MapKind::Specular => {
                let mut acc = [0f32; 4];
                for t in texels {
                    for (c, a) in acc.iter_mut().enumerate() {
                        *a += f32::from(t[c]);
                    }
                }
                out.extend(acc.map(|a| (a / n).round() as u8));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_and_16_bit_heights_keep_more_than_8_bits() {
        // A gentle ramp, 0.40 to 0.42 across 512 texels: 8 bits hold 6 of its values, 16 bits
        // about 1300, so every texel its own.
        let ramp = |x: u32| 0.40 + 0.02 * x as f32 / 511.0;
        let distinct = |t: &TextureData| {
            let mut v: Vec<u16> = t.mips[0].chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]])).collect();
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        let exr = temp("ramp.exr");
        image::Rgb32FImage::from_fn(512, 2, |x, _| image::Rgb([ramp(x); 3])).save(&exr).unwrap();
        let tiff = temp("ramp.tif");
        image::ImageBuffer::<image::Luma<u16>, _>::from_fn(512, 2, |x, _| {
            image::Luma([(ramp(x) * 65535.0).round() as u16])
        })
        .save(&tiff)
        .unwrap();
        let png8 = temp("ramp8.png");
        image::GrayImage::from_fn(512, 2, |x, _| image::Luma([(ramp(x) * 255.0).round() as u8])).save(&png8).unwrap();
        let (from_exr, from_tiff) =
            (TextureData::load(&exr, MapKind::Height).unwrap(), TextureData::load(&tiff, MapKind::Height).unwrap());
        let from_png8 = TextureData::load(&png8, MapKind::Height).unwrap();
        assert!(
            distinct(&from_exr) == 512 && distinct(&from_tiff) == 512,
            "{} {}",
            distinct(&from_exr),
            distinct(&from_tiff)
        );
        assert!(distinct(&from_png8) <= 7, "the 8-bit control holds {} values", distinct(&from_png8));
        // The float's values land where 16 bits put them.
        let first = u16::from_le_bytes([from_exr.mips[0][0], from_exr.mips[0][1]]);
        assert!(first.abs_diff((0.40f32 * 65535.0).round() as u16) <= 1, "{first}");
    }

    fn temp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tessera-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn sixteen_bit_height_keeps_its_precision() {
        let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(4, 2, |x, y| {
            image::Luma([(x * 1000 + y * 7 + 1) as u16])
        });
        let path = temp("h16.png");
        img.save(&path).unwrap();
        let t = TextureData::load(&path, MapKind::Height).unwrap();
        assert_eq!((t.width, t.height), (4, 2));
        // Values one step apart in 16 bits stay apart: an 8-bit path would merge them.
        assert_eq!(t.height_at(0, 0), 1.0 / 65535.0);
        assert_eq!(t.height_at(0, 1), 8.0 / 65535.0);
        assert_eq!(t.height_at(3, 1), 3008.0 / 65535.0);
    }

    #[test]
    fn eight_bit_height_is_widened_to_the_full_range() {
        let img = image::GrayImage::from_pixel(2, 2, image::Luma([255]));
        let t = TextureData::from_image(&image::DynamicImage::ImageLuma8(img), MapKind::Height);
        assert_eq!(t.height_at(1, 1), 1.0);
    }

    #[test]
    fn npot_textures_get_a_full_mip_chain() {
        let img = image::RgbaImage::from_pixel(37, 10, image::Rgba([200, 100, 50, 255]));
        let path = temp("npot.png");
        img.save(&path).unwrap();
        let t = TextureData::load(&path, MapKind::Color).unwrap();
        let sizes: Vec<_> = (0..t.mips.len()).map(|l| t.mip_size(l)).collect();
        assert_eq!(sizes, [(37, 10), (18, 5), (9, 2), (4, 1), (2, 1), (1, 1)]);
        for (l, m) in t.mips.iter().enumerate() {
            let (w, h) = t.mip_size(l);
            assert_eq!(m.len() as u32, w * h * 4);
            // A constant image stays constant at every level (sRGB round trip included).
            assert!(m.chunks(4).all(|p| p == [200, 100, 50, 255]), "level {l}");
        }
    }

    #[test]
    fn colour_mips_average_in_linear_light() {
        // Black and white stripes average to 50 % linear, which is sRGB 188, not 128.
        let img =
            image::RgbaImage::from_fn(
                2,
                1,
                |x, _| {
                    if x == 0 { image::Rgba([0, 0, 0, 255]) } else { image::Rgba([255; 4]) }
                },
            );
        let t = TextureData::from_image(&image::DynamicImage::ImageRgba8(img), MapKind::Color);
        assert_eq!(&t.mips[1][..3], &[188, 188, 188]);
    }

    #[test]
    fn normal_mips_stay_unit_length() {
        let img = image::RgbaImage::from_fn(2, 2, |x, _| {
            if x == 0 { image::Rgba([255, 128, 128, 255]) } else { image::Rgba([128, 128, 255, 255]) }
        });
        let t = TextureData::from_image(&image::DynamicImage::ImageRgba8(img), MapKind::Normal);
        let p = &t.mips[1];
        let v = glam::Vec3::new(f32::from(p[0]), f32::from(p[1]), f32::from(p[2])) / 127.5 - 1.0;
        assert!((v.length() - 1.0).abs() < 0.02, "{v}");
    }

    #[test]
    fn jpeg_loads() {
        let img = image::RgbImage::from_pixel(16, 8, image::Rgb([10, 200, 30]));
        let path = temp("c.jpg");
        img.save(&path).unwrap();
        let t = TextureData::load(&path, MapKind::Color).unwrap();
        assert_eq!((t.width, t.height), (16, 8));
    }

    /// A PNG of `w` × `h` 8-bit grey texels whose IDAT holds an empty zlib stream.
    fn png_header(w: u32, h: u32) -> Vec<u8> {
        fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
            out.extend_from_slice(&(data.len() as u32).to_be_bytes());
            let start = out.len();
            out.extend_from_slice(kind);
            out.extend_from_slice(data);
            let crc = crc32fast::hash(&out[start..]);
            out.extend_from_slice(&crc.to_be_bytes());
        }
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        let ihdr: Vec<u8> = [w.to_be_bytes(), h.to_be_bytes()].concat().into_iter().chain([8, 0, 0, 0, 0]).collect();
        chunk(&mut png, b"IHDR", &ihdr);
        chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
        chunk(&mut png, b"IEND", &[]);
        png
    }

    #[test]
    fn sizes_over_the_caps_are_refused_from_the_header() {
        let err = format!(
            "{:#}",
            TextureData::from_bytes(&png_header(100_000, 100_000), MapKind::Color, Path::new("h.png")).unwrap_err()
        );
        assert!(err.contains("h.png") && err.contains("100000×100000") && err.contains("colour"), "{err}");
        let err = format!(
            "{:#}",
            TextureData::from_bytes(&png_header(16385, 16384), MapKind::Height, Path::new("h.png")).unwrap_err()
        );
        assert!(err.contains("16385×16384"), "{err}");
        // 16384² is allowed by the cap, but not from 60-odd bytes: no PNG holds that many texels.
        let err = format!(
            "{:#}",
            TextureData::from_bytes(&png_header(16384, 16384), MapKind::Height, Path::new("h.png")).unwrap_err()
        );
        assert!(err.contains("16384×16384") && err.contains("truncated or damaged"), "{err}");
    }

    #[test]
    fn bytes_in_memory_load_as_the_file_does() {
        let img = image::RgbaImage::from_fn(5, 3, |x, y| image::Rgba([x as u8 * 40, y as u8 * 70, 9, 255]));
        let path = temp("mem.png");
        img.save(&path).unwrap();
        let from_file = TextureData::load(&path, MapKind::Normal).unwrap();
        let from_bytes = TextureData::from_bytes(&std::fs::read(&path).unwrap(), MapKind::Normal, &path).unwrap();
        assert_eq!(from_file, from_bytes);
        assert_eq!(from_file, TextureData::from_image(&image::DynamicImage::ImageRgba8(img), MapKind::Normal));
    }

    #[test]
    fn a_file_that_fails_to_decode_names_itself() {
        let path = temp("broken.png");
        std::fs::write(&path, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
        let err = format!("{:#}", TextureData::load(&path, MapKind::Normal).unwrap_err());
        assert!(err.contains("broken.png") && err.contains("decode") && err.contains("normal"), "{err}");
        let err = format!("{:#}", TextureData::load(Path::new("/nonexistent/c.png"), MapKind::Color).unwrap_err());
        assert!(err.contains("/nonexistent/c.png"), "{err}");
    }
}

//! The streaming bake against the in-memory one: an image just over 8192 texels wide (so every
//! level's page rows, odd sizes and the mip tail go through the strip path) baked in strips
//! from a PNG equals the same image baked in one piece, page for page and byte for byte, and
//! renders the same through the virtual texture (per-pixel difference 0). So do a strip TIFF
//! and a folder of PNG tiles. A negative beside each: a bake of the image with one texel
//! changed differs in the pages that hold it and in the render.

mod common;

use common::bracket::Bracket;
use std::path::{Path, PathBuf};

use tessera::bake::{BakeOptions, source_for};
use tessera::render::materials::virtual_texture::VtConfig;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::RenderSettings;
use tessera::vt::layout::Wrap;
use tessera::vt::page_file::{self, PageFile};
use tessera::vt::source::PageSource;

fn dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bake");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A colourful pattern with fine detail, so neighbouring pages and levels all differ.
fn pattern(w: u32, h: u32) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |x, y| {
        let n = x.wrapping_mul(2_654_435_761).wrapping_add(y.wrapping_mul(40_503)) >> 24;
        image::Rgb([(x / 3 % 256) as u8, (y / 2 % 256) as u8, n as u8])
    })
}

fn stream(input: &Path, out: &Path, tiles: bool) {
    let options = BakeOptions {
        input: input.display().to_string(),
        tiles,
        out: out.to_path_buf(),
        force: true,
        wrap: Wrap::Repeat,
        max_memory: 1.0,
    };
    tessera::bake::run(&options).unwrap_or_else(|e| panic!("{}: {e:#}", input.display()));
}

fn in_one_piece(input: &Path, out: &Path) {
    let source = source_for(&input.display().to_string(), Wrap::Repeat, 4.0).unwrap();
    page_file::write(source.as_ref(), out, 2, |_| {}).unwrap();
}

/// The pages of `a` that differ from `b`'s (after the same layout and constants).
fn differing_pages(a: &Path, b: &Path) -> usize {
    let (a, b) = (PageFile::open(a).unwrap(), PageFile::open(b).unwrap());
    assert_eq!(a.layout(), b.layout());
    assert_eq!(a.constants(), b.constants());
    a.layout().pages().filter(|&p| a.page(p).unwrap() != b.page(p).unwrap()).count()
}

fn render(h: &mut common::Harness, page_file: &Path) -> tessera::gpu::ReadbackImage {
    let spec = SceneSpec {
        model: ModelChoice::parse("sphere"),
        material: Some(page_file.display().to_string()),
        ..Default::default()
    };
    let scene = Scene::load(&spec).unwrap();
    let settings = RenderSettings {
        detail: tessera::render::pipelines::techniques::by_name("normal-map").unwrap(),
        ..Default::default()
    };
    h.render_virtual(&scene, &Camera::default(), &settings, (160, 120), VtConfig::default()).0
}

const BAKE_PAGES: Bracket = Bracket {
    name: "a streamed bake is the bake in one piece",
    metric: "pages that differ from the one-piece bake, byte for byte",
    pass: 0.0,
    fail: 8.0,
    breakage: "one texel changed; two tiles swapped; one tile zeroed",
};

const BAKE_FRAME: Bracket = Bracket {
    name: "a streamed bake renders as the bake in one piece",
    metric: "pixels that differ, through the virtual texture",
    pass: 0.0,
    fail: 100.0,
    breakage: "the strip bake read one mip too coarse",
};

/// The pattern at `size`, saved in `dir` as NAME.png and baked in one piece to
/// NAME-whole.tvt: the reference other sources must bake to.
fn baked_in_one_piece(dir: &Path, name: &str, (w, h): (u32, u32)) -> (image::RgbImage, PathBuf) {
    let img = pattern(w, h);
    let png = dir.join(format!("{name}.png"));
    img.save(&png).unwrap();
    let whole = dir.join(format!("{name}-whole.tvt"));
    in_one_piece(&png, &whole);
    (img, whole)
}

#[test]
fn an_image_over_8192_wide_bakes_in_strips_as_in_one_piece() {
    let dir = dir();
    let (w, h) = (8200, 4100);
    let img = pattern(w, h);
    let png = dir.join("wide.png");
    img.save(&png).unwrap();
    let (streamed, whole) = (dir.join("wide-strips.tvt"), dir.join("wide-whole.tvt"));
    stream(&png, &streamed, false);
    in_one_piece(&png, &whole);
    let layout = PageFile::open(&streamed).unwrap().layout().clone();
    assert_eq!((layout.width, layout.height, layout.levels), (w, h, 14));
    BAKE_PAGES.good("strips", differing_pages(&streamed, &whole) as f64);

    // The negative: one texel changed (in page (1, 1) of level 0 and its ancestors).
    let mut changed = img;
    changed.put_pixel(200, 200, image::Rgb([255, 0, 255]));
    let png2 = dir.join("wide-changed.png");
    changed.save(&png2).unwrap();
    let streamed2 = dir.join("wide-changed.tvt");
    stream(&png2, &streamed2, false);
    // It shows at every level until averaging rounds it away (measured: 13 of 14 levels).
    BAKE_PAGES.broken("one texel changed", differing_pages(&streamed2, &whole) as f64);

    let mut h = common::Harness::new();
    let (a, b) = (render(&mut h, &streamed), render(&mut h, &whole));
    BAKE_FRAME.good("strips", common::differing_pixels(&a, &b));
    let mut coarse = common::Harness::with_config(|c| c.shaders = common::one_mip_too_coarse());
    BAKE_FRAME.broken("a mip too coarse", common::differing_pixels(&render(&mut coarse, &streamed), &b));
}

#[test]
fn a_strip_tiff_and_a_folder_of_tiles_bake_as_the_image_in_one_piece() {
    let dir = dir();
    let (img, whole) = baked_in_one_piece(&dir, "small", (700, 330));
    let (w, h) = img.dimensions();

    let tif = dir.join("small.tif");
    image::DynamicImage::ImageRgb8(img.clone()).into_rgba8().save(&tif).unwrap();
    let from_tiff = dir.join("small-tiff.tvt");
    stream(&tif, &from_tiff, false);
    BAKE_PAGES.good("a strip TIFF", differing_pages(&from_tiff, &whole) as f64);

    // 3 × 2 tiles of 256 × 200, the last column and row smaller.
    let tiles = dir.join("tiles");
    let _ = std::fs::remove_dir_all(&tiles);
    std::fs::create_dir_all(&tiles).unwrap();
    for (r, y) in [0, 200].into_iter().enumerate() {
        for (c, x) in [0, 256, 512].into_iter().enumerate() {
            let tile = image::imageops::crop_imm(&img, x, y, 256.min(w - x), 200.min(h - y)).to_image();
            tile.save(tiles.join(format!("r{r}_c{c}.png"))).unwrap();
        }
    }
    let from_tiles = dir.join("small-tiles.tvt");
    stream(&tiles, &from_tiles, true);
    BAKE_PAGES.good("a folder of tiles", differing_pages(&from_tiles, &whole) as f64);

    // The negative: two tiles of one size swapped.
    std::fs::rename(tiles.join("r0_c0.png"), tiles.join("swap.png")).unwrap();
    std::fs::rename(tiles.join("r0_c1.png"), tiles.join("r0_c0.png")).unwrap();
    std::fs::rename(tiles.join("swap.png"), tiles.join("r0_c1.png")).unwrap();
    let swapped = dir.join("small-swapped.tvt");
    stream(&tiles, &swapped, true);
    BAKE_PAGES.broken("two tiles swapped", differing_pages(&swapped, &whole) as f64);
}

/// An uncompressed RGB TIFF in 16 × 16 tiles (the `image` crate writes only strips), the
/// tiles past the right and bottom edges padded with zeros as the format has them.
fn tiled_tiff(img: &image::RgbImage) -> Vec<u8> {
    const TILE: u32 = 16;
    let (w, h) = img.dimensions();
    let (across, down) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let mut out: Vec<u8> = b"II\x2a\x00\0\0\0\0".to_vec();
    let mut offsets = Vec::new();
    for ty in 0..down {
        for tx in 0..across {
            offsets.push(out.len() as u32);
            for y in ty * TILE..(ty + 1) * TILE {
                for x in tx * TILE..(tx + 1) * TILE {
                    let texel = if x < w && y < h { img.get_pixel(x, y).0 } else { [0; 3] };
                    out.extend_from_slice(&texel);
                }
            }
        }
    }
    let array = |out: &mut Vec<u8>, values: &[u32]| {
        let at = out.len() as u32;
        values.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        at
    };
    let bits = out.len() as u32;
    out.extend_from_slice(&[8, 0, 8, 0, 8, 0]);
    let tile_offsets = array(&mut out, &offsets);
    let tile_bytes = array(&mut out, &vec![TILE * TILE * 3; offsets.len()]);
    let ifd = out.len() as u32;
    out[4..8].copy_from_slice(&ifd.to_le_bytes());
    let n = offsets.len() as u32;
    // (tag, type: 3 SHORT or 4 LONG, count, value or offset), in tag order.
    let entries: [(u16, u16, u32, u32); 11] = [
        (256, 4, 1, w),
        (257, 4, 1, h),
        (258, 3, 3, bits),
        (259, 3, 1, 1),
        (262, 3, 1, 2),
        (277, 3, 1, 3),
        (284, 3, 1, 1),
        (322, 4, 1, TILE),
        (323, 4, 1, TILE),
        (324, 4, n, tile_offsets),
        (325, 4, n, tile_bytes),
    ];
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    for (tag, kind, count, value) in entries {
        out.extend_from_slice(&tag.to_le_bytes());
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(&count.to_le_bytes());
        out.extend_from_slice(&value.to_le_bytes());
    }
    out.extend_from_slice(&0u32.to_le_bytes());
    out
}

#[test]
fn a_tiled_tiff_bakes_a_row_of_tiles_at_a_time_as_in_one_piece() {
    let dir = dir();
    let (img, whole) = baked_in_one_piece(&dir, "tiled", (300, 150));
    let tif = dir.join("tiled.tif");
    std::fs::write(&tif, tiled_tiff(&img)).unwrap();
    // The hand-made file is a TIFF the `image` crate reads as the same picture.
    assert_eq!(image::open(&tif).unwrap().to_rgb8(), img, "the hand-made tiled TIFF is not the image");
    let from_tiles = dir.join("tiled.tvt");
    stream(&tif, &from_tiles, false);
    BAKE_PAGES.good("a tiled TIFF", differing_pages(&from_tiles, &whole) as f64);
    // The negative: the same file with one tile's bytes zeroed.
    let mut broken = tiled_tiff(&img);
    let start = 8 + 16 * 16 * 3 * 20;
    broken[start..start + 16 * 16 * 3].fill(0);
    std::fs::write(&tif, broken).unwrap();
    stream(&tif, &from_tiles, false);
    BAKE_PAGES.broken("one tile zeroed", differing_pages(&from_tiles, &whole) as f64);
}

//! Height maps keep more than 8 bits through both material paths: a gentle ramp (four 8-bit
//! steps across the whole map) displaces a strip seen from its side, so the displaced
//! silhouette draws the height itself, a few pixels per 8-bit step. Read from a 16-bit PNG, a
//! 16-bit TIFF or an OpenEXR file, the silhouette rises smoothly; the same ramp stored in 8 bits
//! rises in stairs. The metric: the largest rise of the silhouette's top from one column to the
//! next, over the strip's inner columns.

mod common;

use std::path::{Path, PathBuf};

use common::Harness;
use common::bracket::Bracket;
use glam::Vec3;
use tessera::render::materials::virtual_texture::VtConfig;
use tessera::render::pipelines::techniques;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::RenderSettings;

const W: u32 = 192;
const H: u32 = 120;
/// Texels across the ramp.
const RAMP: u32 = 256;
/// The ramp's height at its end, in 8-bit steps.
const STEPS: f32 = 4.0;
/// World units per unit of height: one 8-bit step rises 0.27 units, about 11 rows.
const RATIO: f32 = 70.0;
/// The rise of the ramp's silhouette must show in more rows than 8-bit stairs rise.
const STAIRS: i32 = 4;
const SMOOTH_RAMP: Bracket = Bracket {
    name: "a 16-bit or float height ramp draws a smooth silhouette",
    metric: "largest rise of the silhouette from one column to the next, in rows",
    pass: 2.0,
    fail: 5.0,
    breakage: "the same ramp in 8 bits, whose stairs rise at once",
};

/// The ramp at texel `x`, 0..1 of the height range.
fn ramp(x: u32) -> f32 {
    x as f32 / (RAMP - 1) as f32 * STEPS / 255.0
}

fn write_heights(dir: &Path) -> Vec<(&'static str, PathBuf)> {
    let rows = 4;
    let wide = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(RAMP, rows, |x, _| {
        image::Luma([(ramp(x) * 65535.0).round() as u16])
    });
    let narrow = image::GrayImage::from_fn(RAMP, rows, |x, _| image::Luma([(ramp(x) * 255.0).round() as u8]));
    let float = image::Rgb32FImage::from_fn(RAMP, rows, |x, _| image::Rgb([ramp(x); 3]));
    let files = [
        ("16-bit PNG", "height16.png"),
        ("16-bit TIFF", "height16.tif"),
        ("OpenEXR", "height.exr"),
        ("8-bit PNG", "height8.png"),
    ];
    let paths: Vec<(&str, PathBuf)> = files.iter().map(|(what, f)| (*what, dir.join(f))).collect();
    wide.save(&paths[0].1).unwrap();
    wide.save(&paths[1].1).unwrap();
    float.save(&paths[2].1).unwrap();
    narrow.save(&paths[3].1).unwrap();
    paths
}

/// A strip along x facing +y, its u along x, thin in z so its near and far edges draw one
/// silhouette from the side.
fn write_strip(dir: &Path) -> PathBuf {
    let obj = "v -1 0 -0.05\nv 1 0 -0.05\nv 1 0 0.05\nv -1 0 0.05\n\
               vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nvn 0 1 0\n\
               f 1/1/1 4/4/1 3/3/1\nf 1/1/1 3/3/1 2/2/1\n";
    let path = dir.join("strip.obj");
    std::fs::write(&path, obj).unwrap();
    let color = dir.join("color.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 180, 160])).save(color).unwrap();
    path
}

fn settings() -> RenderSettings {
    RenderSettings {
        detail: techniques::by_name("displacement").unwrap(),
        tess_level: 64,
        displace_ratio: RATIO,
        cull_back_faces: false,
        ..Default::default()
    }
}

/// The strip from its side, a little below it, the ramp's rise in view.
fn camera() -> Camera {
    Camera::looking_at(Vec3::new(0.0, -0.1, 3.4), Vec3::new(0.0, 0.55, 0.0), 40f32.to_radians())
}

/// The silhouette's top row in each of the strip's inner columns (the outer eighth on each side
/// left out: the strip's corners).
fn silhouette(img: &tessera::gpu::ReadbackImage, background: [u8; 4]) -> Vec<i32> {
    let covered = img.covered(background);
    let columns: Vec<u32> = (0..W).filter(|&x| (0..H).any(|y| covered[(y * W + x) as usize])).collect();
    assert!(columns.len() > W as usize / 3, "the strip spans {} columns only", columns.len());
    let (first, last) = (columns[0], *columns.last().unwrap());
    let margin = (last - first) / 8;
    (first + margin..=last - margin)
        .map(|x| (0..H).find(|&y| covered[(y * W + x) as usize]).map_or(H as i32, |y| y as i32))
        .collect()
}

fn largest_rise(top: &[i32]) -> i32 {
    top.windows(2).map(|w| (w[1] - w[0]).abs()).max().unwrap_or(0)
}

#[test]
fn a_16_bit_or_float_height_ramp_draws_a_smooth_silhouette_where_8_bits_draw_stairs() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("height-precision");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let strip = write_strip(&dir);
    let mut h = Harness::new();
    // The clear colour, from settings without displacement (which would swell the probe's
    // sphere around the camera).
    let background = common::background(&mut h, &RenderSettings::default());
    for (what, height) in write_heights(&dir) {
        let overrides = tessera::scene::material::MapOverrides {
            color: Some(dir.join("color.png")),
            height: Some(height.clone()),
            ..Default::default()
        };
        let spec = SceneSpec { model: ModelChoice::File(strip.clone()), material: Some("bricks".into()), overrides };
        let scene = Scene::load(&spec).unwrap_or_else(|e| panic!("{what}: {e:#}"));
        let direct = h.render(&scene, &camera(), &settings(), W, H);
        let virtual_ = h.render_virtual(&scene, &camera(), &settings(), (W, H), VtConfig::default()).0;
        for (path, img) in [("direct", &direct), ("virtual", &virtual_)] {
            let top = silhouette(img, background);
            let (rise, span) = (largest_rise(&top), top[0] - top[top.len() - 1]);
            eprintln!("{what}, {path}: largest rise {rise} rows between columns; {span} rows over the strip");
            common::save(img, &common::output_dir().join(format!("height-{}-{path}.png", what.replace(' ', "-"))));
            assert!(
                span > 4 * STAIRS,
                "{what}, {path}: the silhouette rises {span} rows only; the ramp is not in view"
            );
            if what.starts_with("8-bit") {
                SMOOTH_RAMP.broken(&format!("{what}, {path}"), f64::from(rise));
            } else {
                SMOOTH_RAMP.good(&format!("{what}, {path}"), f64::from(rise));
            }
        }
    }
}

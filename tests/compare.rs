//! Compare mode's split frame against each side drawn alone: left of the divider every pixel
//! is the left choice's, right of it the right choice's, and the divider sits where it was put.

mod common;

use common::bracket::Bracket;
use common::{H, Harness, W};
use tessera::assets::models::BuiltinModel;
use tessera::gpu::ReadbackImage;
use tessera::render::Offscreen;
use tessera::render::pipelines::{lighting, techniques};
use tessera::render::record::compare::{DIVIDER_HALF_WIDTH, Side, Split};
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::RenderSettings;

/// compare.wgsl's divider colour, linear 0.8, as 8-bit sRGB.
const DIVIDER_SRGB: u8 = 231;

fn side(lighting: &str, technique: &str) -> Side {
    Side { lighting: lighting::by_name(lighting).unwrap(), detail: techniques::by_name(technique).unwrap() }
}

const SIDES: Bracket = Bracket {
    name: "each side of a split frame is its choice drawn alone",
    metric: "pixels off the divider that differ from their side's choice drawn alone",
    pass: 0.0,
    fail: 100.0,
    breakage: "each side held to the other side's choice",
};

/// Pixels of `image` left of column `x - 1` that differ from `left`, and right of `x` that
/// differ from `right`: all but the divider's two columns.
fn off_their_side(image: &ReadbackImage, left: &ReadbackImage, right: &ReadbackImage, x: u32) -> f64 {
    let mut n = 0;
    for y in 0..image.height {
        for c in 0..image.width {
            let alone = if c < x - 1 {
                left
            } else if c > x {
                right
            } else {
                continue;
            };
            n += usize::from(image.pixel(c, y) != alone.pixel(c, y));
        }
    }
    n as f64
}

#[test]
fn each_side_of_a_split_frame_is_its_choice_drawn_alone() {
    let mut h = Harness::new();
    let scene = Scene::load(&SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Cube),
        material: Some("bricks".into()),
        ..Default::default()
    })
    .unwrap();
    let camera = Camera::default();
    let base = RenderSettings::default();
    let (left, right) = (side("blinn-phong", "normal-map"), side("cook-torrance", "pom-shadow"));
    let (l, r) = (left.apply(&base), right.apply(&base));
    let alone_left = h.render(&scene, &camera, &l, W, H);
    let alone_right = h.render(&scene, &camera, &r, W, H);
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &scene);
    let off = Offscreen::new(&h.gpu, &h.renderer, W, H);
    for divider in [0.5, 0.3] {
        let split = Split { left: &l, right: &r, divider };
        let (image, _) = off.render_split(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, split, 1).unwrap();
        let x = split.divider_x(W);
        let divider_columns: Vec<u32> = (x - DIVIDER_HALF_WIDTH..x + DIVIDER_HALF_WIDTH).collect();
        for y in 0..H {
            for &c in &divider_columns {
                assert_eq!(image.pixel(c, y)[..3], [DIVIDER_SRGB; 3], "divider {divider}, row {y}, column {c}");
            }
        }
        SIDES.good(&format!("divider {divider}"), off_their_side(&image, &alone_left, &alone_right, x));
        SIDES
            .broken(&format!("divider {divider}, sides swapped"), off_their_side(&image, &alone_right, &alone_left, x));
    }
    h.assert_no_errors();
}

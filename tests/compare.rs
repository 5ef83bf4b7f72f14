//! Compare mode's split frame against each side drawn alone: left of the divider every pixel
//! is the left choice's, right of it the right choice's, and the divider sits where it was put.

mod common;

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

/// Columns of row `y` where `a` and `b` differ.
fn differing_columns(a: &ReadbackImage, b: &ReadbackImage, y: u32) -> Vec<u32> {
    (0..a.width).filter(|&x| a.pixel(x, y) != b.pixel(x, y)).collect()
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
            let off_left: Vec<u32> =
                differing_columns(&image, &alone_left, y).into_iter().filter(|&c| c < x - 1).collect();
            let off_right: Vec<u32> =
                differing_columns(&image, &alone_right, y).into_iter().filter(|&c| c > x).collect();
            assert!(off_left.is_empty(), "divider {divider}, row {y}: the left side differs at {off_left:?}");
            assert!(off_right.is_empty(), "divider {divider}, row {y}: the right side differs at {off_right:?}");
            for &c in &divider_columns {
                assert_eq!(image.pixel(c, y)[..3], [DIVIDER_SRGB; 3], "divider {divider}, row {y}, column {c}");
            }
        }
        // The check can fail: the two choices differ on the model, on both sides of the divider.
        let row = H / 2;
        let differ = differing_columns(&alone_left, &alone_right, row);
        assert!(differ.iter().any(|&c| c < x - 1) && differ.iter().any(|&c| c > x), "the sides look alike: {differ:?}");
    }
    h.assert_no_errors();
}

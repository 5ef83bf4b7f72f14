//! wgpu's GL backend (Mesa's llvmpipe through EGL in CI) draws the frame tests' scenes as the
//! Vulkan backend does: a subset of them, each rendered on both and compared by FLIP over the
//! model, with GL's own fallbacks (no visibility buffer) taken and named.

mod common;

use common::bracket::Bracket;
use common::{H, Harness, W, flip_over_model};
use tessera::assets::models::BuiltinModel;
use tessera::gpu::{Backend, ReadbackImage};
use tessera::render::tess::visibility::Fallback;
use tessera::render::{FrameStats, Offscreen};
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, Shading, SurfaceDetail, TessMode};

const SURFACES: Bracket = Bracket {
    name: "GL draws the frame tests' scenes as Vulkan does",
    metric: "mean FLIP over the model against the Vulkan render",
    pass: 0.005,
    fail: 0.01,
    breakage: "GL without MSAA (1× for 4×)",
};

const WIREFRAME: Bracket = Bracket {
    name: "GL draws the wireframe as Vulkan does",
    metric: "mean FLIP over the model against the Vulkan render",
    pass: 0.03,
    fail: 0.08,
    breakage: "GL without MSAA (1× for 4×)",
};

struct Case {
    name: &'static str,
    model: BuiltinModel,
    material: Option<&'static str>,
    settings: RenderSettings,
}

fn case(name: &'static str, model: BuiltinModel, material: Option<&'static str>, settings: RenderSettings) -> Case {
    Case { name, model, material, settings }
}

/// The frame tests' kinds of scene: each model, a mesh technique of each kind, another
/// lighting model, uniform and adaptive displacement, shaded forward on both backends (GL has
/// no visibility buffer; `gl_takes_the_forward_path_and_says_why` holds that apart).
fn surfaces() -> Vec<Case> {
    let with = |detail, edit: fn(&mut RenderSettings)| {
        let mut s = RenderSettings { detail, shading: Shading::Forward, ..Default::default() };
        edit(&mut s);
        s
    };
    let uniform = |s: &mut RenderSettings| {
        s.tess_mode = TessMode::Uniform;
        s.tess_level = 16;
    };
    vec![
        case("sphere, normal mapping", BuiltinModel::Sphere, None, with(SurfaceDetail::NormalMap, |_| {})),
        case("cube, parallax occlusion", BuiltinModel::Cube, Some("bricks"), with(SurfaceDetail::Pom, |_| {})),
        case(
            "cylinder, steep parallax, Cook-Torrance",
            BuiltinModel::Cylinder,
            Some("bricks"),
            with(SurfaceDetail::SteepParallax, |s| {
                s.lighting = tessera::render::pipelines::lighting::by_name("cook-torrance").unwrap();
            }),
        ),
        case("sphere, uniform displacement 16", BuiltinModel::Sphere, None, with(SurfaceDetail::Displacement, uniform)),
        case(
            "terrain, adaptive displacement",
            BuiltinModel::Terrain,
            None,
            with(SurfaceDetail::Displacement, |s| s.tess_mode = TessMode::Adaptive),
        ),
    ]
}

fn render(h: &mut Harness, c: &Case) -> (ReadbackImage, FrameStats) {
    let spec = SceneSpec {
        model: ModelChoice::Builtin(c.model),
        material: c.material.map(String::from),
        ..Default::default()
    };
    let scene = Scene::load(&spec).unwrap();
    let camera = spec.model.default_camera();
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &scene);
    let off = Offscreen::new(&h.gpu, &h.renderer, W, H);
    let drawn = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, &c.settings).expect("render");
    h.assert_no_errors();
    drawn
}

/// Each case's FLIP over the model: GL against Vulkan, and GL at 1× MSAA against Vulkan.
fn compare(cases: &[Case]) -> Vec<(&'static str, f64, f64)> {
    let mut vulkan = Harness::on(Backend::Vulkan, |_| {});
    let mut gl = Harness::on(Backend::Gl, |_| {});
    let mut gl_1x = Harness::on(Backend::Gl, |c| c.msaa = 1);
    let bg = common::background(&mut vulkan, &RenderSettings::default());
    cases
        .iter()
        .map(|c| {
            let reference = render(&mut vulkan, c).0;
            let (gl_image, _) = render(&mut gl, c);
            let aliased = render(&mut gl_1x, c).0;
            common::save(&gl_image, &common::output_dir().join(format!("gl {}.png", c.name)));
            (c.name, flip_over_model(&reference, &gl_image, bg), flip_over_model(&reference, &aliased, bg))
        })
        .collect()
}

#[test]
fn gl_draws_the_frame_tests_scenes_as_vulkan_does() {
    for (name, good, broken) in compare(&surfaces()) {
        SURFACES.good(name, good);
        SURFACES.broken(name, broken);
    }
}

#[test]
fn gl_draws_the_wireframe_as_vulkan_does() {
    let settings = RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode: TessMode::Uniform,
        tess_level: 8,
        wireframe: true,
        ..Default::default()
    };
    for (name, good, broken) in
        compare(&[case("sphere, displacement 8, wireframe", BuiltinModel::Sphere, None, settings)])
    {
        WIREFRAME.good(name, good);
        WIREFRAME.broken(name, broken);
    }
}

/// GL's shader translation has no load of a depth texture's samples, which the visibility
/// buffer's shading pass needs: asked for it, a frame is shaded forward, says why, and is the
/// forward frame to the pixel.
#[test]
fn gl_takes_the_forward_path_and_says_why() {
    let mut gl = Harness::on(Backend::Gl, |_| {});
    let mut c = case(
        "sphere, uniform displacement 32",
        BuiltinModel::Sphere,
        None,
        RenderSettings {
            detail: SurfaceDetail::Displacement,
            tess_mode: TessMode::Uniform,
            tess_level: 32,
            shading: Shading::Forward,
            ..Default::default()
        },
    );
    let (forward, forward_stats) = render(&mut gl, &c);
    c.settings.shading = Shading::Visibility;
    let (asked, stats) = render(&mut gl, &c);
    assert_eq!(forward_stats.visibility_fallback, None);
    assert!(!stats.visibility, "GL shaded through the visibility buffer");
    assert_eq!(stats.visibility_fallback, Some(Fallback::DepthLoad));
    assert_eq!(common::differing_pixels(&forward, &asked), 0.0, "the fallback is not the forward frame");
}

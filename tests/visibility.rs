//! Displacement's visibility buffer against the forward path: the same pictures (FLIP over
//! the model) on every model, in both tessellation modes, with either material path and every
//! lighting model, beside broken pictures that the same threshold refuses; which path `Auto`
//! takes, and the fallbacks, each said in the frame's stats.

mod common;

use common::bracket::Bracket;
use common::{Harness, flip_over_model};
use tessera::assets::models::BuiltinModel;
use tessera::gpu::ReadbackImage;
use tessera::render::materials::virtual_texture::VtConfig;
use tessera::render::tess::visibility::Fallback;
use tessera::render::{FrameStats, Offscreen};
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{AdaptiveTess, RenderSettings, Shading, SurfaceDetail, TessMode};

/// Table 7.1's frame: small triangles are what the visibility buffer is for.
const SIZE: (u32, u32) = (320, 180);

/// How much further from the reference (uniform 64 at twice the size, box-filtered down) the
/// visibility buffer may be than the forward path.
const TO_REFERENCE: Bracket = Bracket {
    name: "the visibility buffer is as close to the reference as the forward path",
    metric: "mean FLIP over the model against uniform 64 at 2×, less the forward path's",
    pass: 0.005,
    fail: 0.01,
    breakage: "derivatives ×2 (LOD bias 1); the bump-mapped normal lost",
};

/// Between the two paths where no reference is drawn (the lighting models, the level view,
/// the virtual texture, the cube and the terrain). The paths filter the relief's sub-pixel
/// edges differently: llvmpipe's sampler from each micro-triangle's plane, the shading pass by
/// probes from the surface's.
const FORWARD_GAP: Bracket = Bracket {
    name: "the visibility buffer draws near the forward path",
    metric: "mean FLIP over the model against the forward render",
    pass: 0.105,
    fail: 0.115,
    breakage: "derivatives ×2 (LOD bias 1); the bump-mapped normal lost; through the virtual texture, a mip too coarse",
};

/// The broken pictures of the sphere's adaptive frame: derivatives off by a factor of two (a
/// pixel step of 2/size taken as 1/size) and the bump-mapped normal lost (a tangent frame from
/// the wrong patch).
fn broken_settings(settings: RenderSettings) -> [(&'static str, RenderSettings); 2] {
    [
        ("derivatives ×2", RenderSettings { lod_bias: 1.0, ..settings }),
        ("no bump", RenderSettings { bump_scale: 0.0, ..settings }),
    ]
}

fn scene(model: BuiltinModel) -> Scene {
    Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() }).unwrap()
}

fn displaced(tess_mode: TessMode, shading: Shading) -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode,
        tess_level: 16,
        adaptive: AdaptiveTess { pixels: 1.0, ..Default::default() },
        shading,
        ..Default::default()
    }
}

fn render(h: &mut Harness, s: &Scene, settings: &RenderSettings) -> (ReadbackImage, FrameStats) {
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, s);
    let off = Offscreen::new(&h.gpu, &h.renderer, SIZE.0, SIZE.1);
    let out = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &Camera::default(), settings).expect("render");
    h.assert_no_errors();
    out
}

/// FLIP between the forward and the visibility render of `settings`, after checking that each
/// took the path it asked for.
fn forward_against_visibility(h: &mut Harness, s: &Scene, settings: &RenderSettings, background: [u8; 4]) -> f64 {
    let (forward, f) = render(h, s, &RenderSettings { shading: Shading::Forward, ..*settings });
    let (visible, v) = render(h, s, &RenderSettings { shading: Shading::Visibility, ..*settings });
    assert!(!f.visibility && v.visibility && v.visibility_fallback.is_none(), "{v:?}");
    flip_over_model(&forward, &visible, background)
}

/// Uniform 64 at twice the size, box-filtered down: the relief's sub-pixel detail averaged.
fn reference(h: &mut Harness, s: &Scene) -> ReadbackImage {
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, s);
    let off = Offscreen::new(&h.gpu, &h.renderer, SIZE.0 * 2, SIZE.1 * 2);
    let settings = RenderSettings { tess_level: 64, ..displaced(TessMode::Uniform, Shading::Forward) };
    let (image, _) =
        off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &Camera::default(), &settings).expect("render");
    h.assert_no_errors();
    image.half()
}

#[test]
fn the_visibility_buffer_is_as_close_to_the_reference_as_the_forward_path() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    for model in [BuiltinModel::Sphere, BuiltinModel::Cylinder] {
        let s = scene(model);
        let truth = reference(&mut h, &s);
        for mode in [TessMode::Adaptive, TessMode::Uniform] {
            let settings = displaced(mode, Shading::Visibility);
            let (forward, f) = render(&mut h, &s, &RenderSettings { shading: Shading::Forward, ..settings });
            let (visible, v) = render(&mut h, &s, &settings);
            assert!(!f.visibility && v.visibility && v.visibility_fallback.is_none(), "{v:?}");
            let to_forward = flip_over_model(&truth, &forward, background);
            let to_visible = flip_over_model(&truth, &visible, background);
            TO_REFERENCE.good(&format!("{} {mode:?}", model.name()), to_visible - to_forward);
            if mode == TessMode::Adaptive {
                for (what, broken) in broken_settings(settings) {
                    let error = flip_over_model(&truth, &render(&mut h, &s, &broken).0, background);
                    TO_REFERENCE.broken(&format!("{} {what}", model.name()), error - to_forward);
                }
            }
        }
    }
}

#[test]
fn every_model_draws_near_the_forward_path() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    for model in [BuiltinModel::Cube, BuiltinModel::Terrain] {
        let s = scene(model);
        for mode in [TessMode::Adaptive, TessMode::Uniform] {
            let error = forward_against_visibility(&mut h, &s, &displaced(mode, Shading::Visibility), background);
            FORWARD_GAP.good(&format!("{} {mode:?}", model.name()), error);
        }
        let settings = displaced(TessMode::Adaptive, Shading::Visibility);
        let (forward, _) = render(&mut h, &s, &RenderSettings { shading: Shading::Forward, ..settings });
        let (image, _) = render(&mut h, &s, &broken_settings(settings)[1].1);
        FORWARD_GAP
            .broken(&format!("{} adaptive, no bump", model.name()), flip_over_model(&forward, &image, background));
    }
}

#[test]
fn every_lighting_model_and_the_level_view_shade_the_same_through_it() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    let s = scene(BuiltinModel::Sphere);
    for lighting in tessera::render::pipelines::lighting::all() {
        let settings = RenderSettings { lighting, ..displaced(TessMode::Adaptive, Shading::Visibility) };
        FORWARD_GAP.good(&format!("{lighting:?}"), forward_against_visibility(&mut h, &s, &settings, background));
    }
    let levels = RenderSettings { show_tess_levels: true, ..displaced(TessMode::Adaptive, Shading::Visibility) };
    FORWARD_GAP.good("the level view", forward_against_visibility(&mut h, &s, &levels, background));
    let settings = displaced(TessMode::Adaptive, Shading::Visibility);
    let (forward, _) = render(&mut h, &s, &RenderSettings { shading: Shading::Forward, ..settings });
    for (what, broken) in broken_settings(settings) {
        let (image, _) = render(&mut h, &s, &broken);
        FORWARD_GAP.broken(what, flip_over_model(&forward, &image, background));
    }
}

#[test]
fn it_draws_the_same_through_the_virtual_texture() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    let s = scene(BuiltinModel::Sphere);
    let settings = displaced(TessMode::Adaptive, Shading::Forward);
    let config = VtConfig::default();
    let (forward, ..) = h.render_virtual(&s, &Camera::default(), &settings, SIZE, config);
    let visible_settings = RenderSettings { shading: Shading::Visibility, ..settings };
    let (visible, frames, stats) = h.render_virtual(&s, &Camera::default(), &visible_settings, SIZE, config);
    eprintln!("virtual texture: settled in {frames} frames, {stats:?}");
    assert!(frames < 64, "the visibility buffer's page requests did not settle the texture");
    FORWARD_GAP.good("through the virtual texture", flip_over_model(&forward, &visible, background));
    let mut coarse = Harness::with_config(|c| c.shaders = common::one_mip_too_coarse());
    let (wrong, ..) = coarse.render_virtual(&s, &Camera::default(), &visible_settings, SIZE, config);
    FORWARD_GAP.broken("through the virtual texture, a mip too coarse", flip_over_model(&forward, &wrong, background));
}

#[test]
fn auto_takes_it_for_small_triangles_and_says_why_it_falls_back() {
    let mut h = Harness::new();
    let s = scene(BuiltinModel::Sphere);
    let auto = |pixels, tess_mode, tess_level| RenderSettings {
        adaptive: AdaptiveTess { pixels, ..Default::default() },
        tess_level,
        ..displaced(tess_mode, Shading::Auto)
    };
    assert!(render(&mut h, &s, &auto(1.0, TessMode::Adaptive, 16)).1.visibility);
    assert!(!render(&mut h, &s, &auto(8.0, TessMode::Adaptive, 16)).1.visibility);
    assert!(render(&mut h, &s, &auto(1.0, TessMode::Uniform, 16)).1.visibility);
    assert!(!render(&mut h, &s, &auto(1.0, TessMode::Uniform, 1)).1.visibility);
    let normal_mapped = RenderSettings { detail: SurfaceDetail::NormalMap, ..auto(1.0, TessMode::Adaptive, 16) };
    assert_eq!(render(&mut h, &s, &normal_mapped).1.visibility_fallback, None);
    let wire = RenderSettings { wireframe: true, ..displaced(TessMode::Adaptive, Shading::Visibility) };
    let (_, stats) = render(&mut h, &s, &wire);
    assert!(!stats.visibility && stats.visibility_fallback == Some(Fallback::Wireframe), "{stats:?}");
    let mut single = Harness::with_config(|c| c.msaa = 1);
    let (_, stats) = render(&mut single, &s, &displaced(TessMode::Adaptive, Shading::Visibility));
    assert!(!stats.visibility && stats.visibility_fallback == Some(Fallback::Samples(1)), "{stats:?}");
}

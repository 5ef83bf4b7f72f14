//! The techniques that march the view ray through the height field (steep parallax mapping,
//! parallax occlusion mapping and its self-shadowing), checked against what their geometry
//! predicts: no depth, no change; a step moves by the pixels its height projects to; the mesh's
//! silhouette stays; through the virtual texture the same picture, once the pages their rays
//! land on have come.

mod common;

use std::path::PathBuf;

use common::bracket::Bracket;
use common::{H, Harness, W, flip_over_model};
use glam::Vec3;
use tessera::assets::models::BuiltinModel;
use tessera::gpu::ReadbackImage;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, SurfaceDetail};

const MARCHING: [SurfaceDetail; 3] = [SurfaceDetail::SteepParallax, SurfaceDetail::Pom, SurfaceDetail::PomShadow];

fn settings(detail: SurfaceDetail, ratio: f32) -> RenderSettings {
    RenderSettings { detail, displace_ratio: ratio, ..Default::default() }
}

fn scene(model: BuiltinModel, material: &str) -> Scene {
    Scene::load(&SceneSpec {
        model: ModelChoice::Builtin(model),
        material: Some(material.into()),
        ..Default::default()
    })
    .unwrap()
}

/// A material folder of `size`² maps: colour and height from functions of the texel.
fn material(name: &str, size: u32, color: impl Fn(u32, u32) -> [u8; 3], height: impl Fn(u32, u32) -> u16) -> String {
    let dir: PathBuf = common::output_dir().join(format!("parallax-material-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_fn(size, size, |x, y| image::Rgb(color(x, y))).save(dir.join("color.png")).unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(size, size, |x, y| image::Luma([height(x, y)]))
        .save(dir.join("height.png"))
        .unwrap();
    dir.display().to_string()
}

/// Where a marching technique should equal normal mapping (the sampler given derivatives does
/// not round as it does from its own).
const NO_DEPTH: Bracket = Bracket {
    name: "without depth every march is normal mapping",
    metric: "mean FLIP over the model against normal mapping",
    pass: 0.005,
    fail: 0.02,
    breakage: "the march on the bricks at ratio 0.1",
};

#[test]
fn without_depth_every_march_is_normal_mapping() {
    // Trilinear: the marches read the maps with their surface's derivatives given
    // (textureSampleGrad), and llvmpipe's anisotropic filter given derivatives is not its filter
    // from implicit ones (FLIP 0.011 apart at 8 taps with no depth at all).
    let mut h = Harness::with_config(|c| c.anisotropy = 1);
    let background = common::background(&mut h, &RenderSettings::default());
    let camera = Camera::default();
    let bricks = scene(BuiltinModel::Cube, "bricks");
    let cases = [
        // The bricks at ratio 0: the field has no depth anywhere.
        (&bricks, 0.0),
        // A height that is one constant, under a colour that is one too: wherever a ray lands
        // it reads the same maps.
        (&scene(BuiltinModel::Sphere, &material("constant", 16, |_, _| [180, 120, 70], |_, _| 40000)), 0.1),
    ];
    for (s, ratio) in cases {
        let normal = h.render(s, &camera, &settings(SurfaceDetail::NormalMap, ratio), W, H);
        for detail in MARCHING {
            let img = h.render(s, &camera, &settings(detail, ratio), W, H);
            NO_DEPTH.good(&format!("{detail:?} ratio {ratio}"), flip_over_model(&normal, &img, background));
        }
    }
    // With depth, each differs from normal mapping, and steep parallax from its refinement.
    let normal = h.render(&bricks, &camera, &settings(SurfaceDetail::NormalMap, 0.1), W, H);
    let mut images = Vec::new();
    for detail in MARCHING {
        let img = h.render(&bricks, &camera, &settings(detail, 0.1), W, H);
        NO_DEPTH.broken(&format!("{detail:?} on the bricks at ratio 0.1"), flip_over_model(&normal, &img, background));
        images.push(img);
    }
    let refined = flip_over_model(&images[0], &images[1], background);
    let shadowed = flip_over_model(&images[1], &images[2], background);
    eprintln!("steep against refined: FLIP {refined:.4}; shadowed against not: {shadowed:.4}");
    assert!(refined > 0.001 && shadowed > 0.001, "{refined} {shadowed}");
}

#[test]
fn the_silhouette_is_the_mesh_s_not_displacement_s() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let background = common::background(&mut h, &RenderSettings::default());
    let s = scene(BuiltinModel::Sphere, "bricks");
    let camera = Camera::default();
    let coverage = |h: &mut Harness, settings: &RenderSettings| -> Vec<bool> {
        h.render(&s, &camera, settings, W, H).covered(background)
    };
    let mesh = coverage(&mut h, &settings(SurfaceDetail::NormalMap, 0.1));
    let differ = |c: Vec<bool>| c.iter().zip(&mesh).filter(|(a, b)| a != b).count() as f64;
    for detail in MARCHING {
        SILHOUETTE.good(&format!("{detail:?}"), differ(coverage(&mut h, &settings(detail, 0.1))));
    }
    let displaced = RenderSettings { tess_level: 16, ..settings(SurfaceDetail::Displacement, 0.1) };
    SILHOUETTE.broken("displacement", differ(coverage(&mut h, &displaced)));
}

const SILHOUETTE: Bracket = Bracket {
    name: "parallax keeps the mesh's silhouette",
    metric: "pixels whose coverage differs from normal mapping's",
    pass: 0.0,
    fail: 50.0,
    breakage: "displacement at level 16",
};

/// The lowest row of the centre column (scanning up from the bottom, the near side) where the
/// picture shows the blue low ground instead of the red raised half.
fn step_row(img: &ReadbackImage) -> u32 {
    let x = img.width / 2;
    (0..img.height)
        .rev()
        .find(|&y| {
            let p = img.pixel(x, y);
            p[2] > 150 && p[0] < 100
        })
        .expect("the low ground shows")
}

#[test]
fn a_step_hides_the_ground_behind_it_as_its_height_projects() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    // The terrain grid: u along +X. The half u > 0.5 (x > 0) is raised and red, the rest low
    // and blue; a camera on the raised side looks down across the step at the low ground.
    let size = 256;
    let raised = |x: u32| x >= size / 2;
    let folder = material(
        "step",
        size,
        |x, _| if raised(x) { [220, 40, 30] } else { [30, 60, 220] },
        |x, _| if raised(x) { 65535 } else { 0 },
    );
    let s = scene(BuiltinModel::Terrain, &folder);
    let camera = Camera::looking_at(Vec3::new(1.2, 0.9, 0.0), Vec3::new(-0.3, 0.0, 0.0), 50f32.to_radians());
    let ratio = 0.1;
    // Normal mapping shows the low ground from the step's foot on; a march that meets the
    // raised half's top first hides the ground up to the line of sight over its edge, so the
    // ground shows from where the edge's top projects.
    let (w, h_px) = (160, 120);
    let project = |p: Vec3| {
        let c = camera.view_projection(w as f32 / h_px as f32).project_point3(p);
        (1.0 - c.y) / 2.0 * h_px as f32
    };
    let (foot, top) = (project(Vec3::ZERO), project(Vec3::new(0.0, ratio, 0.0)));
    let normal = step_row(&h.render(&s, &camera, &settings(SurfaceDetail::NormalMap, ratio), w, h_px));
    eprintln!("step: predicted last ground row {foot:.1} at the foot, {top:.1} over the edge; normal mapping {normal}");
    // The pixel whose centre lies just above the projected line is the last one of the ground.
    let expected = |row: f32| (row - 0.5).floor();
    assert!(
        (normal as f32 - expected(foot)).abs() <= 1.0,
        "normal mapping's ground ends at {normal}, predicted {foot}"
    );
    assert!(foot - top > 4.0, "the step projects to too few pixels to tell ({foot} against {top})");
    let off = |row: u32| f64::from((row as f32 - expected(top)).abs());
    for detail in MARCHING {
        let row = step_row(&h.render(&s, &camera, &settings(detail, ratio), w, h_px));
        STEP.good(&format!("{detail:?}"), off(row));
    }
    STEP.broken("normal mapping", off(normal));
}

const STEP: Bracket = Bracket {
    name: "a step hides the ground behind it as its height projects",
    metric: "rows between the last ground row and the line of sight over the step's edge",
    pass: 1.0,
    fail: 3.0,
    breakage: "normal mapping, whose ground ends at the step's foot",
};

#[test]
fn through_the_virtual_texture_the_march_settles_on_the_same_picture() {
    use tessera::render::materials::virtual_texture::VtConfig;
    // Trilinear on both paths: the driver's anisotropic filter and the virtual texture's own
    // probes differ by design (tests/virtual_texture.rs).
    let mut h = Harness::with_config(|c| c.anisotropy = 1);
    let mut coarse = Harness::with_config(|c| {
        c.anisotropy = 1;
        c.shaders = common::one_mip_too_coarse();
    });
    let background = common::background(&mut h, &RenderSettings::default());
    let s = scene(BuiltinModel::Cube, "bricks");
    let camera = Camera::default();
    for detail in MARCHING {
        let direct = h.render(&s, &camera, &settings(detail, 0.1), W, H);
        let config = VtConfig { slots: 64, ..Default::default() };
        let (paged, frames, stats) = h.render_virtual(&s, &camera, &settings(detail, 0.1), (W, H), config);
        eprintln!("{detail:?}: virtual against direct after {frames} frames ({:?})", stats[0]);
        assert!(stats[0].faults_last_frame == 0, "{detail:?}: still faulting: {:?}", stats[0]);
        PARALLAX_VT.good(&format!("{detail:?}"), flip_over_model(&direct, &paged, background));
        let (wrong, _, _) = coarse.render_virtual(&s, &camera, &settings(detail, 0.1), (W, H), config);
        PARALLAX_VT.broken(&format!("{detail:?}, a mip too coarse"), flip_over_model(&direct, &wrong, background));
    }
}

const PARALLAX_VT: Bracket = Bracket {
    name: "through the virtual texture the march draws as direct textures",
    metric: "mean FLIP over the model against the direct render, anisotropy 1",
    pass: 0.01,
    fail: 0.03,
    breakage: "the virtual texture read one mip too coarse",
};

const HEIGHTLESS_MATERIAL: Bracket = Bracket {
    name: "a material without height draws the height techniques as normal mapping",
    metric: "pixels that differ from normal mapping",
    pass: 0.0,
    fail: 100.0,
    breakage: "the same material with its height map",
};

#[test]
fn a_material_without_height_draws_the_height_techniques_as_normal_mapping() {
    // The bricks' colour and normal maps without their height map: the stand-in is flat, so
    // bump mapping and the parallax family have nothing to show and draw as normal mapping,
    // pixel for pixel; with the height map they must not.
    let dir = common::output_dir().join("parallax-material-no-height");
    std::fs::create_dir_all(&dir).unwrap();
    let bricks = tessera::assets::assets_dir().join("materials/bricks");
    for map in ["color.png", "normal.png"] {
        std::fs::copy(bricks.join(map), dir.join(map)).unwrap();
    }
    let mut h = Harness::new();
    let camera = Camera::default();
    let heightless = scene(BuiltinModel::Cube, dir.to_str().unwrap());
    let with_height = scene(BuiltinModel::Cube, "bricks");
    let normal_map = |s: &Scene, h: &mut Harness| h.render(s, &camera, &settings(SurfaceDetail::NormalMap, 0.1), W, H);
    let (plain, plain_height) = (normal_map(&heightless, &mut h), normal_map(&with_height, &mut h));
    let height_techniques = [SurfaceDetail::Bump, SurfaceDetail::Parallax, MARCHING[0], MARCHING[1], MARCHING[2]];
    for detail in height_techniques {
        let name = tessera::render::pipelines::techniques::info(detail).name;
        let drawn = h.render(&heightless, &camera, &settings(detail, 0.1), W, H);
        HEIGHTLESS_MATERIAL.good(name, common::differing_pixels(&drawn, &plain));
        let relief = h.render(&with_height, &camera, &settings(detail, 0.1), W, H);
        HEIGHTLESS_MATERIAL
            .broken(&format!("{name} with the height map"), common::differing_pixels(&relief, &plain_height));
    }
    // The note the log and the panel show names the technique and the material.
    let gpu_scene = h.renderer.upload_scene(&h.gpu, &heightless);
    let note = gpu_scene.fallback_note(SurfaceDetail::Pom).expect("a note for pom");
    assert!(note.contains("pom") && note.contains("no height map") && note.contains("normal mapping"), "{note}");
    assert_eq!(gpu_scene.fallback_note(SurfaceDetail::NormalMap), None);
    assert_eq!(h.renderer.upload_scene(&h.gpu, &with_height).fallback_note(SurfaceDetail::Pom), None);
    h.assert_no_errors();
}

/// The mean difference in the red channel (the hit's u, on the ramp below) over the pixels
/// both pictures draw the model at (neither is the clear colour).
fn mean_red_difference(a: &ReadbackImage, b: &ReadbackImage, background: [u8; 4]) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0u32);
    for (p, q) in a.rgba.chunks_exact(4).zip(b.rgba.chunks_exact(4)) {
        if p != background && q != background {
            sum += f64::from(p[0].abs_diff(q[0]));
            n += 1;
        }
    }
    assert!(n > 1000, "the ramp covers {n} pixels");
    sum / f64::from(n)
}

/// Halving steep parallax's steps, as a shader edit.
const STEPS: &str = "let n = clamp(steps, 1.0, f32(PARALLAX_MAX_STEPS));";
const HALF_THE_STEPS: &str = "let n = clamp(0.5 * steps, 1.0, f32(PARALLAX_MAX_STEPS));";

/// The gap grows with the depth, and halving the steps doubles it at every depth (measured on
/// lavapipe at ratios 0.02 to 0.1: 0.11 to 0.58, against 0.25 to 1.29 with half the steps).
const STEP_GAP: Bracket = Bracket {
    name: "steep parallax takes as many steps as the view asks",
    metric: "mean red difference from POM on the ramp at ratio 0.2, in 8-bit levels",
    pass: 2.0,
    fail: 2.5,
    breakage: "steep parallax with half its steps",
};

#[test]
fn steep_parallax_takes_as_many_steps_as_the_view_asks() {
    // A plane ramp rising along u, coloured by u (red): parallax occlusion mapping's refined
    // hit lies on it exactly, where steep parallax stops at the first of its steps below, so
    // the red of the two differs by the u the ray travels in a fraction of a step, on average
    // half of one: a march of fewer steps differs by more.
    let size = 256;
    let folder = material("ramp", size, |x, _| [x as u8, 128, 255 - x as u8], |x, _| (x * 257) as u16);
    let s = scene(BuiltinModel::Terrain, &folder);
    let camera = Camera::looking_at(Vec3::new(-1.4, 0.45, 0.0), Vec3::new(0.3, 0.0, 0.0), 40f32.to_radians());
    let gap = |h: &mut Harness| {
        let background = common::background(h, &RenderSettings::default());
        let steep = h.render(&s, &camera, &settings(SurfaceDetail::SteepParallax, 0.2), W, H);
        let pom = h.render(&s, &camera, &settings(SurfaceDetail::Pom, 0.2), W, H);
        mean_red_difference(&steep, &pom, background)
    };
    let full = gap(&mut Harness::with_config(|c| c.msaa = 1));
    let half = gap(&mut Harness::with_config(|c| {
        c.msaa = 1;
        c.shaders = common::shaders_with_edit("parallax_march.wgsl", STEPS, HALF_THE_STEPS);
    }));
    STEP_GAP.good("the march's steps", full);
    STEP_GAP.broken("half the steps", half);
}

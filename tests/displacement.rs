//! The displacement technique on the default adapter: the GPU pre-pass builds exactly the CPU
//! reference pattern, displacement behaves as a displacement should, and displaced meshes stay
//! closed.

mod common;

use common::bracket::Bracket;
use common::cracks::{back_face_pixels, crack_pixels, crack_settings};
use common::{H, Harness, W, covered, flip_over_model, reference_errors};
use glam::Vec3;
use tessera::assets::models::BuiltinModel;
use tessera::gpu::GpuContext;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, SurfaceDetail};
use tessera::tess::{MAX_LEVEL, TessPattern, triangle_count};

fn scene(model: BuiltinModel) -> Scene {
    Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() }).unwrap()
}

fn displaced(level: u32, ratio: f32) -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_level: level,
        displace_ratio: ratio,
        ..Default::default()
    }
}

fn read_buffer(gpu: &GpuContext, buffer: &wgpu::Buffer, bytes: u64) -> Vec<u8> {
    tessera::gpu::read_buffer(&gpu.device, &gpu.queue, buffer, bytes).unwrap()
}

#[test]
fn the_gpu_pre_pass_builds_the_cpu_reference_pattern_at_every_level() {
    let mut h = Harness::new();
    let cube = scene(BuiltinModel::Cube);
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &cube);
    let off = tessera::render::Offscreen::new(&h.gpu, &h.renderer, 4, 4);
    for level in 1..=MAX_LEVEL {
        let settings = displaced(level, 0.0);
        let (_, stats) = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &Camera::default(), &settings).unwrap();
        assert_eq!(stats.tess_level, level);
        assert_eq!(stats.triangles, 12 * u64::from(triangle_count(level)));
        let reference = TessPattern::new(level);
        let (points, indices) = h.renderer.displace_pass().pattern_buffers();
        let p = read_buffer(&h.gpu, points, reference.points.len() as u64 * 32);
        let words: Vec<u32> = bytemuck::cast_slice(&p).to_vec();
        for (i, pt) in reference.points.iter().enumerate() {
            let w = &words[8 * i..8 * i + 8];
            let bary = [f32::from_bits(w[4]), f32::from_bits(w[5]), f32::from_bits(w[6])];
            for k in 0..3 {
                assert!(
                    (f64::from(bary[k]) - pt.bary[k]).abs() < 1e-6,
                    "level {level} point {i}: {bary:?} vs {:?}",
                    pt.bary
                );
            }
            let kind = match pt.kind {
                tessera::tess::pattern::PointKind::Corner(c) => (0, c, 0),
                tessera::tess::pattern::PointKind::Edge { edge, step } => (1, edge, step),
                tessera::tess::pattern::PointKind::Interior => (2, w[1], w[2]),
            };
            assert_eq!((w[0], w[1], w[2]), kind, "level {level} point {i}");
            assert_eq!(w[3], level);
        }
        // The index list repeats for a draw group of patches, copy k offset by k patterns.
        let copies = tessera::render::tess::displacement::group_patches(level);
        let per_copy = reference.triangles.len() * 3;
        let idx = read_buffer(&h.gpu, indices, u64::from(copies) * per_copy as u64 * 4);
        let idx: &[u32] = bytemuck::cast_slice(&idx);
        let expected: Vec<u32> = reference.triangles.iter().flatten().copied().collect();
        assert_eq!(&idx[..per_copy], expected.as_slice(), "level {level}: triangles differ");
        let points = reference.points.len() as u32;
        for (k, copy) in idx.chunks(per_copy).enumerate() {
            let moved: Vec<u32> = expected.iter().map(|i| i + k as u32 * points).collect();
            assert_eq!(copy, moved.as_slice(), "level {level}: copy {k} of {copies}");
        }
    }
    h.assert_no_errors();
}

/// Tessellation at ratio 0 moves nothing; a small displacement, which level 1 (corners only)
/// cannot show, is told apart.
const RATIO_ZERO: Bracket = Bracket {
    name: "displacement at ratio 0 is level 1",
    metric: "mean FLIP over the model",
    pass: 0.002,
    fail: 0.006,
    breakage: "level 16 against level 1 at a ratio of 0.02",
};

#[test]
fn ratio_zero_at_any_level_renders_like_level_one() {
    let mut h = Harness::new();
    let bg = common::background(&mut h, &displaced(1, 0.0));
    for model in [BuiltinModel::Cube, BuiltinModel::Sphere] {
        let s = scene(model);
        let flat = h.render(&s, &Camera::default(), &displaced(1, 0.0), W, H);
        for level in [2, 7, 16] {
            let img = h.render(&s, &Camera::default(), &displaced(level, 0.0), W, H);
            RATIO_ZERO.good(&format!("{} level {level}", model.name()), flip_over_model(&flat, &img, bg));
        }
        let coarse = h.render(&s, &Camera::default(), &displaced(1, 0.02), W, H);
        let fine = h.render(&s, &Camera::default(), &displaced(16, 0.02), W, H);
        RATIO_ZERO.broken(&format!("{} at ratio 0.02", model.name()), flip_over_model(&coarse, &fine, bg));
    }
}

#[test]
fn positive_ratios_grow_the_silhouette_and_negative_ones_shrink_it() {
    let mut h = Harness::new();
    let settings = RenderSettings { show_normals: true, ..displaced(16, 0.0) };
    let bg = common::background(&mut h, &settings);
    for model in BuiltinModel::THESIS {
        let s = scene(model);
        let count = |h: &mut Harness, ratio: f32| {
            let img = h.render(&s, &Camera::default(), &RenderSettings { displace_ratio: ratio, ..settings }, W, H);
            covered(&img, bg).iter().filter(|c| **c).count()
        };
        let (zero, out, inward) = (count(&mut h, 0.0), count(&mut h, 0.15), count(&mut h, -0.15));
        eprintln!("{}: covered pixels {inward} (−0.15) < {zero} (0) < {out} (+0.15)", model.name());
        // Measured: the smallest change is 3.7 % (the cylinder and sphere inwards), the largest
        // 27 %; a bar of 2 % keeps about half of the smallest, and a displacement that is not
        // applied (no change at all) fails it.
        assert!(out > zero + zero / 50 && inward + zero / 50 < zero, "{}: {inward} {zero} {out}", model.name());
    }
}

fn crack_views() -> Vec<Camera> {
    [Vec3::new(1.9, 1.6, 3.6), Vec3::new(-3.0, -2.2, 2.0), Vec3::new(0.3, 4.2, 0.4), Vec3::new(3.9, 0.1, -1.5)]
        .into_iter()
        .map(|p| Camera::looking_at(p, Vec3::ZERO, 50f32.to_radians()))
        .collect()
}

const CRACK_RATIOS: [f32; 3] = [0.0, 0.1, -0.06];
const CRACK_LEVELS: [u32; 2] = [3, 8];

/// Crack pixels of `model` in each of the crack views: background enclosed by the silhouette,
/// plus back faces seen through the surface.
fn crack_counts(h: &mut Harness, model: BuiltinModel, level: u32, ratio: f32, watertight: bool) -> Vec<usize> {
    let s = scene(model);
    crack_views()
        .iter()
        .enumerate()
        .map(|(v, camera)| {
            let img = h.render(&s, camera, &crack_settings(displaced(level, ratio), watertight), 200, 200);
            let holes = crack_pixels(&img);
            if holes > 0 {
                let name = format!("crack-{}-{level}-{ratio}-{v}-watertight-{watertight}.png", model.name());
                common::save(&img, &common::output_dir().join(name));
            }
            holes
        })
        .collect()
}

/// Watertight displacement leaves no crack pixel in any view. The broken pictures: the
/// thesis' displacement (shared edge data off), whose faces move apart along their own normals
/// at the cube's hard edges and open at the cylinder's seam, and on every model each patch
/// displaced along its own face's normal, which its neighbours do not share.
const CRACKS: Bracket = Bracket {
    name: "displaced meshes are watertight",
    metric: "crack pixels in a view",
    pass: 0.0,
    fail: 100.0,
    breakage: "shared edge data off (cube, cylinder); each patch displaced along its face's normal (every model; the sphere outward)",
};

#[test]
fn displaced_meshes_are_watertight() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let mut faceted = Harness::with_config(|c| {
        c.msaa = 1;
        // Every point through the thesis' path, displaced along its face's normal.
        let face_normal = "normalize(cross((*c).position[1] - (*c).position[0], (*c).position[2] - (*c).position[0]))";
        c.shaders = common::shaders_with_edits(
            "techniques/displacement.wgsl",
            &[
                (
                    "if part.watertight == 0u {\n        return unwelded_input(c, b, n,",
                    "if true {\n        return unwelded_input(c, b, n,",
                ),
                ("d.direction = normalize(mix3((*c).normal, b));", &format!("d.direction = {face_normal};")),
            ],
        );
    });
    let least = |counts: Vec<usize>| *counts.iter().min().unwrap() as f64;
    for model in BuiltinModel::THESIS {
        for level in CRACK_LEVELS {
            for ratio in CRACK_RATIOS {
                let what = format!("{} level {level} ratio {ratio}", model.name());
                let counts = crack_counts(&mut h, model, level, ratio, true);
                CRACKS.good(&what, *counts.iter().max().unwrap() as f64);
                if ratio == 0.0 {
                    continue;
                }
                // A convex model's faces moved inward along their own normals fold over one
                // another instead of opening (measured: 0 to 3 pixels on the sphere).
                if ratio > 0.0 || model != BuiltinModel::Sphere {
                    let faceted_counts = crack_counts(&mut faceted, model, level, ratio, true);
                    CRACKS.broken(&format!("{what}, along the faces' normals"), least(faceted_counts));
                }
                if model != BuiltinModel::Sphere {
                    let thesis = crack_counts(&mut h, model, level, ratio, false);
                    CRACKS.broken(&format!("{what}, not watertight"), least(thesis));
                }
            }
        }
    }
}

#[test]
fn back_faces_seen_through_the_surface_are_counted() {
    // From inside the sphere every visible face is a back face: all of it must be flagged.
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let inside = Camera::looking_at(Vec3::ZERO, Vec3::X, 1.0);
    let settings = RenderSettings { cull_back_faces: false, flag_back_faces: true, ..displaced(3, 0.0) };
    let img = h.render(&scene(BuiltinModel::Sphere), &inside, &settings, 64, 64);
    assert_eq!(back_face_pixels(&img), 64 * 64);
}

const DISPLACEMENT_REFERENCES: Bracket = Bracket {
    name: "references: displacement",
    metric: "mean FLIP over the model against the reference PNG",
    pass: 0.01,
    fail: 0.03,
    breakage: "each case drawn at half its level",
};

#[test]
fn displacement_matches_its_references() {
    let mut h = Harness::new();
    let bg = common::background(&mut h, &RenderSettings::default());
    let cases = [
        ("cube", BuiltinModel::Cube, displaced(16, 0.1)),
        ("sphere", BuiltinModel::Sphere, displaced(8, 0.06)),
        ("cylinder", BuiltinModel::Cylinder, displaced(4, -0.08)),
        ("cube", BuiltinModel::Cube, RenderSettings { wireframe: true, ..displaced(6, 0.1) }),
    ];
    let name = |(model, _, s): &(&str, BuiltinModel, RenderSettings)| {
        let wire = if s.wireframe { "-wireframe" } else { "" };
        format!("{model}-displacement-{}{wire}", s.tess_level)
    };
    fn draw(h: &mut Harness, model: BuiltinModel, s: &RenderSettings) -> tessera::gpu::ReadbackImage {
        h.render(&scene(model), &Camera::default(), s, W, H)
    }
    let images: Vec<_> = cases.iter().map(|c| (name(c), draw(&mut h, c.1, &c.2))).collect();
    for (name, e) in reference_errors(&images, bg) {
        DISPLACEMENT_REFERENCES.good(&name, e);
    }
    for (case, (name, _)) in cases.iter().zip(&images) {
        let coarse = draw(&mut h, case.1, &RenderSettings { tess_level: case.2.tess_level / 2, ..case.2 });
        let reference = common::load_png(&common::reference_path(name));
        DISPLACEMENT_REFERENCES.broken(&format!("{name} at half the level"), flip_over_model(&reference, &coarse, bg));
    }
}

const SPHERE_64: Bracket = Bracket {
    name: "the sphere at level 64 has level 8's silhouette",
    metric: "share of level 8's covered pixels whose coverage differs, at 48×48",
    pass: 0.02,
    fail: 0.05,
    breakage: "the sphere at level 8 without its displacement",
};

#[test]
fn the_sphere_at_level_64_renders_without_errors() {
    // 5120 patches × 6144 = 31.5 million triangles: the thesis' heaviest case, kept tiny.
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let s = scene(BuiltinModel::Sphere);
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &s);
    let off = tessera::render::Offscreen::new(&h.gpu, &h.renderer, 48, 48);
    let mut render = |level, ratio| {
        let settings = displaced(level, ratio);
        off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &Camera::default(), &settings).unwrap()
    };
    let (img, stats) = render(64, 0.06);
    let (reference, _) = render(8, 0.06);
    let (undisplaced, _) = render(8, 0.0);
    h.assert_no_errors();
    assert_eq!(stats.triangles, 31_457_280);
    assert!(!stats.tess_clamped);
    // The same sphere as at level 8: the silhouettes of the two levels differ by a few edge
    // pixels at this size, a dropped or misplaced draw, or one without its displacement, by
    // a ring of them.
    let bg = img.pixel(0, 0);
    let differ = |a: &tessera::gpu::ReadbackImage| {
        let (a, b) = (covered(a, bg), covered(&reference, bg));
        let n = b.iter().filter(|c| **c).count();
        assert!(n > 300, "only {n} pixels covered");
        a.iter().zip(&b).filter(|(x, y)| x != y).count() as f64 / n as f64
    };
    SPHERE_64.good("level 64", differ(&img));
    SPHERE_64.broken("level 8 undisplaced", differ(&undisplaced));
}

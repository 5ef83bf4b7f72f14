//! The displacement technique on the default adapter: the GPU pre-pass builds exactly the CPU
//! reference pattern, displacement behaves as a displacement should, and displaced meshes stay
//! closed.

mod common;

use common::cracks::{back_face_pixels, crack_pixels, crack_settings};
use common::{H, Harness, W, check_references, covered, flip_mean};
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

/// Tessellation at ratio 0 moves nothing. Measured: at most 0.00016 (sphere, level 16); the
/// negative case below, the same comparison at a ratio of 0.02, lands above the bar.
const FLAT_FLIP: f32 = 0.002;

#[test]
fn ratio_zero_at_any_level_renders_like_level_one() {
    let mut h = Harness::new();
    for model in [BuiltinModel::Cube, BuiltinModel::Sphere] {
        let s = scene(model);
        let flat = h.render(&s, &Camera::default(), &displaced(1, 0.0), W, H);
        for level in [2, 7, 16] {
            let img = h.render(&s, &Camera::default(), &displaced(level, 0.0), W, H);
            let e = flip_mean(&flat, &img);
            eprintln!("{} level {level}: mean FLIP {e:.5} against level 1", model.name());
            assert!(e < FLAT_FLIP, "{} level {level}: mean FLIP {e}", model.name());
        }
        // The negative case: a small displacement, which level 1 (corners only) cannot show.
        let coarse = h.render(&s, &Camera::default(), &displaced(1, 0.02), W, H);
        let fine = h.render(&s, &Camera::default(), &displaced(16, 0.02), W, H);
        let e = flip_mean(&coarse, &fine);
        eprintln!("{} ratio 0.02: level 16 against level 1, mean FLIP {e:.5}", model.name());
        assert!(e > FLAT_FLIP, "{}: a displacement of 0.02 changed the frame by only {e}", model.name());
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

#[test]
fn displaced_meshes_are_watertight() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let mut cracked = Vec::new();
    for model in BuiltinModel::THESIS {
        for level in CRACK_LEVELS {
            for ratio in CRACK_RATIOS {
                let counts = crack_counts(&mut h, model, level, ratio, true);
                eprintln!("{} level {level} ratio {ratio}: crack pixels per view {counts:?}", model.name());
                if counts.iter().any(|&c| c > 0) {
                    cracked.push(format!("{} level {level} ratio {ratio}: {counts:?}", model.name()));
                }
            }
        }
    }
    assert!(cracked.is_empty(), "{cracked:#?}");
}

#[test]
fn the_thesis_displacement_cracks_and_the_crack_test_sees_it() {
    // The very loop of the crack test, with shared edge data off: the cube's faces move apart
    // along their own normals at every non-zero ratio, so every such case must show cracks.
    let mut h = Harness::with_config(|c| c.msaa = 1);
    for level in CRACK_LEVELS {
        for ratio in CRACK_RATIOS.into_iter().filter(|r| *r != 0.0) {
            let counts = crack_counts(&mut h, BuiltinModel::Cube, level, ratio, false);
            eprintln!("thesis-style cube, level {level} ratio {ratio}: crack pixels per view {counts:?}");
            assert!(counts.iter().sum::<usize>() > 0, "level {level} ratio {ratio}: no crack seen");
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

#[test]
fn displacement_matches_its_references() {
    let mut h = Harness::new();
    let bg = common::background(&mut h, &RenderSettings::default());
    let mut cases: Vec<_> =
        [(BuiltinModel::Cube, 16, 0.1), (BuiltinModel::Sphere, 8, 0.06), (BuiltinModel::Cylinder, 4, -0.08)]
            .into_iter()
            .map(|(model, level, ratio)| {
                let img = h.render(&scene(model), &Camera::default(), &displaced(level, ratio), W, H);
                (format!("{}-displacement-{level}", model.name()), img)
            })
            .collect();
    let wire = h.render(
        &scene(BuiltinModel::Cube),
        &Camera::default(),
        &RenderSettings { wireframe: true, ..displaced(6, 0.1) },
        W,
        H,
    );
    cases.push(("cube-displacement-6-wireframe".to_string(), wire));
    check_references(&cases, bg, common::REFERENCE_FLIP);
}

#[test]
fn the_sphere_at_level_64_renders_without_errors() {
    // 5120 patches × 6144 = 31.5 million triangles: the thesis' heaviest case, kept tiny.
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let s = scene(BuiltinModel::Sphere);
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &s);
    let off = tessera::render::Offscreen::new(&h.gpu, &h.renderer, 24, 24);
    let mut render = |level| {
        let settings = displaced(level, 0.06);
        off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &Camera::default(), &settings).unwrap()
    };
    let (img, stats) = render(64);
    let (reference, _) = render(8);
    h.assert_no_errors();
    assert_eq!(stats.triangles, 31_457_280);
    assert!(!stats.tess_clamped);
    // The same sphere as at level 8: the silhouettes of the two levels differ by a few edge
    // pixels at this size, a dropped or misplaced draw by the whole sphere.
    let bg = img.pixel(0, 0);
    let (a, b) = (covered(&img, bg), covered(&reference, bg));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    let n = b.iter().filter(|c| **c).count();
    eprintln!("level 64 against level 8 at 24×24: {differ} of {n} covered pixels differ");
    // Measured: 120 covered pixels, 0 differing.
    assert!(n > 60 && differ * 10 < n, "{differ} of {n} pixels differ");
}

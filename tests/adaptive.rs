//! Adaptive tessellation on the default adapter: displaced meshes stay closed over a camera
//! sweep where neighbouring patches get different levels and levels change between frames;
//! the picture is that of a fine uniform level for far fewer triangles; culling changes no
//! pixel; the domain pass draws the same through windows of its points; the triangle budget
//! holds.

mod common;

use common::bracket::Bracket;
use common::cracks::{MAGENTA, crack_pixels, crack_settings, enclosed_background};
use common::{H, Harness, W, flip_over_model};
use glam::Vec3;
use tessera::assets::models::BuiltinModel;
use tessera::gpu::ReadbackImage;
use tessera::render::FrameStats;
use tessera::render::Offscreen;
use tessera::render::tess::adaptive::AdaptiveStats;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{AdaptiveTess, InnerLevel, RenderSettings, SurfaceDetail, TessMode};

fn scene(model: BuiltinModel) -> Scene {
    Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() }).unwrap()
}

fn adaptive(pixels: f32, ratio: f32) -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode: TessMode::Adaptive,
        adaptive: AdaptiveTess { pixels, ..Default::default() },
        displace_ratio: ratio,
        ..Default::default()
    }
}

/// One frame and its stats (the frame's own adaptive counters).
fn render(
    h: &mut Harness,
    s: &Scene,
    camera: &Camera,
    settings: &RenderSettings,
    size: (u32, u32),
) -> (ReadbackImage, FrameStats) {
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, s);
    let off = Offscreen::new(&h.gpu, &h.renderer, size.0, size.1);
    let out = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, camera, settings).expect("render");
    h.assert_no_errors();
    out
}

fn adaptive_stats(stats: &FrameStats) -> AdaptiveStats {
    stats.adaptive.expect("an adaptive frame reports its counters")
}

/// From far to grazing-close: four directions at falling distances, then two views skimming
/// the top of the model. Every model fits the unit box, so 1.9 stays outside the cube's
/// corners (1.73) and their displacement.
fn sweep() -> Vec<Camera> {
    let mut views = Vec::new();
    for dir in
        [Vec3::new(0.5, 0.4, 0.9), Vec3::new(-0.8, -0.5, 0.4), Vec3::new(0.1, 1.0, 0.1), Vec3::new(0.9, 0.05, -0.4)]
    {
        for distance in [9.0, 4.0, 2.6, 1.9] {
            views.push(Camera::looking_at(dir.normalize() * distance, Vec3::ZERO, 50f32.to_radians()));
        }
    }
    views.push(Camera::looking_at(Vec3::new(2.2, 1.25, 0.4), Vec3::new(-1.0, 0.9, -0.2), 60f32.to_radians()));
    views.push(Camera::looking_at(Vec3::new(-0.3, 1.3, 2.1), Vec3::new(0.2, 0.95, -1.0), 60f32.to_radians()));
    views
}

const SWEEP_RATIOS: [f32; 2] = [0.1, -0.06];
/// Coarse enough at 200² that levels range over 1..64 along the sweep (the stats' histogram
/// shows it), so neighbouring patches meet at different levels. The terrain's patches are
/// small, so they take a finer target for as wide a range.
fn sweep_pixels(model: BuiltinModel) -> f32 {
    if model == BuiltinModel::Terrain { 1.5 } else { 3.0 }
}

/// Crack pixels of `model` at each view of the sweep: culling off over magenta, back faces
/// flagged, as the uniform crack test counts them.
fn sweep_cracks(h: &mut Harness, model: BuiltinModel, ratio: f32, watertight: bool) -> (Vec<usize>, [u32; 7]) {
    let s = scene(model);
    let mut histogram = [0; 7];
    let counts = sweep()
        .iter()
        .enumerate()
        .map(|(v, camera)| {
            let settings = crack_settings(adaptive(sweep_pixels(model), ratio), watertight);
            let (img, stats) = render(h, &s, camera, &settings, (200, 200));
            for (sum, n) in histogram.iter_mut().zip(adaptive_stats(&stats).histogram) {
                *sum += n;
            }
            // The terrain is an open sheet: from below and from its sides its back faces are
            // seen without any crack, so only background inside its outline counts.
            let holes = if model == BuiltinModel::Terrain { enclosed_background(&img) } else { crack_pixels(&img) };
            if holes > 0 {
                let name = format!("adaptive-crack-{}-{ratio}-{v}-watertight-{watertight}.png", model.name());
                common::save(&img, &common::output_dir().join(name));
            }
            holes
        })
        .collect();
    (counts, histogram)
}

/// The fault the sweep exists to catch on smooth meshes: each patch tessellates all three of
/// its edges at its first edge's level, so neighbours split a shared edge differently
/// (T-junctions).
fn patch_local_edge_levels() -> tessera::render::ShaderSource {
    common::shaders_with_edit(
        "tess_adaptive.wgsl",
        "clamp_level(adaptive_edges[e[1].id].level * k),\n        clamp_level(adaptive_edges[e[2].id].level * k),",
        "clamp_level(adaptive_edges[e[0].id].level * k),\n        clamp_level(adaptive_edges[e[0].id].level * k),",
    )
}

/// Watertight adaptive meshes show no hole over the sweep; with the fault their edges rely on
/// (measured on lavapipe: the cube 17 304 and the cylinder 8479 without the shared-edge rule,
/// the sphere 5931 and the terrain 2720 with T-junctions) they must. The far views (the model
/// 48 pixels wide) and some close ones resolve no fault's gap at 200², so the bar is on the
/// sum over the views, and holes must show in at least half of them.
const SWEEP_CRACKS: Bracket = Bracket {
    name: "adaptive meshes are watertight over a camera sweep",
    metric: "crack pixels summed over the sweep's 18 views",
    pass: 0.0,
    fail: 1000.0,
    breakage: "the cube and cylinder without the shared-edge rule, the sphere and terrain with T-junctions",
};

#[test]
fn adaptive_meshes_are_watertight_over_a_camera_sweep() {
    // The sphere and the cylinder have a uv seam (their first and last columns meet with
    // different u), the cube hard edges: both kinds of shared edge are swept; the terrain is
    // an open grid, seen from above and below.
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let mut t_junctions = Harness::with_config(|c| {
        c.msaa = 1;
        c.shaders = patch_local_edge_levels();
    });
    for model in BuiltinModel::ALL {
        for ratio in SWEEP_RATIOS {
            let (counts, histogram) = sweep_cracks(&mut h, model, ratio, true);
            eprintln!("{} ratio {ratio}: patches by level {histogram:?}", model.name());
            // Neighbouring patches must meet at different levels somewhere in the sweep.
            assert!(histogram.iter().filter(|&&n| n > 0).count() >= 3, "{}: levels {histogram:?}", model.name());
            SWEEP_CRACKS
                .good(&format!("{} ratio {ratio}: {counts:?}", model.name()), counts.iter().sum::<usize>() as f64);
        }
        // Hard edges and seams rely on the shared-edge rule; smooth, seamless edges on both
        // sides tessellating an edge alike.
        let (fault, counts) = match model {
            BuiltinModel::Cube | BuiltinModel::Cylinder => {
                ("no shared-edge rule", sweep_cracks(&mut h, model, SWEEP_RATIOS[0], false).0)
            }
            _ => ("T-junctions", sweep_cracks(&mut t_junctions, model, SWEEP_RATIOS[0], true).0),
        };
        let seen = counts.iter().filter(|&&c| c > 0).count();
        assert!(2 * seen >= counts.len(), "{} with {fault}: holes in {seen} views only: {counts:?}", model.name());
        SWEEP_CRACKS.broken(&format!("{} with {fault}: {counts:?}", model.name()), counts.iter().sum::<usize>() as f64);
    }
}

/// Segments of about a third of a pixel: at 160×120 the sphere's patches are a few pixels
/// wide, and relief finer than a pixel still moves what a pixel shows.
const QUALITY_PIXELS: f32 = 0.35;
/// FLIP above uniform 32's own (its aliasing floor at this size: 0.144 on the sphere, 0.116 on
/// the cylinder, on lavapipe), with 6 % and 37 % of uniform 32's triangles; normal mapping has
/// the texture but not the relief.
const QUALITY: Bracket = Bracket {
    name: "adaptive looks like uniform 32",
    metric: "mean FLIP over the model against uniform 32 at 2×, above uniform 32's own",
    pass: 0.01,
    fail: 0.06,
    breakage: "normal mapping",
};

#[test]
fn adaptive_looks_like_a_fine_uniform_level_for_far_fewer_triangles() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    for model in [BuiltinModel::Sphere, BuiltinModel::Cylinder] {
        let s = scene(model);
        let camera = Camera::default();
        let uniform = RenderSettings { tess_mode: TessMode::Uniform, tess_level: 32, ..adaptive(1.0, 0.1) };
        // The reference: uniform 32 at twice the size, box-filtered down, which averages out
        // the aliasing of relief finer than a pixel.
        let reference = render(&mut h, &s, &camera, &uniform, (2 * W, 2 * H)).0.half();
        let (fine, fine_stats) = render(&mut h, &s, &camera, &uniform, (W, H));
        let (img, stats) = render(&mut h, &s, &camera, &adaptive(QUALITY_PIXELS, 0.1), (W, H));
        let normal_mapped = RenderSettings { detail: SurfaceDetail::NormalMap, ..uniform };
        let (flat, _) = render(&mut h, &s, &camera, &normal_mapped, (W, H));
        let floor = flip_over_model(&reference, &fine, background);
        let (error, wrong) =
            (flip_over_model(&reference, &img, background), flip_over_model(&reference, &flat, background));
        eprintln!(
            "{}: adaptive {} triangles FLIP {error:.4}; uniform 32 {} triangles FLIP {floor:.4}; normal mapping FLIP {wrong:.4}",
            model.name(),
            stats.triangles,
            fine_stats.triangles
        );
        QUALITY.good(model.name(), error - floor);
        QUALITY.broken(&format!("{}, normal mapping", model.name()), wrong - floor);
        assert!(stats.triangles * 2 < fine_stats.triangles, "{}: {} triangles", model.name(), stats.triangles);
    }
}

const CULLING: Bracket = Bracket {
    name: "culling changes no pixel",
    metric: "pixels that differ from the frame without culling",
    pass: 0.0,
    fail: 20.0,
    breakage: "levels a little finer (1.8 px a segment for 2)",
};

#[test]
fn culling_drops_patches_and_changes_no_pixel() {
    let mut h = Harness::new();
    let s = scene(BuiltinModel::Sphere);
    // Close to the sphere: most of it is outside the view, and half of it faces away.
    let camera = Camera::looking_at(Vec3::new(0.4, 0.3, 1.8), Vec3::new(0.9, 0.2, 0.0), 50f32.to_radians());
    let culled = adaptive(2.0, 0.1);
    let kept = RenderSettings { adaptive: AdaptiveTess { cull_patches: false, ..culled.adaptive }, ..culled };
    let (a, sa) = render(&mut h, &s, &camera, &culled, (W, H));
    let (b, sb) = render(&mut h, &s, &camera, &kept, (W, H));
    let (sa, sb) = (adaptive_stats(&sa), adaptive_stats(&sb));
    eprintln!("culled: {sa:?}\nkept: {sb:?}");
    let patches = BuiltinModel::Sphere.triangle_count() as u32;
    assert!(sa.patches_culled > patches / 2, "{} of {patches} culled", sa.patches_culled);
    assert_eq!(sb.patches_culled, 0);
    assert!(sa.triangles < sb.triangles / 2);
    let culled_frustum_only = RenderSettings { cull_back_faces: false, ..culled };
    let kept_no_back = RenderSettings { cull_back_faces: false, ..kept };
    let (c, _) = render(&mut h, &s, &camera, &culled_frustum_only, (W, H));
    let (d, _) = render(&mut h, &s, &camera, &kept_no_back, (W, H));
    CULLING.good("back faces", common::differing_pixels(&a, &b));
    CULLING.good("frustum", common::differing_pixels(&c, &d));
    // The comparison sees a change far smaller than a missing patch: levels a little finer.
    let (finer, _) = render(&mut h, &s, &camera, &adaptive(1.8, 0.1), (W, H));
    CULLING.broken("1.8 px a segment", common::differing_pixels(&a, &finer));
}

const WINDOWS: Bracket = Bracket {
    name: "the domain pass draws the same through windows",
    metric: "pixels that differ from the one-window frame",
    pass: 0.0,
    fail: 20.0,
    breakage: "levels a little finer (0.45 px a segment for 0.5)",
};

#[test]
fn the_domain_pass_draws_the_same_through_windows_of_its_points() {
    // 2¹⁴ points a window, where one storage binding holds 2²¹: a patch has at least half as
    // many points as triangles, so the frame below spans four windows or more.
    const WINDOW: u64 = 1 << 14;
    let mut h = Harness::new();
    let mut windowed = Harness::with_config(|c| c.adaptive_window_points = Some(WINDOW));
    let s = scene(BuiltinModel::Sphere);
    let camera = Camera::looking_at(Vec3::new(1.2, 0.9, 2.2), Vec3::ZERO, 50f32.to_radians());
    let settings = adaptive(0.5, 0.1);
    let (whole, stats) = render(&mut h, &s, &camera, &settings, (W, H));
    let (parts, _) = render(&mut windowed, &s, &camera, &settings, (W, H));
    let triangles = adaptive_stats(&stats).triangles;
    assert!(triangles > 8 * WINDOW, "{triangles} triangles: too few points to span windows");
    WINDOWS.good("2^14 points a window", common::differing_pixels(&whole, &parts));
    // The comparison sees a change far smaller than a window's points lost or misplaced.
    let (finer, _) = render(&mut h, &s, &camera, &adaptive(0.45, 0.1), (W, H));
    WINDOWS.broken("0.45 px a segment", common::differing_pixels(&whole, &finer));
}

#[test]
fn a_budget_the_adapter_cannot_hold_fails_headless_and_draws_uniform_levels_in_a_window() {
    let mut h = Harness::new();
    let limits = h.gpu.device.limits();
    let binding = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    // 2²⁴ triangles' emitted indices: 201 MB, over lavapipe's 128 MiB binding.
    let budget: u32 = 1 << 24;
    if u64::from(budget) * 12 <= binding {
        eprintln!("this adapter binds {binding} bytes: every budget fits, nothing to refuse");
        return;
    }
    let s = scene(BuiltinModel::Cube);
    let camera = Camera::default();
    let settings = RenderSettings { adaptive: AdaptiveTess { budget, ..Default::default() }, ..adaptive(1.0, 0.1) };
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &s);
    let off = Offscreen::new(&h.gpu, &h.renderer, W, H);
    let Err(e) = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, &settings) else {
        panic!("a frame of an adaptive budget this adapter cannot hold");
    };
    let e = format!("{e:#}");
    assert!(e.contains("adaptive tessellation is unavailable") && e.contains("--tess-budget"), "{e}");
    // The window's frame driver draws uniform levels instead, and its stats say why.
    let view = (&off.targets, &off.view);
    let stats = h.renderer.draw_frame(&h.gpu, &mut gpu_scene, view, (&camera, &settings), Default::default()).unwrap();
    h.assert_no_errors();
    assert!(stats.adaptive_unavailable && !stats.tess_adaptive && stats.tess_level > 0, "{stats:?}");
    // A budget it can hold: adaptive, and nothing to say.
    let fits = adaptive(1.0, 0.1);
    let stats = h.renderer.draw_frame(&h.gpu, &mut gpu_scene, view, (&camera, &fits), Default::default()).unwrap();
    assert!(!stats.adaptive_unavailable && stats.tess_adaptive, "{stats:?}");
}

#[test]
fn the_budget_lowers_every_level_and_keeps_the_mesh_closed() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let s = scene(BuiltinModel::Sphere);
    let camera = Camera::looking_at(Vec3::new(1.2, 0.9, 2.2), Vec3::ZERO, 50f32.to_radians());
    let free = RenderSettings { clear_color: MAGENTA, cull_back_faces: false, ..adaptive(1.0, 0.1) };
    let (_, unbounded) = render(&mut h, &s, &camera, &free, (160, 160));
    let unbounded = adaptive_stats(&unbounded);
    assert!(!unbounded.budget_scaled, "{unbounded:?}");
    let budget = (unbounded.triangles / 5) as u32;
    let tight = RenderSettings { adaptive: AdaptiveTess { budget, ..free.adaptive }, ..free };
    let (img, stats) = render(&mut h, &s, &camera, &tight, (160, 160));
    let a = adaptive_stats(&stats);
    eprintln!("unbounded {unbounded:?}\nbudget {budget}: {a:?}");
    assert!(a.budget_scaled && a.patches_dropped == 0, "{a:?}");
    assert!(a.triangles <= u64::from(budget) && a.triangles > u64::from(budget) / 3, "{a:?}");
    BUDGET_HOLES.good("a fifth of the triangles", enclosed_background(&img) as f64);
    let mut t_junctions = Harness::with_config(|c| {
        c.msaa = 1;
        c.shaders = patch_local_edge_levels();
    });
    let (broken, _) = render(&mut t_junctions, &s, &camera, &tight, (160, 160));
    BUDGET_HOLES.broken("a fifth of the triangles, T-junctions", enclosed_background(&broken) as f64);
}

const BUDGET_HOLES: Bracket = Bracket {
    name: "the budget keeps the mesh closed",
    metric: "hole pixels (background inside the silhouette)",
    pass: 0.0,
    fail: 5.0,
    breakage: "the same budget with T-junctions",
};

/// A debug colour (0..1, as shown) in the bytes an image stores.
fn srgb8(shown: [f32; 3]) -> [u8; 3] {
    shown.map(|c| (c * 255.0).round() as u8)
}

#[test]
fn the_level_view_shows_each_level_in_its_legend_colour() {
    use tessera::render::tess::adaptive::LEVEL_COLOURS;
    let mut h = Harness::new();
    let s = scene(BuiltinModel::Cube);
    let centre = |settings: &RenderSettings, h: &mut Harness| {
        let (img, _) = render(h, &s, &Camera::default(), settings, (W, H));
        let p = img.pixel(W / 2, H / 2);
        [p[0], p[1], p[2]]
    };
    let distance =
        |got: [u8; 3], want: [u8; 3]| f64::from(got.iter().zip(want).map(|(g, w)| g.abs_diff(w)).max().unwrap());
    // Uniform levels: every point of every patch at one level, so the face is one colour.
    let buckets = [(1, 0), (3, 1), (4, 2), (8, 3), (16, 4), (32, 5), (64, 6)];
    for (i, (level, bucket)) in buckets.into_iter().enumerate() {
        let settings = RenderSettings {
            detail: SurfaceDetail::Displacement,
            tess_level: level,
            show_tess_levels: true,
            ..Default::default()
        };
        let got = centre(&settings, &mut h);
        LEVEL_VIEW.good(&format!("level {level}"), distance(got, srgb8(LEVEL_COLOURS[bucket])));
        // The wrong level: the next bucket's colour.
        let next = buckets[(i + 1) % buckets.len()];
        LEVEL_VIEW.broken(&format!("level {level} as {}", next.0), distance(got, srgb8(LEVEL_COLOURS[next.1])));
    }
}

const LEVEL_VIEW: Bracket = Bracket {
    name: "the level view shows each level in its legend colour",
    metric: "largest channel distance from the legend colour at the centre, in 8-bit levels",
    pass: 1.0,
    fail: 16.0,
    breakage: "each level held to the next level's colour",
};

/// A folder holding a colour map and a height map of one grey everywhere.
fn flat_material(height: u16) -> std::path::PathBuf {
    let dir = common::output_dir().join(format!("flat-material-{height}"));
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([150, 120, 90])).save(dir.join("color.png")).unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(8, 8, image::Luma([height]))
        .save(dir.join("height.png"))
        .unwrap();
    dir
}

fn without_flatness(settings: &RenderSettings) -> RenderSettings {
    RenderSettings { adaptive: AdaptiveTess { flatness: false, ..settings.adaptive }, ..*settings }
}

#[test]
fn a_flat_height_map_is_drawn_at_level_one_and_looks_the_same() {
    let mut h = Harness::new();
    let background = common::background(&mut h, &RenderSettings::default());
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Sphere),
        material: Some(flat_material(40000).display().to_string()),
        ..Default::default()
    };
    let s = Scene::load(&spec).unwrap();
    let on = adaptive(tessera::settings::DEFAULT_TESS_PIXELS, 0.1);
    let (flat, flat_stats) = render(&mut h, &s, &Camera::default(), &on, (W, H));
    let (full, full_stats) = render(&mut h, &s, &Camera::default(), &without_flatness(&on), (W, H));
    let (a, b) = (adaptive_stats(&flat_stats), adaptive_stats(&full_stats));
    eprintln!("flatness on: {a:?}\noff: {b:?}");
    // Every drawn patch is one triangle at level 1, flat on account of its heights alone.
    let drawn: u32 = a.histogram.iter().sum();
    assert_eq!(a.histogram[0], drawn, "{a:?}");
    assert_eq!(a.triangles, u64::from(drawn));
    assert!(a.patches_flat > 0 && b.patches_flat == 0, "{a:?} {b:?}");
    assert!(b.triangles > 20 * a.triangles, "{b:?}");
    // The same surface: a constant height displaces a level-1 patch as a fine one, to within
    // how far its interpolated directions bow (which the rule counts).
    FLATNESS.good("a constant height at level 1", flip_over_model(&full, &flat, background));
    // Level 1 without its displacement: a flatness rule that dropped the height.
    let (undisplaced, _) =
        render(&mut h, &s, &Camera::default(), &RenderSettings { displace_ratio: 0.0, ..on }, (W, H));
    FLATNESS.broken("a constant height, undisplaced", flip_over_model(&full, &undisplaced, background));
}

/// The flatness rule changes nothing one sees.
const FLATNESS: Bracket = Bracket {
    name: "the flatness rule changes nothing one sees",
    metric: "mean FLIP over the model against the frame without the rule",
    pass: 0.01,
    fail: 0.03,
    breakage: "a constant height drawn undisplaced; the terrain at level 1 everywhere",
};

#[test]
fn the_terrain_s_lakes_are_flat_and_the_rule_changes_nothing_one_sees() {
    use tessera::render::materials::virtual_texture::VtConfig;
    let mut h = Harness::new();
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Terrain),
        material: Some(tessera::scene::DEFAULT_TERRAIN_MATERIAL.into()),
        ..Default::default()
    };
    let s = Scene::load(&spec).unwrap();
    let camera = spec.model.default_camera();
    let on = adaptive(1.0, tessera::vt::procedural_terrain::DISPLACE_RATIO);
    let mut frame = |settings: &RenderSettings| {
        let mut gpu_scene = h.renderer.upload_scene_virtual(&h.gpu, &s, VtConfig::default()).unwrap();
        let off = Offscreen::new(&h.gpu, &h.renderer, W, H);
        off.settle(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, settings, 64).expect("settle");
        let out = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, settings).expect("render");
        h.assert_no_errors();
        out
    };
    let (with, with_stats) = frame(&on);
    let (without, without_stats) = frame(&without_flatness(&on));
    let level_one = RenderSettings { tess_mode: TessMode::Uniform, tess_level: 1, ..on };
    let (coarse, _) = frame(&level_one);
    let background = without.pixel(0, 0);
    let (a, b) = (adaptive_stats(&with_stats), adaptive_stats(&without_stats));
    let (error, wrong) = (flip_over_model(&without, &with, background), flip_over_model(&without, &coarse, background));
    eprintln!("terrain: with the rule {a:?}\nwithout {b:?}");
    assert!(a.patches_flat > 100 && a.triangles < b.triangles, "{a:?} {b:?}");
    FLATNESS.good("the terrain", error);
    FLATNESS.broken("the terrain at level 1 everywhere", wrong);
}

const LOW_HOLES: Bracket = Bracket {
    name: "flying low over the terrain shows no hole",
    metric: "hole pixels (background inside the outline): in a view; broken, over the three",
    pass: 0.0,
    fail: 5.0,
    breakage: "the same views with T-junctions",
};

#[test]
fn flying_low_over_the_terrain_shows_no_hole() {
    use tessera::render::materials::virtual_texture::VtConfig;
    use tessera::vt::procedural_terrain::{DISPLACE_RATIO, ProceduralTerrain};
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Terrain),
        material: Some(tessera::scene::DEFAULT_TERRAIN_MATERIAL.into()),
        ..Default::default()
    };
    let s = Scene::load(&spec).unwrap();
    let shape = ProceduralTerrain::new(tessera::vt::procedural_terrain::DEFAULT_SIZE, 1).unwrap();
    // The highest ground near (x, z), where a camera can fly without meeting a hill.
    let ground = |x: f32, z: f32| tessera::bench::fly_through::highest_ground_near(&shape, x, z, 0.04);
    let settings = crack_settings(adaptive(1.0, DISPLACE_RATIO), true);
    let mut t_junctions = Harness::with_config(|c| {
        c.msaa = 1;
        c.shaders = patch_local_edge_levels();
    });
    let mut broken = 0.0;
    for (x, z, look) in [
        (0.0, 0.9, Vec3::new(0.1, 0.0, -0.6)),
        (-0.5, 0.2, Vec3::new(0.3, 0.0, -0.5)),
        (0.6, -0.6, Vec3::new(-0.6, 0.0, 0.2)),
    ] {
        let eye = Vec3::new(x, ground(x, z) + 0.03, z);
        let camera = Camera::looking_at(eye, eye + look - Vec3::new(0.0, 0.05, 0.0), 60f32.to_radians());
        let holes = |h: &mut Harness| {
            let mut gpu_scene = h.renderer.upload_scene_virtual(&h.gpu, &s, VtConfig::default()).unwrap();
            let off = Offscreen::new(&h.gpu, &h.renderer, 200, 150);
            off.settle(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, &settings, 64).expect("settle");
            let (img, _) = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, &camera, &settings).expect("render");
            h.assert_no_errors();
            enclosed_background(&img) as f64
        };
        LOW_HOLES.good(&format!("at {eye}"), holes(&mut h));
        broken += holes(&mut t_junctions);
    }
    LOW_HOLES.broken("the three views, T-junctions", broken);
}

/// A face-on right triangle, the example: tiled by right triangles with legs of s
/// pixels it takes 2A/s² of them. The finest-outer inner level follows the hypotenuse and made
/// 3.4 times that (777 where 225 tile it); the area's inner level comes within 1.5 times, as
/// the CPU tessellator counts for its levels (267).
const INNER_LEVEL: Bracket = Bracket {
    name: "the inner level follows the patch area",
    metric: "triangles over the 225 that tile the triangle",
    pass: 1.5,
    fail: 2.5,
    breakage: "the inner level following the finest outer level",
};

#[test]
fn the_inner_level_follows_the_patch_area() {
    let dir = common::output_dir().join("right-triangle");
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("right-triangle.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n").unwrap();
    let s = Scene::load(&SceneSpec { model: ModelChoice::File(obj), ..Default::default() }).unwrap();
    let p = s.mesh.vertices.iter().map(|v| Vec3::from(v.position)).collect::<Vec<_>>();
    let (leg, centre) = ((p[1] - p[0]).length(), (p[0] + p[1] + p[2]) / 3.0);
    let (fov, distance) = (50f32.to_radians(), 3.0 * leg);
    let camera = Camera::looking_at(centre + Vec3::Z * distance, centre, fov);
    // The target that makes 225 tiling triangles, from the level rule's own pixels per length.
    let pixels_per_length = H as f32 / (2.0 * (fov / 2.0).tan()) / distance;
    let area_px = 0.5 * (leg * pixels_per_length).powi(2);
    let tiling = 225.0;
    let pixels = (2.0 * area_px / tiling).sqrt();
    let count = |h: &mut Harness, inner: InnerLevel| {
        let mut settings = without_flatness(&adaptive(pixels, 0.1));
        settings.adaptive.inner = inner;
        adaptive_stats(&render(h, &s, &camera, &settings, (W, H)).1).triangles as f32 / tiling
    };
    let mut h = Harness::new();
    let (area, finest) = (count(&mut h, InnerLevel::Area), count(&mut h, InnerLevel::Finest));
    eprintln!("{pixels:.1} px a segment: area {area:.2}×, finest {finest:.2}× the tiling's {tiling} triangles");
    assert!(area >= 1.0, "area rule: {area:.2}× the tiling, fewer triangles than tile it");
    INNER_LEVEL.good("the area rule", f64::from(area));
    INNER_LEVEL.broken("the finest outer level", f64::from(finest));
}

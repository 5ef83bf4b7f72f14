//! Frame tests on the default adapter (lavapipe in CI): reference images compared by mean FLIP,
//! and properties that compare frames with each other.

mod common;

use common::{H, Harness, W, background, check_references, covered, flip_mean, flip_mean_masked};
use tessera::assets::models::BuiltinModel;
use tessera::render::RendererConfig;
use tessera::scene::camera::Camera;
use tessera::scene::material::MapOverrides;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, SurfaceDetail};

fn spec(model: BuiltinModel, material: Option<&str>) -> SceneSpec {
    SceneSpec {
        model: ModelChoice::Builtin(model),
        material: material.map(str::to_string),
        overrides: MapOverrides::default(),
    }
}

fn settings(detail: SurfaceDetail) -> RenderSettings {
    RenderSettings { detail, ..Default::default() }
}

#[test]
fn every_model_and_technique_matches_its_reference() {
    let mut h = Harness::new();
    let bg = background(&mut h, &RenderSettings::default());
    // Displacement has references of its own, at several levels (tests/displacement.rs).
    let cases: Vec<_> = BuiltinModel::THESIS
        .into_iter()
        .flat_map(|model| [SurfaceDetail::BlinnPhong, SurfaceDetail::NormalMap].map(move |t| (model, t)))
        .map(|(model, t)| {
            (
                format!("{}-{}", model.name(), tessera::render::pipelines::techniques::info(t).name),
                h.render_spec(&spec(model, None), &settings(t)),
            )
        })
        .collect();
    check_references(&cases, bg, common::REFERENCE_FLIP);
}

/// How far above the reference threshold the closest wrong technique must land: the check
/// has to tell the techniques apart with room to spare, not by a hair.
const NEGATIVE_MARGIN: f32 = 3.0;

#[test]
fn the_reference_check_tells_blinn_phong_from_normal_mapping() {
    // The negative control of the test above: on every model, normal mapping and Blinn-Phong
    // differ by only a few levels on the model's pixels; the check must still reject one
    // technique's render against the other's reference.
    let mut h = Harness::new();
    let bg = background(&mut h, &RenderSettings::default());
    for model in BuiltinModel::THESIS {
        let reference = format!("tests/references/{}-blinn-phong.png", model.name());
        let bp = common::load_png(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(reference));
        let nm = h.render_spec(&spec(model, None), &settings(SurfaceDetail::NormalMap));
        let e = common::flip_over_model(&bp, &nm, bg);
        eprintln!("{}: normal mapping against the Blinn-Phong reference, FLIP over the model {e:.5}", model.name());
        assert!(e > NEGATIVE_MARGIN * common::REFERENCE_FLIP, "{}: only {e}", model.name());
    }
}

#[test]
fn switches_match_their_references() {
    let mut h = Harness::new();
    let bg = background(&mut h, &RenderSettings::default());
    let sphere = spec(BuiltinModel::Sphere, Some("cobblestone"));
    let cases = [
        ("sphere-cobblestone-normal-map", RenderSettings::default()),
        ("sphere-cobblestone-show-normals", RenderSettings { show_normals: true, ..Default::default() }),
        ("sphere-cobblestone-no-color-texture", RenderSettings { color_texture: false, ..Default::default() }),
        ("sphere-cobblestone-wireframe", RenderSettings { wireframe: true, ..Default::default() }),
    ];
    let cases: Vec<_> = cases.into_iter().map(|(name, s)| (name.to_string(), h.render_spec(&sphere, &s))).collect();
    check_references(&cases, bg, common::REFERENCE_FLIP);
}

#[test]
fn switches_change_the_frame() {
    // Guards the references above: each switch must make a visible difference.
    let mut h = Harness::new();
    let sphere = spec(BuiltinModel::Sphere, None);
    let base = h.render_spec(&sphere, &RenderSettings::default());
    let model = covered(&base, background(&mut h, &RenderSettings::default()));
    for s in [
        RenderSettings { show_normals: true, ..Default::default() },
        RenderSettings { color_texture: false, ..Default::default() },
        RenderSettings { wireframe: true, ..Default::default() },
        RenderSettings { detail: SurfaceDetail::BlinnPhong, ..Default::default() },
    ] {
        let img = h.render_spec(&sphere, &s);
        // Over the model's pixels: the background, the same in both, would dilute the mean.
        let e = flip_mean_masked(&base, &img, &model);
        eprintln!("{s:?}: mean FLIP over the model {e:.4}");
        assert!(e > 0.02, "{s:?} changed the frame by only {e}");
    }
}

#[test]
fn normal_mapping_with_a_flat_normal_map_equals_blinn_phong() {
    // A material folder with the bundled colour and specular maps and no normal or height map:
    // its normal map is flat, so normal mapping must shade exactly like Blinn-Phong.
    let dir = std::env::temp_dir().join(format!("tessera-flat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bricks = tessera::assets::assets_dir().join("materials/bricks");
    for f in ["color.png", "specular.png"] {
        std::fs::copy(bricks.join(f), dir.join(f)).unwrap();
    }
    let mut h = Harness::new();
    for model in BuiltinModel::THESIS {
        let s = SceneSpec { material: Some(dir.display().to_string()), ..spec(model, None) };
        let scene = Scene::load(&s).unwrap();
        let nm = h.render(&scene, &Camera::default(), &settings(SurfaceDetail::NormalMap), W, H);
        let bp = h.render(&scene, &Camera::default(), &settings(SurfaceDetail::BlinnPhong), W, H);
        let e = flip_mean(&bp, &nm);
        // The flat texel (128, 128, 255) decodes to a normal tilted by 0.2°, not exactly +Z.
        let max_diff = nm.rgba.iter().zip(&bp.rgba).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        eprintln!("{}: mean FLIP {e:.5}, max channel difference {max_diff}", model.name());
        assert!(e < 0.005 && max_diff <= 4, "{}: mean FLIP {e}, max difference {max_diff}", model.name());
    }
}

#[test]
fn show_normals_writes_unit_normals_facing_the_camera() {
    let mut h = Harness::with_config(|c| c.msaa = 1);
    for technique in SurfaceDetail::ALL {
        for model in BuiltinModel::THESIS {
            let s = RenderSettings { detail: technique, show_normals: true, ..Default::default() };
            let bg = background(&mut h, &s);
            let scene = Scene::load(&spec(model, None)).unwrap();
            let camera = Camera::default();
            let img = h.render(&scene, &camera, &s, W, H);
            let cov = covered(&img, bg);
            let (mut checked, mut facing) = (0, 0);
            for y in 1..H - 1 {
                for x in 1..W - 1 {
                    let interior = [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)]
                        .iter()
                        .all(|(dx, dy)| cov[((y as i32 + dy) as u32 * W + (x as i32 + dx) as u32) as usize]);
                    if !interior {
                        continue;
                    }
                    let p = img.pixel(x, y);
                    let n = glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0 * 2.0 - 1.0;
                    assert!(
                        (n.length() - 1.0).abs() < 0.03,
                        "{} {technique:?}: |n| = {} at ({x}, {y})",
                        model.name(),
                        n.length()
                    );
                    checked += 1;
                    facing += usize::from(n.dot(-camera.forward) > 0.0);
                }
            }
            assert!(checked > 1000, "{}: only {checked} pixels covered", model.name());
            // World-space normals of a convex model seen from outside face the viewer, but for
            // a sliver at the silhouette that perspective shows; flipped or view-space
            // normals fail this.
            assert!(
                facing as f32 > 0.95 * checked as f32,
                "{}: {facing} of {checked} normals face the camera",
                model.name()
            );
        }
    }
}

#[test]
fn line_list_wireframe_matches_polygon_mode_wireframe() {
    let mut poly = Harness::new();
    // Without POLYGON_MODE_LINE both sides would be the fallback, compared with itself.
    assert_eq!(
        poly.renderer.wireframe_mode,
        tessera::render::WireframeMode::PolygonLine,
        "this adapter has no POLYGON_MODE_LINE, so the line-list fallback has nothing to be checked against"
    );
    let mut lines = Harness::with_config(|c| c.force_line_list_wireframe = true);
    assert_eq!(lines.renderer.wireframe_mode, tessera::render::WireframeMode::LineList);
    let s = RenderSettings { wireframe: true, cull_back_faces: false, ..Default::default() };
    let bg = background(&mut poly, &s);
    for model in BuiltinModel::THESIS {
        let a = poly.render_spec(&spec(model, None), &s);
        let b = lines.render_spec(&spec(model, None), &s);
        let (ca, cb) = (covered(&a, bg).iter().filter(|c| **c).count(), covered(&b, bg).iter().filter(|c| **c).count());
        let e = flip_mean(&a, &b);
        eprintln!("{}: line pixels {ca} vs {cb}, mean FLIP {e:.4}", model.name());
        assert!(ca > 200 && (ca as f32 / cb as f32 - 1.0).abs() < 0.15, "{}: {ca} vs {cb}", model.name());
        assert!(e < 0.1, "{}: mean FLIP {e}", model.name());
    }
}

#[test]
fn every_pipeline_of_the_default_lighting_model_builds() {
    // Frames build their pipelines as they first draw with them, so one that a frame test
    // never draws (a debug view, a wireframe with culling, an adaptive stage) is built here:
    // every variant, technique, rasteriser state and vertex stage, with either material module,
    // both with polygon-mode wireframes and with line lists, and at anisotropy 1 (whose
    // pipeline constant folds the virtual texture's probe loops).
    let configs: [fn(&mut RendererConfig); 3] = [|_| {}, |c| c.force_line_list_wireframe = true, |c| c.anisotropy = 1];
    for edit in configs {
        let mut h = Harness::with_config(edit);
        h.renderer.build_every_default_pipeline(&h.gpu);
        h.assert_no_errors();
    }
}

#[test]
fn validation_errors_are_caught() {
    // The harness must be able to fail: a deliberately invalid copy has to surface.
    let h = Harness::new();
    let buffer = h.gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 4,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    h.gpu.queue.write_buffer(&buffer, 0, &[0u8; 8]);
    let errors = h.gpu.take_errors();
    assert!(!errors.is_empty(), "an out-of-bounds write went unnoticed");
    assert!(h.gpu.check_errors().is_ok(), "errors are reported once");
}

#[test]
fn back_face_culling_hides_the_inside() {
    // Inside the sphere every face is a back face: culled, only the clear colour remains.
    let mut h = Harness::new();
    let scene = Scene::load(&spec(BuiltinModel::Sphere, None)).unwrap();
    let inside = Camera::looking_at(glam::Vec3::ZERO, glam::Vec3::X, 1.0);
    let s = RenderSettings::default();
    let bg = background(&mut h, &s);
    let culled = h.render(&scene, &inside, &s, W, H);
    assert!(covered(&culled, bg).iter().all(|c| !c));
    let unculled = h.render(&scene, &inside, &RenderSettings { cull_back_faces: false, ..s }, W, H);
    assert!(covered(&unculled, bg).iter().all(|c| *c));
}

#[test]
fn colour_is_decoded_and_encoded_as_srgb() {
    // A constant albedo of sRGB 188 (0.5 linear), lit by ambient 1 alone, must come out as 188:
    // a texture sampled without sRGB decoding, or output written without encoding, moves it.
    let dir = std::env::temp_dir().join(format!("tessera-srgb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([188, 188, 188])).save(dir.join("color.png")).unwrap();
    let scene = Scene::load(&SceneSpec { material: Some(dir.display().to_string()), ..spec(BuiltinModel::Cube, None) })
        .unwrap();
    let mut s = settings(SurfaceDetail::BlinnPhong);
    s.lights = tessera::settings::LightSet::ambient_only(1.0);
    let mut h = Harness::with_config(|c| c.msaa = 1);
    let img = h.render(&scene, &Camera::default(), &s, W, H);
    let centre = img.pixel(W / 2, H / 2);
    assert!(centre[..3].iter().all(|c| c.abs_diff(188) <= 1), "{centre:?}");
}

/// The height techniques against what they reduce to: with no height (a displace ratio of 0)
/// bump mapping is the flat technique and parallax mapping is normal mapping, both to within
/// FLIP 0.005 over the model; with the default ratio each differs from its base by more than
/// that (the negative case), and parallax keeps the mesh's silhouette.
#[test]
fn bump_and_parallax_reduce_to_their_bases_without_height() {
    const SAME: f32 = 0.005;
    let mut h = Harness::new();
    let bg = background(&mut h, &RenderSettings::default());
    let camera = Camera::looking_at(glam::Vec3::new(1.3, 1.0, 2.0), glam::Vec3::ZERO, 50f32.to_radians());
    for model in [BuiltinModel::Cube, BuiltinModel::Sphere] {
        let scene = Scene::load(&spec(model, Some("bricks"))).unwrap();
        for (detail, base) in
            [(SurfaceDetail::Bump, SurfaceDetail::BlinnPhong), (SurfaceDetail::Parallax, SurfaceDetail::NormalMap)]
        {
            let name = tessera::render::pipelines::techniques::info(detail).name;
            let at = |h: &mut Harness, d, ratio| {
                h.render(
                    &scene,
                    &camera,
                    &RenderSettings { detail: d, displace_ratio: ratio, ..Default::default() },
                    W,
                    H,
                )
            };
            let (flat, reference) = (at(&mut h, detail, 0.0), at(&mut h, base, 0.0));
            let mask = covered(&reference, bg);
            let e = flip_mean_masked(&reference, &flat, &mask);
            let raised = at(&mut h, detail, 0.1);
            let moved = flip_mean_masked(&reference, &raised, &mask);
            eprintln!("{} {name}: ratio 0 against its base {e:.5}; ratio 0.1 {moved:.5}", model.name());
            assert!(e < SAME, "{} {name}: {e}", model.name());
            assert!(moved > SAME, "{} {name}: height changes nothing ({moved})", model.name());
            if detail == SurfaceDetail::Parallax {
                assert_eq!(covered(&raised, bg), mask, "{}: parallax changed the silhouette", model.name());
            }
        }
    }
    h.assert_no_errors();
}

#[test]
fn a_directx_normal_map_draws_as_its_opengl_twin() {
    // The bricks' normal map, and the same map with green turned over and named as ambientCG
    // names DirectX maps: converted on load, the two draw the same frame; read as OpenGL's
    // (--normal-convention gl), the DirectX map lights the bricks from the wrong side.
    let bricks = tessera::assets::assets_dir().join("materials/bricks");
    let folder = |name: &str, normal: &str, flip: bool| {
        let dir = common::output_dir().join(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(bricks.join("color.png"), dir.join("Bricks_1K_Color.png")).unwrap();
        let mut map = image::open(bricks.join("normal.png")).unwrap().to_rgb8();
        if flip {
            map.pixels_mut().for_each(|p| p.0[1] = 255 - p.0[1]);
        }
        map.save(dir.join(normal)).unwrap();
        dir.display().to_string()
    };
    let gl = folder("normals-gl", "Bricks_1K_NormalGL.png", false);
    let dx = folder("normals-dx", "Bricks_1K_NormalDX.png", true);
    let load = |dir: &str, overrides: MapOverrides| {
        Scene::load(&SceneSpec { material: Some(dir.into()), overrides, ..spec(BuiltinModel::Cube, None) }).unwrap()
    };
    let mut h = Harness::new();
    let s = settings(SurfaceDetail::NormalMap);
    let render = |h: &mut Harness, scene: &Scene| h.render(scene, &Camera::default(), &s, W, H);
    let reference = render(&mut h, &load(&gl, Default::default()));
    let converted = render(&mut h, &load(&dx, Default::default()));
    let largest = |a: &tessera::gpu::ReadbackImage, b: &tessera::gpu::ReadbackImage| {
        a.rgba.iter().zip(&b.rgba).map(|(x, y)| x.abs_diff(*y)).max().unwrap()
    };
    // Level 0 comes back exactly; the mips may round a tie the other way.
    assert!(
        largest(&reference, &converted) <= 1,
        "the converted DirectX map draws {} apart",
        largest(&reference, &converted)
    );
    let as_gl = MapOverrides {
        normal_convention: Some(tessera::scene::texture_set::NormalConvention::OpenGl),
        ..Default::default()
    };
    let unconverted = render(&mut h, &load(&dx, as_gl));
    let background = background(&mut h, &s);
    let flip = common::flip_over_model(&reference, &unconverted, background);
    println!(
        "DirectX map converted: {} steps apart at most; read as OpenGL's: FLIP {flip:.4}",
        largest(&reference, &converted)
    );
    assert!(flip > 0.02, "read as OpenGL's, the DirectX map draws FLIP {flip} from the reference");
}

/// The viewer's render scale: a frame drawn at half the size on each side and stretched over
/// the view looks like the frame drawn at full size, within this mean FLIP over the model.
/// Measured on lavapipe (the cube, normal mapping, 160×120): 0.1055, the bricks' detail lost
/// to the half size; stretched upside down, 0.3308.
const SCALED_FLIP: f32 = 0.2;

/// The frame of `scene` drawn at `scale` by `h`'s renderer into a `W`×`H` view, read back.
fn render_scaled(h: &mut Harness, scene: &Scene, settings: &RenderSettings, scale: f32) -> tessera::gpu::ReadbackImage {
    let off = tessera::render::Offscreen::new(&h.gpu, &h.renderer, W, H);
    let size = ((W as f32 * scale) as u32, (H as f32 * scale) as u32);
    let scaled = h.renderer.scaled_target(&h.gpu.device, size);
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, scene);
    let camera = Camera::default();
    let extras = tessera::render::FrameExtras { wait: true, ..Default::default() };
    h.renderer.draw_frame_scaled(&h.gpu, &mut gpu_scene, (&scaled, &off.view), (&camera, settings), extras).unwrap();
    let image = tessera::gpu::read_texture_rgba8(&h.gpu.device, &h.gpu.queue, &off.texture).unwrap();
    h.assert_no_errors();
    image
}

#[test]
fn a_frame_drawn_at_half_scale_and_stretched_looks_like_the_full_frame() {
    let scene = Scene::load(&spec(BuiltinModel::Cube, Some("bricks"))).unwrap();
    let s = settings(SurfaceDetail::NormalMap);
    let mut h = Harness::new();
    let bg = background(&mut h, &RenderSettings::default());
    let full = h.render(&scene, &Camera::default(), &s, W, H);
    let half = render_scaled(&mut h, &scene, &s, 0.5);
    let mut flipped = Harness::with_config(|c| {
        c.shaders = common::shaders_with_edit(
            "upscale.wgsl",
            "out.uv = vec2<f32>(corner.x, 1.0 - corner.y);",
            "out.uv = corner;",
        );
    });
    let upside_down = render_scaled(&mut flipped, &scene, &s, 0.5);
    let (e, broken) = (common::flip_over_model(&full, &half, bg), common::flip_over_model(&full, &upside_down, bg));
    eprintln!("half scale, stretched: FLIP {e:.4} over the model; stretched upside down: {broken:.4}");
    assert!(e < SCALED_FLIP, "half scale: FLIP {e}");
    assert!(broken > SCALED_FLIP, "upside down: FLIP {broken}");
}

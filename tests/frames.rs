//! Frame tests on the default adapter (lavapipe in CI): reference images compared by mean FLIP,
//! and properties that compare frames with each other.

mod common;

use common::bracket::Bracket;
use common::{H, Harness, W, background, covered, flip_mean_masked, reference_errors};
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

const MODEL_REFERENCES: Bracket = Bracket {
    name: "references: models and techniques",
    metric: "mean FLIP over the model against the reference PNG",
    pass: 0.01,
    fail: 0.03,
    breakage: "normal mapping against each model's Blinn-Phong reference",
};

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
    for (name, e) in reference_errors(&cases, bg) {
        MODEL_REFERENCES.good(&name, e);
    }
    // Normal mapping and Blinn-Phong differ by only a few levels on the model's pixels; the
    // check must still reject one technique's render against the other's reference.
    for (model, pair) in BuiltinModel::THESIS.iter().zip(cases.chunks(2)) {
        let bp = common::load_png(&common::reference_path(&pair[0].0));
        MODEL_REFERENCES.broken(model.name(), common::flip_over_model(&bp, &pair[1].1, bg));
    }
}

const SWITCH_REFERENCES: Bracket = Bracket {
    name: "references: switches",
    metric: "mean FLIP over the model against the reference PNG",
    pass: 0.01,
    fail: 0.03,
    breakage: "each switch's render against the next switch's reference",
};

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
    for (name, e) in reference_errors(&cases, bg) {
        SWITCH_REFERENCES.good(&name, e);
    }
    // Each switch makes a visible difference: a render with the switch before it in the list
    // is told apart from each reference.
    for (i, (name, _)) in cases.iter().enumerate() {
        let other = &cases[(i + cases.len() - 1) % cases.len()];
        let reference = common::load_png(&common::reference_path(name));
        SWITCH_REFERENCES
            .broken(&format!("{} against {name}", other.0), common::flip_over_model(&reference, &other.1, bg));
    }
}

const FLAT_NORMAL_MAP: Bracket = Bracket {
    name: "normal mapping with a flat map is Blinn-Phong",
    metric: "mean FLIP over the model",
    pass: 0.02,
    fail: 0.04,
    breakage: "normal mapping with the bricks' normal map",
};

const FLAT_NORMAL_LEVELS: Bracket = Bracket {
    name: "normal mapping with a flat map is Blinn-Phong, per pixel",
    metric: "largest channel difference in 8-bit levels",
    pass: 4.0,
    fail: 16.0,
    breakage: "normal mapping with the bricks' normal map",
};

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
    let bg = background(&mut h, &RenderSettings::default());
    for model in BuiltinModel::THESIS {
        let s = SceneSpec { material: Some(dir.display().to_string()), ..spec(model, None) };
        let scene = Scene::load(&s).unwrap();
        let nm = h.render(&scene, &Camera::default(), &settings(SurfaceDetail::NormalMap), W, H);
        let bp = h.render(&scene, &Camera::default(), &settings(SurfaceDetail::BlinnPhong), W, H);
        // The flat texel (128, 128, 255) decodes to a normal tilted by 0.2°, not exactly +Z.
        FLAT_NORMAL_MAP.good(model.name(), common::flip_over_model(&bp, &nm, bg));
        FLAT_NORMAL_LEVELS.good(model.name(), largest_difference(&bp, &nm));
    }
    // The broken picture: the bricks with their own normal map.
    let bricks = Scene::load(&spec(BuiltinModel::Cube, Some("bricks"))).unwrap();
    let nm = h.render(&bricks, &Camera::default(), &settings(SurfaceDetail::NormalMap), W, H);
    let bp = h.render(&bricks, &Camera::default(), &settings(SurfaceDetail::BlinnPhong), W, H);
    FLAT_NORMAL_MAP.broken("cube, the bricks' normal map", common::flip_over_model(&bp, &nm, bg));
    FLAT_NORMAL_LEVELS.broken("cube, the bricks' normal map", largest_difference(&bp, &nm));
}

/// The largest difference of one channel of one pixel, in 8-bit levels.
fn largest_difference(a: &tessera::gpu::ReadbackImage, b: &tessera::gpu::ReadbackImage) -> f64 {
    f64::from(a.rgba.iter().zip(&b.rgba).map(|(x, y)| x.abs_diff(*y)).max().unwrap())
}

const UNIT_NORMALS: Bracket = Bracket {
    name: "show-normals writes unit normals",
    metric: "largest distance of a normal's length from 1, over the model's interior",
    pass: 0.03,
    fail: 0.1,
    breakage: "normals written at 0.8 of their length",
};

const FACING_NORMALS: Bracket = Bracket {
    name: "show-normals' normals face the camera",
    metric: "share of the model's interior facing away",
    pass: 0.05,
    fail: 0.5,
    breakage: "normals turned over",
};

/// The largest error in length of the normals a show-normals frame writes on the model's
/// interior, and the share of them that face away from the camera.
fn normal_errors(img: &tessera::gpu::ReadbackImage, bg: [u8; 4], camera: &Camera) -> (f64, f64) {
    let cov = covered(img, bg);
    let (mut checked, mut away, mut worst) = (0, 0, 0f32);
    for y in 1..H - 1 {
        for x in 1..W - 1 {
            let interior = [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1)]
                .iter()
                .all(|(dx, dy)| cov[((y as i32 + dy) as u32 * W + (x as i32 + dx) as u32) as usize]);
            if interior {
                let p = img.pixel(x, y);
                let n = glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0 * 2.0 - 1.0;
                worst = worst.max((n.length() - 1.0).abs());
                checked += 1;
                away += usize::from(n.dot(-camera.forward) <= 0.0);
            }
        }
    }
    assert!(checked > 1000, "only {checked} pixels covered");
    (f64::from(worst), away as f64 / checked as f64)
}

#[test]
fn show_normals_writes_unit_normals_facing_the_camera() {
    let camera = Camera::default();
    let draw = |h: &mut Harness, technique, model| {
        let s = RenderSettings { detail: technique, show_normals: true, ..Default::default() };
        let bg = background(h, &s);
        let img = h.render(&Scene::load(&spec(model, None)).unwrap(), &camera, &s, W, H);
        normal_errors(&img, bg, &camera)
    };
    let mut h = Harness::with_config(|c| c.msaa = 1);
    for technique in SurfaceDetail::ALL {
        for model in BuiltinModel::THESIS {
            let (length, away) = draw(&mut h, technique, model);
            let what = format!("{} {technique:?}", model.name());
            UNIT_NORMALS.good(&what, length);
            // World-space normals of a convex model seen from outside face the viewer, but for
            // a sliver at the silhouette that perspective shows.
            FACING_NORMALS.good(&what, away);
        }
    }
    let written = "return raw_output(p.normal * 0.5 + 0.5);";
    let broken = |edit: &str| {
        let to = written.replace("p.normal * 0.5 + 0.5", edit);
        let mut h = Harness::with_config(|c| {
            c.msaa = 1;
            c.shaders = common::shaders_with_edit("shading.wgsl", written, &to);
        });
        draw(&mut h, SurfaceDetail::NormalMap, BuiltinModel::Sphere)
    };
    UNIT_NORMALS.broken("sphere, normals at 0.8", broken("p.normal * 0.4 + 0.5").0);
    FACING_NORMALS.broken("sphere, normals turned over", broken("-p.normal * 0.5 + 0.5").1);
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
    // The broken picture: the same wireframe seen from 10° higher, edges of the same lengths
    // in other places.
    let turned = Camera::looking_at(
        glam::Quat::from_rotation_x(10f32.to_radians()) * Camera::default().position,
        glam::Vec3::ZERO,
        50f32.to_radians(),
    );
    for model in BuiltinModel::THESIS {
        let scene = Scene::load(&spec(model, None)).unwrap();
        let a = poly.render(&scene, &Camera::default(), &s, W, H);
        let b = lines.render(&scene, &Camera::default(), &s, W, H);
        let c = poly.render(&scene, &turned, &s, W, H);
        WIREFRAME.good(model.name(), common::flip_over_model(&a, &b, bg));
        WIREFRAME.broken(model.name(), common::flip_over_model(&a, &c, bg));
    }
}

const WIREFRAME: Bracket = Bracket {
    name: "line-list wireframe is polygon mode's",
    metric: "mean FLIP over the line pixels of either frame",
    pass: 0.02,
    fail: 0.1,
    breakage: "the polygon-mode wireframe seen from 10° higher",
};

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
    let off_188 = |format| {
        let mut h = Harness::with_config(|c| {
            c.msaa = 1;
            c.color_format = format;
        });
        let centre = h.render(&scene, &Camera::default(), &s, W, H).pixel(W / 2, H / 2);
        f64::from(centre[..3].iter().map(|c| c.abs_diff(188)).max().unwrap())
    };
    SRGB.good("an sRGB target", off_188(wgpu::TextureFormat::Rgba8UnormSrgb));
    SRGB.broken("a linear target", off_188(wgpu::TextureFormat::Rgba8Unorm));
}

const SRGB: Bracket = Bracket {
    name: "sRGB 188 comes back as 188",
    metric: "largest channel distance from 188 at the centre, in 8-bit levels",
    pass: 1.0,
    fail: 10.0,
    breakage: "the frame written to a linear target, without encoding",
};

/// The height techniques against what they reduce to: with no height (a displace ratio of 0)
/// bump mapping is the flat technique and parallax mapping is normal mapping, both to within
/// FLIP 0.005 over the model; with the default ratio each differs from its base by more than
/// that (the negative case), and parallax keeps the mesh's silhouette.
const HEIGHTLESS: Bracket = Bracket {
    name: "bump and parallax without height are their bases",
    metric: "mean FLIP over the base's model pixels",
    pass: 0.005,
    fail: 0.02,
    breakage: "the technique at a displace ratio of 0.1",
};

#[test]
fn bump_and_parallax_reduce_to_their_bases_without_height() {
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
            HEIGHTLESS.good(&format!("{} {name} at ratio 0", model.name()), e);
            HEIGHTLESS.broken(&format!("{} {name} at ratio 0.1", model.name()), moved);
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
    // Level 0 comes back exactly; the mips may round a tie the other way.
    DIRECTX.good("converted", largest_difference(&reference, &converted));
    let as_gl = MapOverrides {
        normal_convention: Some(tessera::scene::texture_set::NormalConvention::OpenGl),
        ..Default::default()
    };
    let unconverted = render(&mut h, &load(&dx, as_gl));
    DIRECTX.broken("read as OpenGL's", largest_difference(&reference, &unconverted));
}

const DIRECTX: Bracket = Bracket {
    name: "a DirectX normal map draws as its OpenGL twin",
    metric: "largest channel difference in 8-bit levels",
    pass: 1.0,
    fail: 16.0,
    breakage: "the DirectX map read as OpenGL's (--normal-convention gl)",
};

/// The viewer's render scale: a frame drawn at half the size on each side and stretched over
/// the view looks like the frame drawn at full size, but for the bricks' detail lost to the
/// half size.
const SCALED: Bracket = Bracket {
    name: "a frame drawn at half scale and stretched is the full frame",
    metric: "mean FLIP over the model",
    pass: 0.2,
    fail: 0.25,
    breakage: "the half-scale frame stretched upside down",
};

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
    SCALED.good("half scale", common::flip_over_model(&full, &half, bg));
    SCALED.broken("upside down", common::flip_over_model(&full, &upside_down, bg));
}

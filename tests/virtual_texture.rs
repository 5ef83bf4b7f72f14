//! Virtual texturing against direct textures: once the cache settles, every model and technique
//! renders as it does straight from textures, and a cache far smaller than the texture keeps
//! rendering, settles and stays within its memory.

mod common;

use common::bracket::Bracket;
use common::{Harness, flip_over_model};

use glam::Vec3;
use tessera::assets::models::BuiltinModel;
use tessera::gpu::ReadbackImage;
use tessera::render::FeedbackFault;
use tessera::render::materials::feedback::FeedbackSource;
use tessera::render::materials::virtual_texture::{VtConfig, VtFault};
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, SurfaceDetail};

const SIZE: (u32, u32) = (240, 180);

fn scene(model: BuiltinModel) -> Scene {
    Scene::load(&SceneSpec { model: ModelChoice::Builtin(model), ..Default::default() }).unwrap()
}

fn cameras() -> [Camera; 2] {
    // The default view, and one 0.4 units from the surface: close enough to need the finest
    // pages.
    [Camera::default(), Camera::looking_at(Vec3::new(0.25, 0.3, 1.4), Vec3::new(0.0, 0.1, 0.0), 50f32.to_radians())]
}

/// Anisotropy 1: both paths filter trilinearly with the same math, so any difference is the
/// virtual texture's own.
const VT_DIRECT: Bracket = Bracket {
    name: "the virtual texture draws as direct textures",
    metric: "mean FLIP over the model against the direct render, anisotropy 1",
    pass: 0.015,
    fail: 0.025,
    breakage: "the virtual texture read one mip too coarse, or without its normal map (normal mapping, the close view)",
};

/// Anisotropy 8 (the default): the direct path uses the driver's anisotropic filter and the
/// virtual texture its own probes (material_vt.wgsl), two different filters, which differ most
/// where the far views minify. A mip too coarse is within that difference; a lost map is not.
const VT_DIRECT_ANISO: Bracket = Bracket {
    name: "the virtual texture draws as direct textures, anisotropic",
    metric: "mean FLIP over the model against the direct render, anisotropy 8",
    pass: 0.07,
    fail: 0.09,
    breakage: "the virtual texture without its normal map (normal mapping, the close view)",
};

/// Where the virtual texture's lookup reads the normal map.
const NORMAL_READ: &str = "t.normal += textureSampleLevel(normal_cache, vt_sampler, p, 0.0).xyz;";

#[test]
fn every_model_and_technique_matches_the_direct_render_once_settled() {
    for anisotropy in [1u16, 8] {
        let bracket = |what: &str, e: f64, broken: bool| match (anisotropy, broken) {
            (1, false) => VT_DIRECT.good(what, e),
            (1, true) => VT_DIRECT.broken(what, e),
            (_, false) => VT_DIRECT_ANISO.good(what, e),
            (_, true) => VT_DIRECT_ANISO.broken(what, e),
        };
        let mut h = Harness::with_config(|c| c.anisotropy = anisotropy);
        let mut coarse = Harness::with_config(|c| {
            c.anisotropy = anisotropy;
            c.shaders = common::one_mip_too_coarse();
        });
        let mut flat = Harness::with_config(|c| {
            c.anisotropy = anisotropy;
            c.shaders =
                common::shaders_with_edit("material_vt.wgsl", NORMAL_READ, "t.normal += vec3<f32>(0.5, 0.5, 1.0);");
        });
        let config = VtConfig { slots: 256, ..Default::default() };
        let bg = common::background(&mut h, &RenderSettings::default());
        for model in BuiltinModel::THESIS {
            let s = scene(model);
            for technique in [SurfaceDetail::BlinnPhong, SurfaceDetail::NormalMap, SurfaceDetail::Displacement] {
                for (c, camera) in cameras().iter().enumerate() {
                    let settings = RenderSettings { detail: technique, tess_level: 4, ..Default::default() };
                    let direct = h.render(&s, camera, &settings, SIZE.0, SIZE.1);
                    let (paged, frames, stats) = h.render_virtual(&s, camera, &settings, SIZE, config);
                    let name = format!(
                        "vt-{}-{}-{c}-aniso{anisotropy}",
                        model.name(),
                        tessera::render::pipelines::techniques::info(technique).name
                    );
                    common::save(&paged, &common::output_dir().join(format!("{name}.png")));
                    eprintln!(
                        "{name}: {frames} frames, {} pages resident, {} uploaded",
                        stats[0].resident_pages, stats[0].uploads_total
                    );
                    assert!(frames < 64, "{name}: did not settle");
                    bracket(&name, flip_over_model(&direct, &paged, bg), false);
                    // The broken pictures, on the close view: the normal map dropped, and (where
                    // both paths filter alike) the virtual texture read a mip too coarse.
                    if technique == SurfaceDetail::NormalMap && c == 1 {
                        let (wrong, _, _) = flat.render_virtual(&s, camera, &settings, SIZE, config);
                        bracket(&format!("{name}, no normal map"), flip_over_model(&direct, &wrong, bg), true);
                        if anisotropy == 1 {
                            let (wrong, _, _) = coarse.render_virtual(&s, camera, &settings, SIZE, config);
                            bracket(&format!("{name}, a mip too coarse"), flip_over_model(&direct, &wrong, bg), true);
                        }
                    }
                }
            }
        }
    }
}

/// Close views along the sphere's equator, a little apart: each fits the cache, all of them
/// do not (each shows other parts of the finest level).
fn around_views() -> Vec<Camera> {
    (0..6)
        .map(|i| {
            let a = i as f32 * 0.35;
            let dir = Vec3::new(a.sin(), 0.2, a.cos()).normalize();
            Camera::looking_at(dir * 1.3, dir * 0.9, 50f32.to_radians())
        })
        .collect()
}

const EVICTION: Bracket = Bracket {
    name: "an oversubscribed cache evicts and still draws as direct textures",
    metric: "mean FLIP over the model against the direct render, anisotropy 1",
    pass: 0.015,
    fail: 0.03,
    breakage: "evicted pages' table entries left pointing at their reused slots",
};

/// Goes round the views with a 24-slot cache, then back to the first two, whose pages were
/// evicted on the way: each frame once settled against the direct render, by FLIP over the
/// model. Returns the errors and the cache's counters at the end.
fn round_trip(fault: Option<VtFault>) -> (Vec<(String, f64)>, tessera::render::materials::virtual_texture::VtStats) {
    // Anisotropy 1, so the direct render is the same filter.
    let mut h = Harness::with_config(|c| c.anisotropy = 1);
    let s = scene(BuiltinModel::Sphere);
    let settings = RenderSettings::default();
    let bg = common::background(&mut h, &settings);
    let slots = 24;
    let config = VtConfig { slots, fault, ..Default::default() };
    let mut gpu_scene = h.renderer.upload_scene_virtual(&h.gpu, &s, config).expect("virtual scene");
    let off = tessera::render::Offscreen::new(&h.gpu, &h.renderer, SIZE.0, SIZE.1);
    let views = around_views();
    let mut errors = Vec::new();
    for (v, camera) in views.iter().enumerate().chain(views.iter().enumerate().take(2)) {
        let frames = off.settle(&h.gpu, &mut h.renderer, &mut gpu_scene, camera, &settings, 64).unwrap();
        let (paged, _) = off.render(&h.gpu, &mut h.renderer, &mut gpu_scene, camera, &settings).unwrap();
        let direct = h.render(&s, camera, &settings, SIZE.0, SIZE.1);
        let st = gpu_scene.virtual_materials[0].stats();
        eprintln!(
            "{slots}-slot cache, view {v}, fault {fault:?}: {frames} frames; {} resident, {} uploaded, {} evicted, LOD bias {}",
            st.resident_pages, st.uploads_total, st.evictions_total, st.lod_bias
        );
        assert!(frames < 64, "view {v}: did not settle");
        assert!(st.resident_pages <= slots as usize);
        assert_eq!(st.lod_bias, 0.0, "view {v}: one view must fit the cache at full detail");
        errors.push((format!("view {v}, fault {fault:?}"), flip_over_model(&direct, &paged, bg)));
    }
    h.assert_no_errors();
    (errors, gpu_scene.virtual_materials[0].stats())
}

#[test]
fn an_oversubscribed_cache_evicts_settles_and_matches_the_direct_render() {
    let (errors, st) = round_trip(None);
    assert!(st.evictions_total > 0, "nothing was evicted: the path fits the cache");
    assert!(st.uploads_total > 24, "{} uploads fit 24 slots", st.uploads_total);
    for (what, e) in errors {
        EVICTION.good(&what, e);
    }
    // Back at the first views, stale entries read other pages' texels.
    let (errors, _) = round_trip(Some(VtFault::StaleEvictions));
    let worst = errors.iter().map(|e| e.1).fold(0.0, f64::max);
    EVICTION.broken("the worst view with stale entries", worst);
}

#[test]
fn a_view_larger_than_the_cache_raises_the_lod_bias_settles_and_matches_the_direct_render_at_that_bias() {
    // 16 slots cannot hold the close view at full detail: the LOD bias must rise until the
    // working set fits, and the texture settle within its 16 slots. Anisotropy 1, so that the
    // direct render, biased as much (`RenderSettings::lod_bias`), is the same filter.
    let mut h = Harness::with_config(|c| c.anisotropy = 1);
    let s = scene(BuiltinModel::Cube);
    let config = VtConfig { slots: 16, ..Default::default() };
    let camera = &cameras()[1];
    let settings = RenderSettings::default();
    let (img, frames, stats) = h.render_virtual(&s, camera, &settings, (320, 240), config);
    let st = stats[0];
    eprintln!(
        "16-slot cache: settled in {frames} frames, {} resident, LOD bias {}, {} bytes",
        st.resident_pages, st.lod_bias, st.gpu_bytes
    );
    assert!(frames < 64, "did not settle");
    assert!(st.resident_pages <= 16);
    assert!(st.lod_bias > 0.0, "the view fitted 16 slots: the test no longer oversubscribes");
    assert_eq!(st.uploads_last_frame, 0);
    let biased = RenderSettings { lod_bias: st.lod_bias, ..settings };
    let bg = common::background(&mut h, &settings);
    let e = flip_over_model(&h.render(&s, camera, &biased, 320, 240), &img, bg);
    LOD_BIAS.good(&format!("direct at LOD bias {}", st.lod_bias), e);
    // The direct render at full detail must be told apart.
    LOD_BIAS.broken("direct at bias 0", flip_over_model(&h.render(&s, camera, &settings, 320, 240), &img, bg));
}

const LOD_BIAS: Bracket = Bracket {
    name: "a view larger than the cache draws as direct textures at its LOD bias",
    metric: "mean FLIP over the model against the direct render at the same bias, anisotropy 1",
    pass: 0.02,
    fail: 0.04,
    breakage: "the direct render at bias 0",
};

/// Pixels on either side of a page border: where the page debug view changes colour between
/// neighbours that both show the surface.
fn page_border_mask(pages: &tessera::gpu::ReadbackImage, background: [u8; 4]) -> (Vec<bool>, Vec<bool>) {
    let (w, h) = (pages.width as usize, pages.height as usize);
    let px = |x: usize, y: usize| &pages.rgba[4 * (y * w + x)..4 * (y * w + x) + 4];
    let surface: Vec<bool> = pages.rgba.chunks_exact(4).map(|p| p != background).collect();
    let mut border = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if nx < w && ny < h && surface[y * w + x] && surface[ny * w + nx] && px(x, y) != px(nx, ny) {
                    border[y * w + x] = true;
                    border[ny * w + nx] = true;
                }
            }
        }
    }
    (border, surface)
}

const PAGE_BORDERS: Bracket = Bracket {
    name: "errors near page borders are no larger than elsewhere",
    metric: "mean FLIP against the direct render on page-border pixels, less that elsewhere on the model",
    pass: 0.01,
    fail: 0.05,
    breakage: "pages with their border texels zeroed (the close view)",
};

/// How much larger the error against `direct` is on the page-border pixels than on the rest
/// of the model.
fn border_excess(direct: &ReadbackImage, paged: &ReadbackImage, border: &[bool], elsewhere: &[bool]) -> f64 {
    common::flip_mean_masked(direct, paged, border) - common::flip_mean_masked(direct, paged, elsewhere)
}

#[test]
fn errors_near_page_borders_are_no_larger_than_elsewhere() {
    for anisotropy in [1u16, 8] {
        let mut h = Harness::with_config(|c| c.anisotropy = anisotropy);
        let config = VtConfig { slots: 256, ..Default::default() };
        let zeroed = VtConfig { fault: Some(VtFault::ZeroedGutters), ..config };
        let settings = RenderSettings::default();
        let debug = RenderSettings { vt_debug: tessera::settings::VtDebug::Page, ..settings };
        let bg = common::background(&mut h, &settings);
        for model in BuiltinModel::THESIS {
            let s = scene(model);
            for (c, camera) in cameras().iter().enumerate() {
                let direct = h.render(&s, camera, &settings, SIZE.0, SIZE.1);
                let (paged, frames, _) = h.render_virtual(&s, camera, &settings, SIZE, config);
                let (pages, debug_frames, _) = h.render_virtual(&s, camera, &debug, SIZE, config);
                assert!(frames < 64 && debug_frames < 64, "{} view {c}: did not settle", model.name());
                let (border, surface) = page_border_mask(&pages, bg);
                let elsewhere: Vec<bool> = surface.iter().zip(&border).map(|(s, b)| *s && !*b).collect();
                let n = border.iter().filter(|b| **b).count();
                let name = format!("{} view {c} anisotropy {anisotropy}", model.name());
                assert!(n > 0, "{name}: no page border in view");
                PAGE_BORDERS.good(&name, border_excess(&direct, &paged, &border, &elsewhere));
                if c == 1 {
                    let (gutterless, _, _) = h.render_virtual(&s, camera, &settings, SIZE, zeroed);
                    let excess = border_excess(&direct, &gutterless, &border, &elsewhere);
                    PAGE_BORDERS.broken(&format!("{name}, zeroed gutters"), excess);
                }
            }
        }
    }
}

/// Displacement reads heights in the vertex stage at the mip its tessellation needs, which can
/// be finer than any mip the pixels ask for: seen from afar through a cache that pins only
/// the coarsest levels, the displaced silhouette matches the direct render only if those
/// vertex-stage lookups request their pages too. With those requests switched off
/// ([`FeedbackFault::NoVertexHeightRequests`]) the same check must fail. Both ways of asking:
/// from the main pass, and from the separate pass that adapters without fragment storage
/// writes take.
/// The silhouette moves by whole pixels where a height is read a mip too coarse; the pass bar
/// allows for rounding at the silhouette's edge.
const VERTEX_HEIGHTS: Bracket = Bracket {
    name: "displaced heights request their own pages",
    metric: "pixels inside one silhouette only, against the direct render",
    pass: 4.0,
    fail: 8.0,
    breakage: "the vertex stage's height lookups asking for no pages",
};

#[test]
fn displaced_heights_request_their_own_pages() {
    let sources = [FeedbackSource::MainPass, FeedbackSource::SeparatePass];
    for (source, fault) in
        sources.into_iter().flat_map(|s| [(s, None), (s, Some(FeedbackFault::NoVertexHeightRequests))])
    {
        let mut h = Harness::with_config(|c| {
            c.anisotropy = 1;
            c.feedback_fault = fault;
            c.feedback = source;
        });
        // 108 slots: levels 2 and coarser of the 1024² bricks pinned, levels 0 and 1 streamed.
        // At level 32 the vertex stage reads the sphere's heights at mips 0.6 to 1.4, the
        // pixels at 3.
        let config = VtConfig { slots: 108, ..Default::default() };
        let s = scene(BuiltinModel::Sphere);
        let far = Camera::looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 50f32.to_radians());
        let settings = RenderSettings {
            detail: SurfaceDetail::Displacement,
            tess_level: 32,
            displace_ratio: 0.3,
            color_texture: false,
            ..Default::default()
        };
        let bg = common::background(&mut h, &settings);
        let direct = h.render(&s, &far, &settings, SIZE.0, SIZE.1);
        let (paged, frames, stats) = h.render_virtual(&s, &far, &settings, SIZE, config);
        common::save(&paged, &common::output_dir().join(format!("vt-vertex-heights-{source:?}-{fault:?}.png")));
        let (a, b) = (common::covered(&direct, bg), common::covered(&paged, bg));
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count() as f64;
        eprintln!(
            "displaced sphere from afar, {source:?}, fault {fault:?}: settled in {frames} frames, {:?}",
            stats[0]
        );
        assert!(frames < 64, "did not settle");
        let what = format!("{source:?}, fault {fault:?}");
        match fault {
            None => VERTEX_HEIGHTS.good(&what, differ),
            Some(_) => VERTEX_HEIGHTS.broken(&what, differ),
        }
    }
}

/// Three triangles side by side, each with its own material: a checker of 16-texel squares
/// in its own colour, whose detail is lost at the pinned levels (16² and coarser) alone.
fn three_material_scene() -> Scene {
    let dir = std::env::temp_dir().join(format!("tessera-vt-three-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut mtl = String::new();
    let mut obj = String::from("mtllib three.mtl\nvt 0 0\nvt 1 0\nvt 0 1\n");
    for (i, rgb) in [[220u8, 40, 40], [40, 220, 40], [40, 40, 220]].into_iter().enumerate() {
        let checker = image::RgbImage::from_fn(256, 256, |x, y| {
            if (x / 16 + y / 16) % 2 == 0 { image::Rgb(rgb) } else { image::Rgb([20, 20, 20]) }
        });
        checker.save(dir.join(format!("c{i}.png"))).unwrap();
        mtl += &format!("newmtl m{i}\nmap_Kd c{i}.png\n");
        let x = i as f32 * 1.1;
        let v = 3 * i + 1;
        obj += &format!("v {x} 0 0\nv {} 0 0\nv {x} 1 0\nusemtl m{i}\nf {v}/1 {}/2 {}/3\n", x + 1.0, v + 1, v + 2);
    }
    std::fs::write(dir.join("three.mtl"), mtl).unwrap();
    std::fs::write(dir.join("three.obj"), obj).unwrap();
    let spec = SceneSpec { model: ModelChoice::File(dir.join("three.obj")), ..Default::default() };
    Scene::load(&spec).unwrap()
}

/// Every material of a scene streams the pages its own pixels ask for, found by its id in the
/// feedback. With every id zeroed ([`FeedbackFault::TextureIdZeroed`]) the second and third
/// materials never stream, and the same check must fail.
const MATERIALS: Bracket = Bracket {
    name: "every material streams its own pages",
    metric: "mean FLIP over the model against the direct render",
    pass: 0.01,
    fail: 0.03,
    breakage: "every material's requests naming texture 0",
};

#[test]
fn every_material_streams_its_own_pages() {
    let s = three_material_scene();
    let camera = Camera::looking_at(Vec3::new(0.0, 0.0, 2.6), Vec3::ZERO, 50f32.to_radians());
    let settings = RenderSettings { detail: SurfaceDetail::BlinnPhong, ..Default::default() };
    for fault in [None, Some(FeedbackFault::TextureIdZeroed)] {
        let mut h = Harness::with_config(|c| {
            c.anisotropy = 1;
            c.feedback_fault = fault;
        });
        // 48 slots, 16 a material: each pins only its levels of 16² texels and less.
        let config = VtConfig { slots: 48, ..Default::default() };
        let bg = common::background(&mut h, &settings);
        let direct = h.render(&s, &camera, &settings, SIZE.0, SIZE.1);
        let (paged, frames, stats) = h.render_virtual(&s, &camera, &settings, SIZE, config);
        common::save(&paged, &common::output_dir().join(format!("vt-three-{fault:?}.png")));
        let e = flip_over_model(&direct, &paged, bg);
        let uploads: Vec<u64> = stats.iter().map(|st| st.uploads_total).collect();
        eprintln!("three materials, fault {fault:?}: {frames} frames, uploads {uploads:?}");
        assert_eq!(stats.len(), 3);
        assert!(frames < 64, "did not settle");
        match fault {
            None => {
                assert!(uploads.iter().all(|u| *u > 0), "uploads {uploads:?}");
                MATERIALS.good("three materials", e);
            }
            Some(_) => MATERIALS.broken("every texture id zeroed", e),
        }
    }
}

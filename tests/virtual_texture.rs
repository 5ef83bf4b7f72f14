//! Virtual texturing against direct textures: once the cache settles, every model and technique
//! renders as it does straight from textures, and a cache far smaller than the texture keeps
//! rendering, settles and stays within its memory.

mod common;

use common::{Harness, flip_mean};
use glam::Vec3;
use tessera::assets::models::BuiltinModel;
use tessera::render::vt_gpu::VtConfig;
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::{RenderSettings, Technique};

/// The bar for "renders like the direct path".
const VT_FLIP: f32 = 0.01;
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
/// virtual texture's own, held to the FLIP 0.01. Anisotropy 8 (the default): the
/// direct path uses the driver's anisotropic filter and the virtual texture its own probes
/// (material_vt.wgsl), two different filters, held to 0.03.
#[test]
fn every_model_and_technique_matches_the_direct_render_once_settled() {
    for (anisotropy, threshold) in [(1u16, VT_FLIP), (8, 0.03)] {
        let mut h = Harness::with_config(|c| c.anisotropy = anisotropy);
        let config = VtConfig { slots: 256, ..Default::default() };
        for model in BuiltinModel::ALL {
            let s = scene(model);
            for technique in [Technique::BlinnPhong, Technique::NormalMap, Technique::Displacement] {
                for (c, camera) in cameras().iter().enumerate() {
                    let settings = RenderSettings { technique, tess_level: 4, ..Default::default() };
                    let direct = h.render(&s, camera, &settings, SIZE.0, SIZE.1);
                    let (paged, frames, stats) = h.render_virtual(&s, camera, &settings, SIZE, config);
                    let e = flip_mean(&direct, &paged);
                    let name = format!("vt-{}-{}-{c}-aniso{anisotropy}", model.name(), technique.name());
                    common::save(&paged, &common::output_dir().join(format!("{name}.png")));
                    eprintln!(
                        "{name}: FLIP {e:.5} against direct after {frames} frames, {} pages resident, {} uploaded",
                        stats[0].resident_pages, stats[0].uploads_total
                    );
                    assert!(e <= threshold, "{name}: FLIP {e} > {threshold}");
                    assert!(frames < 64, "{name}: did not settle");
                }
            }
        }
    }
}

#[test]
fn an_oversubscribed_cache_keeps_rendering_settles_and_stays_within_its_memory() {
    let mut h = Harness::new();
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
    assert_eq!(st.uploads_last_frame, 0);
    let colours: std::collections::HashSet<&[u8]> = img.rgba.chunks_exact(4).collect();
    assert!(colours.len() > 100);
}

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

#[test]
fn errors_near_page_borders_are_no_larger_than_elsewhere() {
    for anisotropy in [1u16, 8] {
        let mut h = Harness::with_config(|c| c.anisotropy = anisotropy);
        let config = VtConfig { slots: 256, ..Default::default() };
        let settings = RenderSettings::default();
        let debug = RenderSettings { vt_debug: tessera::settings::VtDebug::Page, ..settings };
        let bg = common::background(&mut h, &settings);
        for model in BuiltinModel::ALL {
            let s = scene(model);
            for (c, camera) in cameras().iter().enumerate() {
                let direct = h.render(&s, camera, &settings, SIZE.0, SIZE.1);
                let (paged, _, _) = h.render_virtual(&s, camera, &settings, SIZE, config);
                let (pages, _, _) = h.render_virtual(&s, camera, &debug, SIZE, config);
                let (border, surface) = page_border_mask(&pages, bg);
                let elsewhere: Vec<bool> = surface.iter().zip(&border).map(|(s, b)| *s && !*b).collect();
                let n = border.iter().filter(|b| **b).count();
                let near = common::flip_mean_masked(&direct, &paged, &border);
                let far = common::flip_mean_masked(&direct, &paged, &elsewhere);
                let name = format!("{} view {c} anisotropy {anisotropy}", model.name());
                eprintln!("{name}: mean FLIP {near:.5} on {n} page-border pixels, {far:.5} elsewhere");
                assert!(n > 0, "{name}: no page border in view");
                assert!(near <= far * 1.25 + 0.002, "{name}: seams: {near} at borders against {far}");
            }
        }
    }
}

/// Displacement reads heights in the vertex stage at the mip its tessellation needs, which can
/// be finer than any mip the pixels ask for: seen from afar through a cache that pins only
/// the coarsest levels, the displaced silhouette matches the direct render only if those
/// vertex-stage lookups request their pages too.
#[test]
fn displaced_heights_request_their_own_pages() {
    let mut h = Harness::with_config(|c| c.anisotropy = 1);
    // 32 slots: levels 2 and 3 of the 1024² bricks pinned, levels 0 and 1 streamed. At level
    // 16 the vertex stage reads the sphere's heights at mips 1.6 to 2.4, the pixels at 3.
    let config = VtConfig { slots: 32, ..Default::default() };
    let s = scene(BuiltinModel::Sphere);
    let far = Camera::looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 50f32.to_radians());
    let settings = RenderSettings {
        technique: Technique::Displacement,
        tess_level: 16,
        displace_ratio: 0.3,
        color_texture: false,
        ..Default::default()
    };
    let bg = common::background(&mut h, &settings);
    let direct = h.render(&s, &far, &settings, SIZE.0, SIZE.1);
    let (paged, frames, stats) = h.render_virtual(&s, &far, &settings, SIZE, config);
    common::save(&paged, &common::output_dir().join("vt-vertex-heights.png"));
    let (a, b) = (common::covered(&direct, bg), common::covered(&paged, bg));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    let e = flip_mean(&direct, &paged);
    eprintln!(
        "displaced sphere from afar: FLIP {e:.5}, {differ} silhouette pixels differ, settled in {frames} frames, {:?}",
        stats[0]
    );
    assert!(frames < 64, "did not settle");
    assert!(e <= VT_FLIP, "FLIP {e} > {VT_FLIP}");
    assert!(differ <= 4, "{differ} pixels inside one silhouette and outside the other");
}

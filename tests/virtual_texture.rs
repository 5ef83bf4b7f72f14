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

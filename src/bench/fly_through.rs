//! `tessera bench --adaptive`'s fly-through over the default scene: the terrain in its
//! procedural material, displaced adaptively and streamed through the virtual texture, from
//! high above down to skimming the ground, frame by frame. Its path is the bundled one
//! (`assets/paths/fly-through.json`, made here), and `bench --path` flies any other path and
//! technique over the same scene.

use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use super::Bencher;
use crate::assets::models::BuiltinModel;
use crate::render::FrameExtras;
use crate::render::materials::virtual_texture::VtConfig;
use crate::scene::camera::Camera;
use crate::scene::path::{CameraPath, PathFrame};
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail, TessMode};
use crate::vt::procedural_terrain::{self, ProceduralTerrain};
use glam::Vec3;

#[derive(Serialize, Debug, Clone)]
pub struct FlightFrame {
    /// From submission to the GPU finishing the frame.
    pub ms: f64,
    pub triangles: u64,
    /// Pages the frame's feedback found missing for the first time.
    pub faults: u64,
    pub patches_flat: u32,
    /// The camera's height above the ground below it.
    pub clearance: f32,
}

#[derive(Serialize, Debug, Clone)]
pub struct Flight {
    pub material: String,
    /// The technique flown (its name in `techniques::info`).
    pub technique: String,
    pub frames: Vec<FlightFrame>,
    pub median_ms: f64,
    pub max_ms: f64,
    /// Frames slower than three times the median (the target: none).
    pub frames_over_3x_median: usize,
    pub median_triangles: u64,
    pub max_triangles: u64,
    pub faults: u64,
    /// Frames from a page's request to its upload: median and 95th percentile.
    pub latency_p50: u32,
    pub latency_p95: u32,
}

/// The ground's height (world units) at (x, z) of the bundled terrain in its material.
pub fn ground(terrain: &ProceduralTerrain, x: f32, z: f32) -> f32 {
    // The grid's uv: u along +X, v (image rows, after the OBJ flip) along +Z.
    let (u, v) = (f64::from((x + 1.0) / 2.0), f64::from((z + 1.0) / 2.0));
    terrain.height(u, v, 0) * procedural_terrain::DISPLACE_RATIO
}

/// The highest ground at (x, z) and at eight points `radius` round it: where a camera can fly
/// without meeting a hill.
pub fn highest_ground_near(terrain: &ProceduralTerrain, x: f32, z: f32, radius: f32) -> f32 {
    (0..8)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 8.0;
            ground(terrain, x + radius * a.cos(), z + radius * a.sin())
        })
        .fold(ground(terrain, x, z), f32::max)
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Frame `i` of `n`: in from beyond the near edge, high above, down to a few hundredths of a
/// unit over the ground (the highest within a short radius, so no hill is flown into), along
/// a gentle curve across the terrain, looking first at its centre and then ahead.
fn flight_camera(terrain: &ProceduralTerrain, i: u32, n: u32) -> (Camera, f32) {
    let t = i as f32 / (n.max(2) - 1) as f32;
    let at = |t: f32| Vec3::new(0.35 * (std::f32::consts::PI * t).sin(), 0.0, 1.6 - 2.2 * t);
    let p = at(t);
    let ahead = (at(t + 0.01) - p).normalize();
    let clearance = 1.4 * (1.0 - t).powf(2.5) + 0.025;
    let ground_near = highest_ground_near(terrain, p.x, p.z, 0.03);
    let eye = Vec3::new(p.x, ground_near + clearance, p.z);
    let forward = eye + ahead * 0.6 - Vec3::new(0.0, 0.04 + 0.1 * clearance, 0.0);
    let target = Vec3::ZERO.lerp(forward, smoothstep(0.0, 0.6, t));
    (Camera::looking_at(eye, target, 50f32.to_radians()), eye.y - ground(terrain, p.x, p.z))
}

/// The bundled path's frame rate: the fly-through's frames are this far apart in time.
const PATH_FPS: f32 = 24.0;
/// Frames in the bundled path.
pub const PATH_FRAMES: u32 = 48;

/// The bundled fly-through as a path: `frames` poses of `flight_camera`, at [`PATH_FPS`].
pub fn fly_through_path(frames: u32) -> Result<CameraPath> {
    let shape = ProceduralTerrain::new(procedural_terrain::DEFAULT_SIZE, 1)?;
    let frames = (0..frames).map(|i| PathFrame::of(i as f32 / PATH_FPS, &flight_camera(&shape, i, frames).0));
    Ok(CameraPath { frames: frames.collect() })
}

/// The cameras of the bundled fly-through: all of them, or `count` spread evenly over it
/// (its first and last included).
pub fn fly_through_cameras(count: Option<usize>) -> Result<Vec<Camera>> {
    let all = CameraPath::load(crate::scene::path::BUNDLED_FLY_THROUGH)?.cameras(None);
    Ok(match count {
        Some(n) if n < all.len() => (0..n).map(|k| all[k * (all.len() - 1) / (n - 1).max(1)]).collect(),
        _ => all,
    })
}

/// A flight over the default scene along `cameras`, `detail` drawn (adaptive displacement
/// is the default scene's), each frame timed on its own (the virtual texture streams as it
/// would in the window: nothing waits for pages).
pub(super) fn fly(bench: &mut Bencher, cameras: &[Camera], detail: SurfaceDetail) -> Result<Flight> {
    let gpu = bench.gpu;
    let spec = SceneSpec {
        model: ModelChoice::Builtin(BuiltinModel::Terrain),
        material: Some(crate::scene::DEFAULT_TERRAIN_MATERIAL.into()),
        ..Default::default()
    };
    let scene = Scene::load(&spec)?;
    let mut paged = bench.renderer.upload_scene_virtual(gpu, &scene, VtConfig::default())?;
    let shape = ProceduralTerrain::new(procedural_terrain::DEFAULT_SIZE, 1)?;
    let settings = RenderSettings { detail, ..terrain_settings() };
    let (targets, view) = (&bench.offscreen.targets, &bench.offscreen.view);
    let mut out = Vec::new();
    let mut faults_before = 0;
    for camera in cameras {
        let start = Instant::now();
        let stats =
            bench.renderer.draw_frame(gpu, &mut paged, (targets, view), (camera, &settings), FrameExtras::default())?;
        let adaptive = bench.renderer.adaptive_stats(gpu, &mut paged).or(stats.adaptive);
        let ms = start.elapsed().as_secs_f64() * 1000.0;
        let faults = paged.virtual_materials[0].stats().faults_total;
        let p = camera.position;
        out.push(FlightFrame {
            ms,
            triangles: adaptive.map_or(stats.triangles, |a| a.triangles),
            faults: faults - faults_before,
            patches_flat: adaptive.map_or(0, |a| a.patches_flat),
            clearance: p.y - ground(&shape, p.x, p.z),
        });
        faults_before = faults;
    }
    gpu.check_errors()?;
    let ms: Vec<f64> = out.iter().map(|f| f.ms).collect();
    let median_ms = super::median(ms.clone());
    let mut triangles: Vec<u64> = out.iter().map(|f| f.triangles).collect();
    triangles.sort_unstable();
    let vm = &paged.virtual_materials[0];
    let mut latencies = vm.latencies().to_vec();
    latencies.sort_unstable();
    Ok(Flight {
        material: vm.name.clone(),
        technique: crate::render::pipelines::techniques::info(detail).name.to_string(),
        median_ms,
        max_ms: ms.iter().copied().fold(0.0, f64::max),
        frames_over_3x_median: ms.iter().filter(|&&m| m > 3.0 * median_ms).count(),
        median_triangles: triangles[triangles.len() / 2],
        max_triangles: triangles[triangles.len() - 1],
        faults: faults_before,
        latency_p50: super::percentile(&latencies, 0.5),
        latency_p95: super::percentile(&latencies, 0.95),
        frames: out,
    })
}

/// The default scene's settings: displacement, adaptive, at the terrain's own displace ratio.
fn terrain_settings() -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode: TessMode::Adaptive,
        displace_ratio: procedural_terrain::DISPLACE_RATIO,
        ..Default::default()
    }
}

/// The fly-through's table as Markdown.
pub fn markdown(f: &Flight) -> String {
    let mut out = format!(
        "\nFlight over the terrain in the {} (the default scene), {}, {} frames, the last {:.3} units over the ground: \
         median {} ms a frame, slowest {} ms ({} frames over 3× the median), triangles median {} / most {}, {} page faults, \
         fault latency p50 {} / p95 {} frames.\n\n| frame | clearance | ms | triangles | faults | patches flat |\n|---:|---:|---:|---:|---:|---:|\n",
        f.material,
        f.technique,
        f.frames.len(),
        f.frames.last().map_or(0.0, |l| l.clearance),
        super::significant(f.median_ms),
        super::significant(f.max_ms),
        f.frames_over_3x_median,
        f.median_triangles,
        f.max_triangles,
        f.faults,
        f.latency_p50,
        f.latency_p95,
    );
    for (i, fr) in f.frames.iter().enumerate() {
        out += &format!(
            "| {i} | {:.3} | {} | {} | {} | {} |\n",
            fr.clearance,
            super::significant(fr.ms),
            fr.triangles,
            fr.faults,
            fr.patches_flat
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flight_stays_above_the_ground_and_comes_down_to_it() {
        let shape = ProceduralTerrain::new(procedural_terrain::DEFAULT_SIZE, 1).unwrap();
        let n = 48;
        let clearances: Vec<f32> = (0..n).map(|i| flight_camera(&shape, i, n).1).collect();
        assert!(clearances.iter().all(|&c| c > 0.02), "{clearances:?}");
        assert!(clearances[0] > 1.0 && clearances[n as usize - 1] < 0.05, "{clearances:?}");
    }

    /// The bundled path is the fly-through's; `TESSERA_UPDATE_BUNDLED_PATH=1` writes it again.
    #[test]
    fn the_bundled_path_is_the_fly_through() {
        let made = fly_through_path(PATH_FRAMES).unwrap();
        let file = crate::scene::path::bundled_fly_through();
        if std::env::var_os("TESSERA_UPDATE_BUNDLED_PATH").is_some() {
            std::fs::write(&file, made.to_json()).unwrap();
        }
        let bundled = CameraPath::load(crate::scene::path::BUNDLED_FLY_THROUGH).unwrap();
        assert_eq!(bundled.frames.len(), made.frames.len());
        for (a, b) in bundled.frames.iter().zip(&made.frames) {
            let (ca, cb) = (a.camera(), b.camera());
            let near = (ca.position - cb.position).length() + (ca.forward - cb.forward).length();
            assert!(near < 1e-5 && a.time == b.time, "{a:?} against {b:?}: run with TESSERA_UPDATE_BUNDLED_PATH=1");
        }
        let eight = fly_through_cameras(Some(8)).unwrap();
        assert_eq!(eight.len(), 8);
        assert_eq!(eight[7].position, made.frames[47].camera().position);
    }
}

//! `tessera render`: one frame without a window, written to a PNG, with optional JSON stats.

use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::gpu::GpuContext;
use crate::output::{check_output_path, refuse_overwrite};
use crate::render::load::SceneSetup;
use crate::render::record::compare::{Side, Split};
use crate::render::{FrameStats, HEADLESS_FORMAT, Offscreen, Renderer, check_scene_fits, upload_scene};
use crate::scene::Scene;
use crate::scene::camera::Camera;

#[derive(Serialize, Debug)]
pub struct RenderStats {
    pub triangles: u64,
    pub draw_calls: u32,
    pub technique: String,
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub msaa: u32,
    pub model: String,
    pub materials: Vec<String>,
    pub texture_bytes: u64,
    /// From process start to the frame's pixels on the CPU (after the virtual textures
    /// settled, with `--vt on`).
    pub time_to_first_frame_ms: f64,
    /// With `--vt on`: the virtual textures once settled, one entry per material.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vt: Option<VtReport>,
    /// What adaptive tessellation made of the frame (`--tess auto` with displacement).
    pub tessellation: Option<AdaptiveReport>,
}

#[derive(Serialize, Debug)]
pub struct AdaptiveReport {
    /// Triangles the visible patches wanted before the budget lowered their levels.
    pub triangles_wanted: u64,
    pub patches_culled: u32,
    pub patches_dropped: u32,
    /// Emitted patches whose inner level the flatness rule lowered.
    pub patches_flat: u32,
    pub budget_scaled: bool,
    /// Emitted patches by inner level: 1, 2–3, 4–7, 8–15, 16–31, 32–63, 64.
    pub patches_by_level: Vec<u32>,
}

#[derive(Serialize, Debug)]
pub struct VtReport {
    /// Frames rendered until the feedback reported no missing page.
    pub frames_to_settle: u32,
    pub settled: bool,
    pub materials: Vec<crate::render::materials::virtual_texture::VtStats>,
}

/// Frames `render --vt on` waits at most for the virtual textures to settle.
pub const SETTLE_FRAMES: u32 = 64;

/// What `tessera render` draws and where it writes it.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub setup: SceneSetup,
    /// The PNG to write.
    pub out: std::path::PathBuf,
    /// Also write what the frame did as JSON.
    pub stats: Option<std::path::PathBuf>,
    /// Overwrite existing output files.
    pub force: bool,
    /// Where the frame is seen from (`Camera::default()` unless the command line moves it).
    pub camera: Camera,
}

pub fn run_render(args: &RenderOptions) -> Result<RenderStats> {
    let start = Instant::now();
    for path in std::iter::once(&args.out).chain(&args.stats) {
        check_output_path(path)?;
        refuse_overwrite(path, args.force)?;
    }
    let setup = &args.setup;
    let (spec, settings) = (&setup.spec, setup.settings);
    let scene = Scene::load(spec)?;
    check_scene_fits(&scene, Some(settings.detail), setup.vt.is_some())?;
    let gpu = GpuContext::headless()?;
    // Before any pipeline or target exists: a frame too large for the adapter or the memory
    // budget is one error line, not a validation error or an allocation failure.
    crate::render::record::targets::check_frame_size(
        &gpu,
        HEADLESS_FORMAT,
        setup.renderer.msaa,
        setup.width,
        setup.height,
        true,
    )?;
    let mut renderer = Renderer::new(&gpu, setup.renderer_config(HEADLESS_FORMAT))?;
    let vt = setup.vt;
    let mut gpu_scene = upload_scene(&gpu, &renderer, &scene, vt)?;
    if let Some(note) = gpu_scene.fallback_note(settings.detail) {
        log::warn!("{note}");
    }
    let offscreen = Offscreen::try_new(&gpu, &renderer, setup.width, setup.height)?;
    let camera = args.camera;
    let (image, frame, frames_to_settle, technique) = match &setup.compare {
        None => {
            let settle = offscreen.settle(&gpu, &mut renderer, &mut gpu_scene, &camera, &settings, SETTLE_FRAMES)?;
            let (image, frame) = offscreen.render(&gpu, &mut renderer, &mut gpu_scene, &camera, &settings)?;
            (image, frame, settle, crate::render::pipelines::techniques::info(settings.detail).name.to_string())
        }
        Some(c) => {
            let right = c.right.apply(&settings);
            let split = Split { left: &settings, right: &right, divider: c.divider };
            let (image, [frame, _]) =
                offscreen.render_split(&gpu, &mut renderer, &mut gpu_scene, &camera, split, SETTLE_FRAMES)?;
            let left = Side { lighting: settings.lighting, detail: settings.detail };
            (image, frame, 0, format!("{} | {}", left.name(), c.right.name()))
        }
    };
    let vt = vt.map(|_| VtReport {
        frames_to_settle,
        settled: gpu_scene.virtual_textures_settled(),
        materials: gpu_scene.virtual_materials.iter().map(|m| m.stats()).collect(),
    });
    gpu.check_errors()?;
    warn_if_clamped(&frame, &settings, spec);
    let elapsed = start.elapsed().as_secs_f64() * 1000.0;
    image
        .to_image()
        .save_with_format(&args.out, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write PNG", args.out.display()))?;
    let stats = RenderStats {
        triangles: frame.triangles,
        draw_calls: frame.draw_calls,
        technique,
        adapter: gpu.adapter_name(),
        width: setup.width,
        height: setup.height,
        msaa: renderer.samples,
        model: spec.model.label(),
        materials: scene.materials.iter().map(|m| m.name.clone()).collect(),
        texture_bytes: gpu_scene.texture_bytes(),
        time_to_first_frame_ms: elapsed,
        vt,
        tessellation: frame.adaptive.map(|a| AdaptiveReport {
            triangles_wanted: a.wanted,
            patches_culled: a.patches_culled,
            patches_dropped: a.patches_dropped,
            patches_flat: a.patches_flat,
            budget_scaled: a.budget_scaled,
            patches_by_level: a.histogram.to_vec(),
        }),
    };
    log::info!("wrote {} ({} triangles, first frame after {:.0} ms)", args.out.display(), stats.triangles, elapsed);
    if let Some(path) = &args.stats {
        let json = serde_json::to_string_pretty(&stats)?;
        std::fs::write(path, json + "\n").with_context(|| format!("{}: cannot write stats", path.display()))?;
    }
    Ok(stats)
}

/// The triangle budget lowered the level asked for: say so, since the picture is not what
/// `--tess` named.
fn warn_if_clamped(frame: &FrameStats, settings: &crate::settings::RenderSettings, spec: &crate::scene::SceneSpec) {
    if frame.tess_clamped {
        log::warn!(
            "--tess {}: {} would exceed the displacement's budget of {} triangles; drawn at level {}",
            settings.tess_level,
            spec.model.label(),
            crate::tess::TRIANGLE_BUDGET,
            frame.tess_level
        );
    }
}

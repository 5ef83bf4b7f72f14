//! `tessera render`: one frame without a window, written to a PNG, with optional JSON stats.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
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
    /// With `--flip-against`: the frame's mean FLIP over the model against it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flip: Option<f32>,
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
    /// Measure the frame's FLIP against this, and print its mean over the model.
    pub flip_against: Option<FlipAgainst>,
    /// With `flip_against`: write the FLIP map here.
    pub flip_map: Option<PathBuf>,
}

/// What `render --flip-against` holds the frame to.
#[derive(Clone, Debug, PartialEq)]
pub enum FlipAgainst {
    /// The geometric truth (`quality::truth_settings`) at twice the size, box-filtered down.
    Truth,
    /// A picture of the frame's size.
    Image(PathBuf),
}

pub fn run_render(args: &RenderOptions) -> Result<RenderStats> {
    let start = Instant::now();
    for path in std::iter::once(&args.out).chain(&args.stats).chain(&args.flip_map) {
        check_output_path(path)?;
        refuse_overwrite(path, args.force)?;
    }
    let reference = match &args.flip_against {
        Some(FlipAgainst::Image(path)) => Some(load_reference(path, (args.setup.width, args.setup.height))?),
        _ => None,
    };
    let mut session = Session::new(&args.setup)?;
    let drawn = session.draw(&args.camera)?;
    let elapsed = start.elapsed().as_secs_f64() * 1000.0;
    write_png(&drawn.image, &args.out)?;
    let mut stats = session.stats(&drawn, elapsed);
    if let Some(against) = &args.flip_against {
        let reference = match reference {
            Some(image) => image,
            None => session.draw_truth(&args.camera)?,
        };
        let errors = crate::quality::error_map(&reference, &drawn.image, reference.pixel(0, 0));
        let what = match against {
            FlipAgainst::Truth => "the truth (displacement at uniform level 64, at twice the size)".to_string(),
            FlipAgainst::Image(p) => p.display().to_string(),
        };
        println!("FLIP against {what}: {:.4} mean over the model", errors.mean);
        if let Some(path) = &args.flip_map {
            write_png(&errors.map, path)?;
        }
        stats.flip = Some(errors.mean);
    }
    log::info!("wrote {} ({} triangles, first frame after {:.0} ms)", args.out.display(), stats.triangles, elapsed);
    if let Some(path) = &args.stats {
        let json = serde_json::to_string_pretty(&stats)?;
        std::fs::write(path, json + "\n").with_context(|| format!("{}: cannot write stats", path.display()))?;
    }
    Ok(stats)
}

/// `render --path`: every camera of `cameras` drawn into `dir` as `frame-0000.png`,
/// `frame-0001.png`, ... (numbered for a video tool), the folder made if need be; nothing is
/// drawn if any of them exists and `force` is off.
pub fn run_render_path(setup: &SceneSetup, cameras: &[Camera], dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    if dir.is_file() || dir.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        bail!("{}: a file; with --path, --out names the folder the frames go into", dir.display());
    }
    let files: Vec<PathBuf> = (0..cameras.len()).map(|i| dir.join(format!("frame-{i:04}.png"))).collect();
    for f in &files {
        refuse_overwrite(f, force)?;
    }
    let mut session = Session::new(setup)?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create folder", dir.display()))?;
    for (camera, file) in cameras.iter().zip(&files) {
        let drawn = session.draw(camera)?;
        write_png(&drawn.image, file)?;
    }
    log::info!("wrote {} frames into {}", files.len(), dir.display());
    Ok(files)
}

/// A picture to hold the frame to: a PNG of the frame's size.
fn load_reference(path: &Path, (width, height): (u32, u32)) -> Result<crate::gpu::ReadbackImage> {
    let image = image::open(path).with_context(|| format!("{}: cannot read the picture", path.display()))?.to_rgba8();
    if image.dimensions() != (width, height) {
        let (w, h) = image.dimensions();
        bail!("{}: {w}×{h}, not the frame's {width}×{height}", path.display());
    }
    Ok(crate::gpu::ReadbackImage { width, height, rgba: image.into_raw() })
}

fn write_png(image: &crate::gpu::ReadbackImage, path: &Path) -> Result<()> {
    image
        .to_image()
        .save_with_format(path, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write PNG", path.display()))
}

/// What `render` draws with: the scene on the GPU, the renderer and the offscreen target.
struct Session<'a> {
    setup: &'a SceneSetup,
    scene: Scene,
    gpu: GpuContext,
    renderer: Renderer,
    gpu_scene: crate::render::GpuScene,
    offscreen: Offscreen,
}

/// One frame drawn: its pixels, what it did, the frames the virtual textures took to settle
/// and the technique's name.
struct Drawn {
    image: crate::gpu::ReadbackImage,
    frame: FrameStats,
    frames_to_settle: u32,
    technique: String,
}

impl<'a> Session<'a> {
    fn new(setup: &'a SceneSetup) -> Result<Self> {
        let scene = Scene::load(&setup.spec)?;
        check_scene_fits(&scene, Some(setup.settings.detail), setup.vt.is_some())?;
        let gpu = GpuContext::headless_on(setup.backend)?;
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
        let renderer = Renderer::new(&gpu, setup.renderer_config(HEADLESS_FORMAT))?;
        let gpu_scene = upload_scene(&gpu, &renderer, &scene, setup.vt)?;
        if let Some(note) = gpu_scene.fallback_note(setup.settings.detail) {
            log::warn!("{note}");
        }
        let offscreen = Offscreen::try_new(&gpu, &renderer, setup.width, setup.height)?;
        Ok(Self { setup, scene, gpu, renderer, gpu_scene, offscreen })
    }

    /// The frame from `camera`, once the virtual textures have settled there.
    fn draw(&mut self, camera: &Camera) -> Result<Drawn> {
        let settings = self.setup.settings;
        let (gpu, renderer, gpu_scene, offscreen) =
            (&self.gpu, &mut self.renderer, &mut self.gpu_scene, &self.offscreen);
        let drawn = match &self.setup.compare {
            None => {
                let settle = offscreen.settle(gpu, renderer, gpu_scene, camera, &settings, SETTLE_FRAMES)?;
                let (image, frame) = offscreen.render(gpu, renderer, gpu_scene, camera, &settings)?;
                let technique = crate::render::pipelines::techniques::info(settings.detail).name.to_string();
                Drawn { image, frame, frames_to_settle: settle, technique }
            }
            Some(c) => {
                let right = c.right.apply(&settings);
                let split = Split { left: &settings, right: &right, divider: c.divider };
                let (image, [frame, _]) =
                    offscreen.render_split(gpu, renderer, gpu_scene, camera, split, SETTLE_FRAMES)?;
                let left = Side { lighting: settings.lighting, detail: settings.detail };
                Drawn { image, frame, frames_to_settle: 0, technique: format!("{} | {}", left.name(), c.right.name()) }
            }
        };
        self.gpu.check_errors()?;
        warn_if_clamped(&drawn.frame, &settings, &self.setup.spec);
        Ok(drawn)
    }

    /// The geometric truth from `camera`: the frame's scene and settings with displacement at
    /// uniform level 64, drawn at twice the size and box-filtered down.
    fn draw_truth(&mut self, camera: &Camera) -> Result<crate::gpu::ReadbackImage> {
        let (width, height) = (self.setup.width, self.setup.height);
        let reference = Offscreen::try_new(&self.gpu, &self.renderer, 2 * width, 2 * height)?;
        let (gpu, renderer, gpu_scene, settings) =
            (&self.gpu, &mut self.renderer, &mut self.gpu_scene, &self.setup.settings);
        let (truth, _) =
            crate::quality::draw_truth(gpu, renderer, gpu_scene, &reference, camera, settings, SETTLE_FRAMES)?;
        self.gpu.check_errors()?;
        Ok(truth)
    }

    fn stats(&self, drawn: &Drawn, elapsed: f64) -> RenderStats {
        let (setup, frame) = (self.setup, &drawn.frame);
        let vt = setup.vt.map(|_| VtReport {
            frames_to_settle: drawn.frames_to_settle,
            settled: self.gpu_scene.virtual_textures_settled(),
            materials: self.gpu_scene.virtual_materials.iter().map(|m| m.stats()).collect(),
        });
        RenderStats {
            triangles: frame.triangles,
            draw_calls: frame.draw_calls,
            technique: drawn.technique.clone(),
            adapter: self.gpu.adapter_name(),
            width: setup.width,
            height: setup.height,
            msaa: self.renderer.samples,
            model: setup.spec.model.label(),
            materials: self.scene.materials.iter().map(|m| m.name.clone()).collect(),
            texture_bytes: self.gpu_scene.texture_bytes(),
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
            flip: None,
        }
    }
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

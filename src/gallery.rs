//! `tessera gallery`: every lighting model × surface-detail technique of one model and
//! material in one picture, a row per lighting model and a column per technique, each cell
//! labelled with its names, the GPU time of its frame and its FLIP against the geometric truth
//! (`quality`, with the row's lighting). Each cell is a whole frame of the one renderer, drawn
//! offscreen as `tessera render` draws.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::chart::draw_text;
use crate::gpu::GpuContext;
use crate::output::{check_output_path, refuse_overwrite};
use crate::render::load::SceneSetup;
use crate::render::pipelines::{lighting, techniques};
use crate::render::{HEADLESS_FORMAT, Offscreen, Renderer, check_scene_fits, upload_scene};
use crate::scene::Scene;
use crate::scene::camera::Camera;
use crate::settings::{RenderSettings, SurfaceDetail};

/// What `tessera gallery` draws and where it writes it.
#[derive(Clone, Debug)]
pub struct GalleryOptions {
    /// The scene, the settings every cell starts from, and the cell's size.
    pub setup: SceneSetup,
    pub camera: Camera,
    pub out: PathBuf,
    pub force: bool,
}

/// One cell as drawn: its choice and the GPU time of its frame.
#[derive(Clone, Debug)]
pub struct GalleryCell {
    pub lighting: &'static str,
    pub technique: &'static str,
    /// `None` where the adapter has no timestamp queries.
    pub gpu_ms: Option<f64>,
    /// Mean FLIP over the model against the truth.
    pub flip: f32,
}

/// The strip above each cell that holds its label, and the sheet's title strip, in pixels.
const LABEL_HEIGHT: u32 = 50;
const TITLE_HEIGHT: u32 = 26;
const TEXT_SIZE: u32 = 13;
const BACKGROUND: [u8; 3] = [28, 31, 36];
const TEXT: [u8; 3] = [225, 228, 232];
/// Frames drawn before a cell's time is read: the profiler delivers a frame's times once the
/// next has been submitted, and the first frames of a choice build its pipelines.
const TIMED_FRAMES: u32 = 3;

pub fn run(args: &GalleryOptions) -> Result<Vec<GalleryCell>> {
    check_output_path(&args.out)?;
    refuse_overwrite(&args.out, args.force)?;
    let setup = &args.setup;
    let scene = Scene::load(&setup.spec)?;
    check_scene_fits(&scene, None, setup.vt.is_some())?;
    let gpu = GpuContext::headless()?;
    let (width, height) = (setup.width, setup.height);
    crate::render::record::targets::check_frame_size(&gpu, HEADLESS_FORMAT, setup.renderer.msaa, width, height, true)?;
    let mut renderer = Renderer::new(&gpu, setup.renderer_config(HEADLESS_FORMAT))?;
    let mut gpu_scene = upload_scene(&gpu, &renderer, &scene, setup.vt)?;
    let offscreen = Offscreen::try_new(&gpu, &renderer, width, height)?;
    let reference = Offscreen::try_new(&gpu, &renderer, 2 * width, 2 * height)?;
    let columns = SurfaceDetail::ALL.len() as u32;
    let rows = lighting::MODELS.len() as u32;
    let mut sheet = image::RgbImage::from_pixel(
        columns * width,
        TITLE_HEIGHT + rows * (LABEL_HEIGHT + height),
        image::Rgb(BACKGROUND),
    );
    let mut cells = Vec::new();
    for (row, model) in lighting::all().enumerate() {
        let lit = RenderSettings { lighting: model, ..setup.settings };
        let (truth, background) =
            crate::quality::draw_truth(&gpu, &mut renderer, &mut gpu_scene, &reference, &args.camera, &lit, 64)?;
        for (column, detail) in SurfaceDetail::ALL.into_iter().enumerate() {
            let settings = RenderSettings { lighting: model, detail, ..setup.settings };
            offscreen.settle(&gpu, &mut renderer, &mut gpu_scene, &args.camera, &settings, 64)?;
            let mut frame = None;
            for _ in 0..TIMED_FRAMES {
                frame = Some(offscreen.render(&gpu, &mut renderer, &mut gpu_scene, &args.camera, &settings)?.0);
            }
            let frame = frame.expect("TIMED_FRAMES > 0");
            let cell = GalleryCell {
                lighting: lighting::LightingInfo::of(model).name,
                technique: techniques::info(detail).name,
                gpu_ms: renderer.gpu_times.total_ms(),
                flip: crate::quality::flip_over_model(&truth, &frame, background),
            };
            let (x, y) = (column as u32 * width, TITLE_HEIGHT + row as u32 * (LABEL_HEIGHT + height));
            image::imageops::replace(
                &mut sheet,
                &image::DynamicImage::ImageRgba8(frame.to_image()).to_rgb8(),
                x.into(),
                (y + LABEL_HEIGHT).into(),
            );
            draw_text(&mut sheet, (x as i32 + 5, y as i32 + 3), &cell.label(), TEXT_SIZE, TEXT)?;
            eprintln!("  {}", cell.label().join(" · "));
            cells.push(cell);
        }
    }
    gpu.check_errors()?;
    let title = format!(
        "tessera gallery: {} in {}, {width}×{height} a cell, GPU time of one frame on {}; FLIP against displacement at level 64",
        setup.spec.model.label(),
        scene.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", "),
        gpu.adapter_name()
    );
    draw_text(&mut sheet, (5, 6), &[&title], TEXT_SIZE + 1, TEXT)?;
    sheet
        .save_with_format(&args.out, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write PNG", args.out.display()))?;
    log::info!("wrote {} ({} cells)", args.out.display(), cells.len());
    Ok(cells)
}

impl GalleryCell {
    /// The three lines above the cell: its lighting model, its technique, and its time and
    /// FLIP against the truth.
    fn label(&self) -> [String; 3] {
        let time = self.gpu_ms.map_or("no GPU timer".to_string(), |ms| format!("GPU {ms:.2} ms"));
        [self.lighting.to_string(), self.technique.to_string(), format!("{time}, FLIP {:.3}", self.flip)]
    }
}

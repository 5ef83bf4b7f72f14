//! Image quality by FLIP (NVIDIA's perceptual difference, through `nv-flip`, as wgpu's own
//! tests use it), over the pixels a model covers: the background is the same in both images
//! and would dilute the mean. And the geometric truth a frame is held to: displacement at
//! uniform level 64, drawn at twice the size and box-filtered down (`bench --techniques`,
//! `render --flip-against truth`).

use anyhow::Result;

use crate::gpu::{GpuContext, ReadbackImage};
use crate::render::{GpuScene, Offscreen, Renderer};
use crate::scene::camera::Camera;
use crate::settings::{RenderSettings, Shading, SurfaceDetail, TessMode};

/// The truth's settings for a frame of `settings`: its scene, lights and displace ratio, with
/// displacement at uniform level 64, shaded forward.
pub fn truth_settings(settings: &RenderSettings) -> RenderSettings {
    RenderSettings {
        detail: SurfaceDetail::Displacement,
        tess_mode: TessMode::Uniform,
        tess_level: 64,
        shading: Shading::Forward,
        ..*settings
    }
}

/// The truth of a frame of `settings` from `camera`: drawn into `reference` (twice the frame's
/// size), after up to `settle` frames for the virtual textures, and box-filtered down; with
/// its top-left pixel, taken as the background the comparisons leave out.
pub fn draw_truth(
    gpu: &GpuContext,
    renderer: &mut Renderer,
    scene: &mut GpuScene,
    reference: &Offscreen,
    camera: &Camera,
    settings: &RenderSettings,
    settle: u32,
) -> Result<(ReadbackImage, [u8; 4])> {
    let settings = truth_settings(settings);
    if settle > 0 {
        reference.settle(gpu, renderer, scene, camera, &settings, settle)?;
    }
    let truth = reference.render(gpu, renderer, scene, camera, &settings)?.0.half();
    let background = truth.pixel(0, 0);
    Ok((truth, background))
}

/// A frame's FLIP against a reference: the mean over the model's pixels, and the per-pixel
/// map in the magma colour scale (black: no difference; pale yellow: the most), with the
/// background pixels left black.
pub struct ErrorMap {
    pub mean: f32,
    pub map: ReadbackImage,
}

/// The error map of `test` against `reference`, the model being the pixels where either
/// differs from `background`.
pub fn error_map(reference: &ReadbackImage, test: &ReadbackImage, background: [u8; 4]) -> ErrorMap {
    assert_eq!((reference.width, reference.height), (test.width, test.height), "image sizes differ");
    let mask = model_mask(reference, test, background);
    let flip = nv_flip::flip(rgb8(reference), rgb8(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = masked_mean(&flip.to_vec(), &mask);
    let colours = flip.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    let rgba =
        colours.chunks_exact(3).zip(&mask).flat_map(|(c, &m)| if m { [c[0], c[1], c[2], 255] } else { [0, 0, 0, 255] });
    ErrorMap { mean, map: ReadbackImage { width: test.width, height: test.height, rgba: rgba.collect() } }
}

fn model_mask(reference: &ReadbackImage, test: &ReadbackImage, background: [u8; 4]) -> Vec<bool> {
    reference.covered(background).iter().zip(test.covered(background)).map(|(a, b)| *a || b).collect()
}

fn masked_mean(errors: &[f32], mask: &[bool]) -> f32 {
    let (sum, n) = errors.iter().zip(mask).filter(|(_, m)| **m).fold((0.0, 0), |(s, n), (e, _)| (s + e, n + 1));
    sum / n.max(1) as f32
}

fn rgb8(img: &ReadbackImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width, img.height, &rgb)
}

/// Mean FLIP error over the pixels where `mask` is set (0 = identical, 1 = maximal).
pub fn flip_mean_masked(reference: &ReadbackImage, test: &ReadbackImage, mask: &[bool]) -> f32 {
    assert_eq!((reference.width, reference.height), (test.width, test.height), "image sizes differ");
    let map = nv_flip::flip(rgb8(reference), rgb8(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    masked_mean(&map, mask)
}

/// Mean FLIP over the pixels that differ from `background` in either image.
pub fn flip_over_model(reference: &ReadbackImage, test: &ReadbackImage, background: [u8; 4]) -> f32 {
    flip_mean_masked(reference, test, &model_mask(reference, test, background))
}

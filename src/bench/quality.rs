//! Image quality by FLIP (NVIDIA's perceptual difference, through `nv-flip`, as wgpu's own
//! tests use it), over the pixels a model covers: the background is the same in both images
//! and would dilute the mean.

use crate::gpu::ReadbackImage;

fn rgb8(img: &ReadbackImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width, img.height, &rgb)
}

/// Mean FLIP error over the pixels where `mask` is set (0 = identical, 1 = maximal).
pub fn flip_mean_masked(reference: &ReadbackImage, test: &ReadbackImage, mask: &[bool]) -> f32 {
    assert_eq!((reference.width, reference.height), (test.width, test.height), "image sizes differ");
    let map = nv_flip::flip(rgb8(reference), rgb8(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    let (sum, n) = map.iter().zip(mask).filter(|(_, m)| **m).fold((0.0, 0), |(s, n), (e, _)| (s + e, n + 1));
    sum / n.max(1) as f32
}

/// Mean FLIP over the pixels that differ from `background` in either image.
pub fn flip_over_model(reference: &ReadbackImage, test: &ReadbackImage, background: [u8; 4]) -> f32 {
    let mask: Vec<bool> =
        reference.covered(background).iter().zip(test.covered(background)).map(|(a, b)| *a || b).collect();
    flip_mean_masked(reference, test, &mask)
}

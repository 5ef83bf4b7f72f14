//! Crack detection in displaced frames: background enclosed by the silhouette, and back faces
//! seen through the surface.

use tessera::settings::RenderSettings;

pub const MAGENTA: [f64; 4] = [1.0, 0.0, 1.0, 1.0];

/// `settings` as the crack tests draw: over magenta, back faces drawn and flagged. Back-face
/// culling is off, as the issue states the test: every displaced triangle is drawn, so the
/// only background inside the silhouette is background seen through a crack. (With culling
/// on, a large ratio folds the strip between a hard edge and the face interior over itself,
/// and a culled fold shows the background without any crack.)
pub fn crack_settings(settings: RenderSettings, watertight: bool) -> RenderSettings {
    RenderSettings { clear_color: MAGENTA, cull_back_faces: false, flag_back_faces: true, watertight, ..settings }
}

/// Crack pixels of a frame drawn with [`crack_settings`].
pub fn crack_pixels(img: &tessera::gpu::ReadbackImage) -> usize {
    enclosed_background(img) + back_face_pixels(img)
}

/// Magenta pixels not connected to the image border through magenta: holes inside the
/// silhouette. The test models are closed, so every one is a crack. Connection counts the
/// diagonals too: the outline's staircase can leave a background pixel that touches the
/// outside only at a corner, which is the outline, not a hole.
pub fn enclosed_background(img: &tessera::gpu::ReadbackImage) -> usize {
    let (w, h) = (img.width as i64, img.height as i64);
    let magenta: Vec<bool> = img.rgba.chunks_exact(4).map(|p| p[0] == 255 && p[1] == 0 && p[2] == 255).collect();
    let mut outside = vec![false; (w * h) as usize];
    let border = (0..w).flat_map(|x| [(x, 0), (x, h - 1)]).chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]));
    let mut stack: Vec<(i64, i64)> = border.collect();
    while let Some((x, y)) = stack.pop() {
        let i = (y * w + x) as usize;
        if !magenta[i] || outside[i] {
            continue;
        }
        outside[i] = true;
        for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
            let (nx, ny) = (x + dx, y + dy);
            if (0..w).contains(&nx) && (0..h).contains(&ny) {
                stack.push((nx, ny));
            }
        }
    }
    magenta.iter().zip(&outside).filter(|(m, o)| **m && !**o).count()
}

/// Where a front and a back face share a silhouette edge (the model's outline, or a brick's
/// edge beyond which its side faces away), the rasteriser's tie rule can hand a pixel centre
/// on that edge to the back face. Such pixels come alone or in short diagonal runs: at most 3
/// 8-connected ones over all the watertight cases below, against hundreds per view (253 to
/// 1844) where the thesis-style cube cracks.
pub const TIE_RUN: usize = 3;

/// Pixels of back faces drawn in the flag colour, in runs longer than [`TIE_RUN`]. A closed
/// surface seen from outside shows front faces only, so such a run is a look through a crack
/// at the inside of the far surface, including a notch at the silhouette's edge, which the
/// enclosed-background count cannot see because its background reaches the border.
pub fn back_face_pixels(img: &tessera::gpu::ReadbackImage) -> usize {
    let (w, h) = (img.width as usize, img.height as usize);
    let flag = tessera::settings::BACK_FACE_FLAG;
    let mut flagged: Vec<bool> = img.rgba.chunks_exact(4).map(|p| p[..3] == flag).collect();
    let mut total = 0;
    for start in 0..w * h {
        if !flagged[start] {
            continue;
        }
        flagged[start] = false;
        let (mut stack, mut run) = (vec![start], 0);
        while let Some(i) = stack.pop() {
            run += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                    let n = ny as usize * w + nx as usize;
                    if flagged[n] {
                        flagged[n] = false;
                        stack.push(n);
                    }
                }
            }
        }
        if run > TIE_RUN {
            total += run;
        }
    }
    total
}

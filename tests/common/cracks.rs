//! Crack detection in displaced frames: background enclosed by the silhouette, and back faces
//! seen through the surface.

/// Magenta pixels not connected to the image border through magenta: holes inside the
/// silhouette. The test models are closed, so every one is a crack.
pub fn enclosed_background(img: &tessera::gpu::ReadbackImage) -> usize {
    let (w, h) = (img.width as usize, img.height as usize);
    let magenta: Vec<bool> = img.rgba.chunks_exact(4).map(|p| p[0] == 255 && p[1] == 0 && p[2] == 255).collect();
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> =
        (0..w).flat_map(|x| [x, (h - 1) * w + x]).chain((0..h).flat_map(|y| [y * w, y * w + w - 1])).collect();
    while let Some(i) = stack.pop() {
        if !magenta[i] || outside[i] {
            continue;
        }
        outside[i] = true;
        let (x, y) = (i % w, i / w);
        if x > 0 {
            stack.push(i - 1);
        }
        if x + 1 < w {
            stack.push(i + 1);
        }
        if y > 0 {
            stack.push(i - w);
        }
        if y + 1 < h {
            stack.push(i + w);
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

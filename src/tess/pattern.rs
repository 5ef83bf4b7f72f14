//! A CPU reference of OpenGL's triangle tessellator for `layout(triangles, equal_spacing)` with
//! the three outer levels and the inner level all equal, which is how the thesis drives it. The
//! compute pre-pass (`shaders/tess_pattern.wgsl`) builds the same pattern on the GPU, and a test
//! holds the two together.
//!
//! The GL spec (4.6, 11.2.2.1) places the points; Mesa's tessellator, which comes from the D3D11
//! reference tessellator like most drivers', fixes the triangles. For an integer level n ≥ 2:
//! - the patch is cut into concentric triangular rings. Ring r has m = n − 2r segments per edge.
//!   Its corner nearest patch corner c has barycentric weight 1 − 4r/(3n) there and 2r/(3n) at
//!   the other two (the intersection of the perpendiculars through the first subdivision points,
//!   in the spec's words). Its edge points are evenly spaced;
//! - an odd n ends in one triangle (m = 1), and an even n ends in the centre point (m = 0);
//! - between ring r (m segments) and ring r + 1 (m − 2), each side is stitched with a corner
//!   triangle at each end and m − 2 quads between. Each quad is split by the diagonal that leans
//!   towards the middle of the side, so the diagonals mirror about it. `tests/gl_tessellator.rs`
//!   checks every level against Mesa's GL tessellator.
//!
//! Level 1 is the patch itself. So a level-n patch has 1.5n² triangles for even n,
//! (3n² − 1)/2 for odd n, and 1 for n = 1. That makes 6144 at level 64, and 31.5 million for
//! the thesis' 5120-triangle sphere.

/// The highest level GL guarantees (GL_MAX_TESS_GEN_LEVEL ≥ 64), and the thesis' maximum.
pub const MAX_LEVEL: u32 = 64;

/// The integer level `equal_spacing` tessellates with: clamped to 1..=64, rounded up.
pub fn effective_level(level: f32) -> u32 {
    if level.is_nan() {
        return 1;
    }
    (level.clamp(1.0, MAX_LEVEL as f32).ceil() as u32).clamp(1, MAX_LEVEL)
}

/// Triangles in one patch at integer level `n`.
pub fn triangle_count(n: u32) -> u32 {
    match n {
        0 | 1 => 1,
        n if n.is_multiple_of(2) => 3 * n * n / 2,
        n => (3 * n * n - 1) / 2,
    }
}

/// Distinct points in one patch at integer level `n`.
pub fn vertex_count(n: u32) -> u32 {
    match n {
        0 | 1 => 3,
        n if n.is_multiple_of(2) => 3 * (n / 2) * (n / 2 + 1) + 1,
        n => 3 * n.div_ceil(2) * n.div_ceil(2),
    }
}

/// Where a pattern point lies, which decides how the displaced draw evaluates it: points on the
/// patch boundary are evaluated from data shared with the neighbouring patch, so both sides
/// agree to the bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// Patch corner `c` (0, 1, 2).
    Corner(u32),
    /// On patch edge `edge` (from corner `edge` to corner `edge + 1 mod 3`), `step` of n
    /// segments from its start, 0 < step < n.
    Edge {
        edge: u32,
        step: u32,
    },
    Interior,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternPoint {
    /// Weights of patch corners 0, 1, 2 (GL's `gl_TessCoord`), summing to 1.
    pub bary: [f64; 3],
    pub kind: PointKind,
}

#[derive(Clone, Debug)]
pub struct TessPattern {
    pub level: u32,
    pub points: Vec<PatternPoint>,
    /// Counter-clockwise in the barycentric domain, as the patch corners 0, 1, 2 are.
    pub triangles: Vec<[u32; 3]>,
}

impl TessPattern {
    // One function on purpose: it mirrors `build_pattern` in tess_pattern.wgsl case for case,
    // and the two are compared side by side.
    pub fn new(level: u32) -> Self {
        let n = level.clamp(1, MAX_LEVEL);
        let mut points = Vec::with_capacity(vertex_count(n) as usize);
        let mut triangles = Vec::with_capacity(triangle_count(n) as usize);
        if n == 1 {
            for c in 0..3 {
                let mut bary = [0.0; 3];
                bary[c] = 1.0;
                points.push(PatternPoint { bary, kind: PointKind::Corner(c as u32) });
            }
            triangles.push([0, 1, 2]);
            return Self { level: n, points, triangles };
        }

        // ring_start[r]: index of ring r's first point; ring r lists its points side by side,
        // m per side, starting at its corner 0.
        let rings = n.div_ceil(2);
        let mut ring_start = Vec::new();
        for r in 0..rings {
            ring_start.push(points.len() as u32);
            let m = n - 2 * r;
            let corner = |c: usize| ring_corner(n, r, c);
            for side in 0..3 {
                let (a, b) = (corner(side), corner((side + 1) % 3));
                for j in 0..m {
                    let t = f64::from(j) / f64::from(m);
                    let bary = [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t);
                    let kind = match (r, j) {
                        (0, 0) => PointKind::Corner(side as u32),
                        (0, j) => PointKind::Edge { edge: side as u32, step: j },
                        _ => PointKind::Interior,
                    };
                    points.push(PatternPoint { bary, kind });
                }
            }
        }
        let centre = if n.is_multiple_of(2) {
            points.push(PatternPoint { bary: [1.0 / 3.0; 3], kind: PointKind::Interior });
            Some(points.len() as u32 - 1)
        } else {
            None
        };

        for r in 0..rings {
            let m = n - 2 * r;
            if m == 1 {
                let s = ring_start[r as usize];
                triangles.push([s, s + 1, s + 2]);
                continue;
            }
            for side in 0..3 {
                let outer = |j: u32| ring_point(&ring_start, n, r, side, j);
                let inner = |j: u32| match centre {
                    Some(c) if m == 2 => c,
                    _ => ring_point(&ring_start, n, r + 1, side, j),
                };
                for q in 0..2 * m - 2 {
                    triangles.push(strip_triangle(m, q, &outer, &inner));
                }
            }
        }
        debug_assert_eq!(points.len() as u32, vertex_count(n));
        debug_assert_eq!(triangles.len() as u32, triangle_count(n));
        Self { level: n, points, triangles }
    }

    /// Each triangle as its three barycentric points, for comparing with other tessellators.
    pub fn barycentric_triangles(&self) -> Vec<[[f64; 3]; 3]> {
        self.triangles.iter().map(|t| t.map(|i| self.points[i as usize].bary)).collect()
    }
}

/// Corner `c` of ring `r` at level `n`.
fn ring_corner(n: u32, r: u32, c: usize) -> [f64; 3] {
    let off = 2.0 * f64::from(r) / (3.0 * f64::from(n));
    let mut b = [off; 3];
    b[c] = 1.0 - 2.0 * off;
    b
}

/// Index of point `j` (0..=m, wrapping onto the next side at m) of side `side` of ring `r`.
fn ring_point(ring_start: &[u32], n: u32, r: u32, side: usize, j: u32) -> u32 {
    let m = n - 2 * r;
    ring_start[r as usize] + (side as u32 * m + j) % (3 * m)
}

/// Triangle `q` (0..2m−2) of the strip between an outer side of m segments and the inner side
/// of m − 2 segments facing it: a corner triangle, the quads, the other corner triangle.
pub fn strip_triangle(m: u32, q: u32, outer: &dyn Fn(u32) -> u32, inner: &dyn Fn(u32) -> u32) -> [u32; 3] {
    if q == 0 {
        return [outer(0), outer(1), inner(0)];
    }
    if q == 2 * m - 3 {
        return [outer(m - 1), outer(m), inner(m - 2)];
    }
    let j = 1 + (q - 1) / 2;
    let second = (q - 1) % 2 == 1;
    // Diagonals lean towards the middle of the side, mirroring about it: their inner ends lie
    // nearer the middle (inner(k) sits straight inward from outer(k + 1)).
    if j > m - 1 - j {
        if second { [outer(j + 1), inner(j), inner(j - 1)] } else { [outer(j), outer(j + 1), inner(j - 1)] }
    } else if second {
        [outer(j), inner(j), inner(j - 1)]
    } else {
        [outer(j), outer(j + 1), inner(j)]
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;

    fn area(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
        // Signed area in the (u, v) plane, as a fraction of the patch's.
        (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    }

    #[test]
    fn counts_follow_the_gl_rules_for_every_level() {
        for n in 1..=MAX_LEVEL {
            let p = TessPattern::new(n);
            assert_eq!(p.triangles.len() as u32, triangle_count(n), "level {n}");
            assert_eq!(p.points.len() as u32, vertex_count(n), "level {n}");
            // Euler: a triangulated disc with 3n boundary points has 2V − B − 2 triangles.
            if n > 1 {
                assert_eq!(triangle_count(n), 2 * vertex_count(n) - 3 * n - 2, "level {n}");
            }
        }
        assert_eq!(triangle_count(64), 6144);
        assert_eq!(triangle_count(2), 6);
        assert_eq!(triangle_count(3), 13);
        assert_eq!(5120 * u64::from(triangle_count(64)), 31_457_280);
    }

    #[test]
    fn fractional_levels_round_up_and_clamp() {
        assert_eq!(effective_level(1.0), 1);
        assert_eq!(effective_level(1.01), 2);
        assert_eq!(effective_level(31.5), 32);
        assert_eq!(effective_level(0.2), 1);
        assert_eq!(effective_level(1000.0), 64);
        assert_eq!(effective_level(f32::NAN), 1);
    }

    #[test]
    fn triangles_tile_the_patch_exactly_counter_clockwise() {
        for n in 1..=MAX_LEVEL {
            let p = TessPattern::new(n);
            let mut total = 0.0;
            let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &p.triangles {
                let [a, b, c] = t.map(|i| p.points[i as usize].bary);
                let s = area(a, b, c);
                assert!(s > 1e-9, "level {n}: triangle {t:?} is degenerate or clockwise");
                total += s;
                for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    *edges.entry((x, y)).or_default() += 1;
                }
            }
            assert!((total - 1.0).abs() < 1e-9, "level {n}: area {total}");
            // Every directed edge once; interior edges also once the other way: no overlaps, no
            // gaps, and exactly 3n boundary edges.
            assert!(edges.values().all(|&c| c == 1), "level {n}");
            let boundary = edges.keys().filter(|(x, y)| !edges.contains_key(&(*y, *x))).count() as u32;
            assert_eq!(boundary, 3 * n, "level {n}");
        }
    }

    #[test]
    fn points_sum_to_one_and_boundary_points_are_evenly_spaced() {
        for n in 1..=MAX_LEVEL {
            for pt in TessPattern::new(n).points {
                assert!((pt.bary.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                match pt.kind {
                    PointKind::Corner(c) => assert_eq!(pt.bary[c as usize], 1.0),
                    PointKind::Edge { edge, step } => {
                        let (a, b) = (edge as usize, (edge as usize + 1) % 3);
                        assert!((pt.bary[b] - f64::from(step) / f64::from(n)).abs() < 1e-12);
                        assert!((pt.bary[a] + pt.bary[b] - 1.0).abs() < 1e-12);
                    }
                    PointKind::Interior => assert!(pt.bary.iter().all(|&w| w > 0.0), "{pt:?}"),
                }
            }
        }
    }

    #[test]
    fn inner_ring_corners_follow_the_spec_construction() {
        // Level 3: the inner triangle's corner lies on the perpendiculars through the points
        // one third along the two edges at that corner: (5/9, 2/9, 2/9).
        let p = TessPattern::new(3);
        let inner: Vec<_> = p.points.iter().filter(|q| q.kind == PointKind::Interior).collect();
        assert_eq!(inner.len(), 3);
        assert!((inner[0].bary[0] - 5.0 / 9.0).abs() < 1e-12 && (inner[0].bary[1] - 2.0 / 9.0).abs() < 1e-12);
        // Level 2: the centre point.
        let p = TessPattern::new(2);
        assert!(p.points.iter().any(|q| q.bary.iter().all(|w| (w - 1.0 / 3.0).abs() < 1e-12)));
    }
}

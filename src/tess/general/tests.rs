use std::collections::HashMap;

use super::*;
use crate::tess::pattern::{MAX_LEVEL, TessPattern};

/// A small deterministic generator (xorshift), so the random cases are the same each run.
struct Rng(u64);

impl Rng {
    fn level(&mut self, max: f32) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        1.0 + (self.0 % 1_000_000) as f32 / 1_000_000.0 * (max - 1.0)
    }

    fn levels(&mut self, max: f32) -> TessLevels {
        TessLevels { outer: [self.level(max), self.level(max), self.level(max)], inner: self.level(max) }
    }
}

fn signed_area(t: [[f64; 3]; 3]) -> f64 {
    let [a, b, c] = t;
    (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
}

/// Points on the outer ring: as many as the outer levels have segments.
fn outer_ring(levels: TessLevels, spacing: Spacing) -> usize {
    let p = process(levels, spacing).expect("not discarded");
    if p.minimal { 3 } else { p.outer.iter().map(|f| f.points as usize).sum::<usize>() - 3 }
}

/// The pattern tiles the patch: no triangle clockwise (an inner level just above 1 makes
/// degenerate ones, as GL's does), areas summing to the patch's, every directed edge once,
/// and one boundary edge per outer segment.
fn check_tiling(p: &GeneralPattern, levels: TessLevels, spacing: Spacing) {
    let what = format!("{levels:?} {spacing:?}");
    let mut total = 0.0;
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for (t, b) in p.triangles.iter().zip(p.barycentric_triangles()) {
        let s = signed_area(b);
        assert!(s >= 0.0, "{what}: triangle {t:?} {b:?} is clockwise");
        total += s;
        for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *edges.entry((x, y)).or_default() += 1;
        }
    }
    assert!((total - 1.0).abs() < 1e-4, "{what}: area {total}");
    assert!(edges.values().all(|&c| c == 1), "{what}: an edge is used twice the same way");
    let boundary = edges.keys().filter(|(x, y)| !edges.contains_key(&(*y, *x))).count();
    assert_eq!(boundary, outer_ring(levels, spacing), "{what}: boundary edges");
}

#[test]
fn counts_are_what_tessellate_makes() {
    let check = |levels: TessLevels, spacing: Spacing| {
        let p = tessellate(levels, spacing);
        let made = (p.points.len() as u32, p.triangles.len() as u32);
        assert_eq!(counts(levels, spacing), made, "{levels:?} {spacing:?}");
    };
    let mut rng = Rng(0x51ab_c0de);
    for spacing in Spacing::ALL {
        for o in 0..8 * 8 * 8 * 8 {
            let l = |k: u32| (1 + (o >> (3 * k)) % 8) as f32;
            check(TessLevels { outer: [l(0), l(1), l(2)], inner: l(3) }, spacing);
        }
        for _ in 0..2000 {
            check(rng.levels(64.0), spacing);
        }
        check(TessLevels::uniform(64.0), spacing);
        check(TessLevels { outer: [0.0, 3.0, 3.0], inner: 3.0 }, spacing);
    }
}

#[test]
fn the_reciprocals_are_the_reference_table() {
    for (n, r) in [(1, 0x10000), (3, 0x5555), (6, 0x2aab), (7, 0x2492), (13, 0x13b1), (41, 0x63e), (63, 0x410)] {
        assert_eq!(reciprocal(n), r, "1/{n}");
    }
}

#[test]
fn uniform_equal_spacing_is_the_uniform_pattern() {
    for n in 1..=MAX_LEVEL {
        let general = tessellate(TessLevels::uniform(n as f32), Spacing::Equal);
        let uniform = TessPattern::new(n);
        assert_eq!(general.triangles.len(), uniform.triangles.len(), "level {n}");
        // The same triangles, each with the same cyclic order of points, up to the fixed
        // point's rounding (under (n/2 + 4) · 2⁻¹⁶, far below the points' spacing).
        let tol = (f64::from(n) / 2.0 + 4.0) / 65536.0;
        let points: Vec<[f64; 3]> = uniform.points.iter().map(|p| p.bary).collect();
        let nearest = |q: [f64; 3]| {
            let close = |p: &[f64; 3]| (0..3).all(|k| (p[k] - q[k]).abs() <= tol);
            points.iter().position(close).unwrap_or_else(|| panic!("level {n}: {q:?} is no uniform point"))
        };
        let cyclic = |t: [usize; 3]| {
            let first = (0..3).min_by_key(|&i| t[i]).unwrap();
            [0, 1, 2].map(|k| t[(first + k) % 3])
        };
        let mut a: Vec<_> = general.barycentric_triangles().into_iter().map(|t| cyclic(t.map(nearest))).collect();
        let mut b: Vec<_> = uniform.triangles.iter().map(|t| cyclic(t.map(|i| i as usize))).collect();
        a.sort();
        b.sort();
        assert_eq!(a, b, "level {n}");
    }
}

#[test]
fn every_small_combination_tiles_the_patch() {
    for spacing in Spacing::ALL {
        for o0 in 1..=8 {
            for o1 in 1..=8 {
                for o2 in 1..=8 {
                    for inner in 1..=8 {
                        let levels = TessLevels { outer: [o0 as f32, o1 as f32, o2 as f32], inner: inner as f32 };
                        check_tiling(&tessellate(levels, spacing), levels, spacing);
                    }
                }
            }
        }
    }
}

#[test]
fn random_fractional_levels_tile_the_patch() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for spacing in Spacing::ALL {
        for _ in 0..300 {
            let levels = rng.levels(64.0);
            check_tiling(&tessellate(levels, spacing), levels, spacing);
        }
    }
}

#[test]
fn an_edge_depends_on_its_own_level_only() {
    // What keeps neighbouring patches crack-free: the points on edge 0 (u = 0) are the same
    // whatever the other levels are.
    let mut rng = Rng(7);
    for spacing in Spacing::ALL {
        for _ in 0..50 {
            let edge = rng.level(64.0);
            let on_edge = |levels: TessLevels| {
                let mut v: Vec<[u32; 2]> =
                    tessellate(TessLevels { outer: [edge, levels.outer[1], levels.outer[2]], ..levels }, spacing)
                        .points
                        .into_iter()
                        .filter(|p| p[0] == 0.0)
                        .map(|p| [p[1].to_bits(), p[2].to_bits()])
                        .collect();
                v.sort();
                v
            };
            let (a, b) = (rng.levels(64.0), rng.levels(64.0));
            assert_eq!(on_edge(a), on_edge(b), "edge level {edge} {spacing:?}");
        }
    }
}

#[test]
fn gl_rules_for_rounding_and_the_inner_level() {
    let count = |outer: [f32; 3], inner: f32, spacing| tessellate(TessLevels { outer, inner }, spacing).triangles.len();
    // All ones: the patch itself.
    assert_eq!(count([1.0; 3], 1.0, Spacing::Equal), 1);
    assert_eq!(count([1.0; 3], 1.0, Spacing::FractionalOdd), 1);
    // Even spacing rounds 1 up to 2: six triangles round the centre.
    assert_eq!(count([1.0; 3], 1.0, Spacing::FractionalEven), 6);
    // An inner level of 1 beside an outer one above 1 is taken as 1 + ε: equal spacing
    // rounds it to 2 (a centre point), odd spacing to 3 (an inner triangle).
    let p = tessellate(TessLevels { outer: [2.0, 1.0, 1.0], inner: 1.0 }, Spacing::Equal);
    assert!(p.points.iter().any(|q| q.iter().all(|&w| (w - 1.0 / 3.0).abs() < 1e-4)), "a centre point");
    let levels = TessLevels { outer: [2.0, 1.0, 1.0], inner: 1.0 };
    let p = tessellate(levels, Spacing::FractionalOdd);
    assert_eq!(p.points.len(), outer_ring(levels, Spacing::FractionalOdd) + 3, "an inner triangle");
    // Equal spacing rounds up: 2.01 is 3.
    assert_eq!(count([2.01; 3], 2.01, Spacing::Equal), count([3.0; 3], 3.0, Spacing::Equal));
    // Clamped to the spacing's range.
    assert_eq!(count([100.0; 3], 100.0, Spacing::Equal), count([64.0; 3], 64.0, Spacing::Equal));
    assert_eq!(count([64.0; 3], 64.0, Spacing::FractionalOdd), count([63.0; 3], 63.0, Spacing::FractionalOdd));
    // GL discards a patch with an outer level ≤ 0 or NaN.
    assert_eq!(count([0.0, 4.0, 4.0], 4.0, Spacing::Equal), 0);
    assert_eq!(count([f32::NAN, 4.0, 4.0], 4.0, Spacing::FractionalEven), 0);
    // An inner level of NaN is the lowest one.
    assert_eq!(count([3.0; 3], f32::NAN, Spacing::FractionalOdd), count([3.0; 3], 1.0, Spacing::FractionalOdd));
}

#[test]
fn fractional_points_glide_as_the_level_rises() {
    // Points move continuously with the level: a small change of level moves no point far.
    for spacing in [Spacing::FractionalOdd, Spacing::FractionalEven] {
        let at = |l: f32| {
            let mut v: Vec<f32> = tessellate(TessLevels::uniform(l), spacing)
                .points
                .into_iter()
                .filter(|p| p[0] == 0.0)
                .map(|p| p[1])
                .collect();
            v.sort_by(f32::total_cmp);
            v
        };
        let (a, b) = (at(5.2), at(5.25));
        assert_eq!(a.len(), b.len(), "{spacing:?}");
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 0.01, "{spacing:?}: {x} → {y}");
        }
    }
}

//! The patches both tessellator tests run: every (outer0, outer1, outer2, inner) with levels
//! 1..=8, then seeded random fractional levels up to 64, then the extremes.

use tessera::tess::general::{Spacing, TessLevels};

/// Random cases per spacing.
pub const RANDOM_CASES: usize = 2000;

pub fn cases(spacing: Spacing) -> Vec<TessLevels> {
    let mut out = Vec::new();
    for o0 in 1..=8 {
        for o1 in 1..=8 {
            for o2 in 1..=8 {
                for inner in 1..=8 {
                    out.push(TessLevels { outer: [o0 as f32, o1 as f32, o2 as f32], inner: inner as f32 });
                }
            }
        }
    }
    let mut state = 0x2545_f491_4f6c_dd1d_u64 ^ spacing as u64;
    let mut level = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // Up to 64 in steps of 1/1024: fractional, and exact in f32.
        1.0 + (state % (63 * 1024)) as f32 / 1024.0
    };
    for _ in 0..RANDOM_CASES {
        out.push(TessLevels { outer: [level(), level(), level()], inner: level() });
    }
    out.push(TessLevels::uniform(64.0));
    out.push(TessLevels { outer: [64.0, 1.0, 64.0], inner: 1.0 });
    out.push(TessLevels { outer: [1.0, 1.0, 1.0], inner: 64.0 });
    out
}

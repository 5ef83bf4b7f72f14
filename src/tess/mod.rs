//! Tessellation without tessellation shaders: OpenGL's triangle tessellator in general
//! (`general`: any outer and inner levels, every spacing), its uniform pattern (a CPU
//! reference, and the WGSL pre-pass that builds it on the GPU), and the per-patch data that
//! keeps displaced meshes watertight.

pub mod figure;
pub mod flatness;
pub mod general;
pub mod patches;
pub mod pattern;

pub use patches::PatchData;
pub use pattern::{MAX_LEVEL, TessPattern, effective_level, triangle_count, vertex_count};

/// The most triangles one displaced draw may generate; higher levels are clamped (and the panel
/// and log say so). 2²⁸ is eight times the thesis' sphere at level 64, and keeps vertex counts
/// far from u32 overflow.
pub const TRIANGLE_BUDGET: u64 = 1 << 28;

/// The highest level at or below `level` whose `patches` stay within [`TRIANGLE_BUDGET`].
pub fn budgeted_level(level: u32, patches: u64) -> u32 {
    let mut n = level.clamp(1, MAX_LEVEL);
    while n > 1 && patches * u64::from(triangle_count(n)) > TRIANGLE_BUDGET {
        n -= 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_clamps_only_huge_meshes() {
        assert_eq!(budgeted_level(64, 5120), 64);
        assert_eq!(budgeted_level(64, 1_000_000), 13);
        assert!(1_000_000 * u64::from(triangle_count(13)) <= TRIANGLE_BUDGET);
        assert_eq!(budgeted_level(64, u64::MAX / 8192), 1);
    }
}

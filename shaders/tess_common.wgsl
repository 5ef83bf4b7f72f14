// The tessellation pattern as the compute pre-pass writes it and the displaced draw reads it.
// Rust twin: `render::tess::displacement::PatternPoint` (the tests check that the two agree).

const POINT_CORNER: u32 = 0u;
const POINT_EDGE: u32 = 1u;
const POINT_INTERIOR: u32 = 2u;

struct PatternPoint {
    // POINT_CORNER (index: the corner), POINT_EDGE (index: the edge, step: 1..n-1 segments
    // from its start), or POINT_INTERIOR.
    kind: u32,
    index: u32,
    step: u32,
    level: u32,
    // Weights of patch corners 0, 1, 2 (gl_TessCoord).
    bary: vec3<f32>,
}

// What adaptive tessellation's compute passes (tess_adaptive.wgsl) and the displaced vertex
// stage share: the records they hand over and the rules that turn an edge's record into its
// level. Both sides derive a shared point from the same record with the same operations, so
// neighbouring patches agree to the bit. The including shader binds `adaptive_edges` and
// `patches` (patch_data.wgsl).
#include "tess_fixed.wgsl"
#include "tess_levels.wgsl"

// One distinct mesh edge: a vertex at its canonical start and end, and its level this frame
// (the level pass writes it; after the budget pass it is final). Rust twin:
// `render::adaptive::AdaptiveEdge`.
struct AdaptiveEdge {
    start: u32,
    end: u32,
    level: f32,
}

// One emitted pattern point: its patch (mesh triangle) and its gl_TessCoord (u, v) in 16.16
// fixed point. Rust twin: `render::adaptive::EmittedPoint`.
struct EmittedPoint {
    patch_index: u32,
    u: u32,
    v: u32,
}

// A patch's outer levels in GL's order: outer level i belongs to the edge opposite corner i,
// which is patch edge i + 1 (edge e runs from corner e to corner e + 1).
fn patch_outer_levels(tri: u32) -> array<f32, 3> {
    let e = patches[tri].edges;
    return array<f32, 3>(
        clamp_level(adaptive_edges[e[1].id].level),
        clamp_level(adaptive_edges[e[2].id].level),
        clamp_level(adaptive_edges[e[0].id].level),
    );
}

// The inner level is the finest outer one: the interior's triangles are then no larger than
// the finest edge's segments, and it changes only where an edge's level does (ARCHITECTURE.md).
fn inner_from_outer(outer: array<f32, 3>) -> f32 {
    return max(max(outer[0], outer[1]), outer[2]);
}


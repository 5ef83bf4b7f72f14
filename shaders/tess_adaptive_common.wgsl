// What adaptive tessellation's compute passes (tess_adaptive.wgsl) and the displaced vertex
// stage share: the records they hand over and the rules that turn an edge's record into its
// level. Both sides derive a shared point from the same record with the same operations, so
// neighbouring patches agree to the bit. The including shader binds `adaptive_edges`,
// `adaptive_patches` and `patches` (patch_data.wgsl).
#include "tess_fixed.wgsl"
#include "tess_levels.wgsl"

// One distinct mesh edge: a vertex at its canonical start and end, and its level this frame
// (the level pass writes it; after the budget pass it is final). Rust twin:
// `render::tess::adaptive::AdaptiveEdge`.
struct AdaptiveEdge {
    start: u32,
    end: u32,
    // 1 where the edge is flat (its heights project to under `frame.tess_flat_level`'s
    // pixels), else `screen`.
    level: f32,
    // The level from the edge's length on screen alone, which the patches' inner levels start
    // from.
    screen: f32,
    // The heights the edge can be displaced by (tess::flatness), in 0..1.
    height_min: f32,
    height_max: f32,
}

// What adaptive mode keeps per patch. Rust twin: `render::tess::adaptive::AdaptivePatch`.
struct AdaptivePatch {
    // The heights the patch can be displaced by, in 0..1.
    height_min: f32,
    height_max: f32,
    // The inner level the pattern pass tessellated the patch at this frame.
    inner: f32,
    // Its points in the emitted list this frame: first_point .. first_point + points (none
    // where it was culled or dropped), which the domain pass evaluates patch by patch.
    first_point: u32,
    points: u32,
}

// One emitted pattern point: its patch (mesh triangle) and its gl_TessCoord (u, v) in 16.16
// fixed point. Rust twin: `render::tess::adaptive::EmittedPoint`.
struct EmittedPoint {
    patch_index: u32,
    u: u32,
    v: u32,
}

// Invocations in a workgroup of adaptive mode's domain pass (displacement.wgsl's
// `cs_domain_adaptive`), one patch each, which `close_part` sizes its dispatch by.
const DOMAIN_WORKGROUP: u32 = 64u;
// Points one invocation of either mode's domain pass evaluates, its patch's data read once for
// them all (`DOMAIN_SLICE` in src/render/tess/displacement.rs).
const DOMAIN_SLICE: u32 = 64u;

// What `close_part` hands each mesh part: its indexed indirect draw (wgpu's
// DrawIndexedIndirectArgs, the first five fields), the domain pass's indirect dispatch over
// the part's emitted points (DispatchIndirectArgs), and those points. Rust twin:
// `render::tess::adaptive::PartArgs`.
struct PartArgs {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    base_vertex: i32,
    first_instance: u32,
    groups_x: u32,
    groups_y: u32,
    groups_z: u32,
    first_point: u32,
    points: u32,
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

// The finest rule (`settings::InnerLevel::Finest`; the area rule is `scaled_levels`' in
// tess_adaptive.wgsl): the inner level is the finest outer one, so the interior's triangles are
// no larger than the finest edge's segments.
// Where the height map is flat that is all; elsewhere it is at least the finest edge's level
// from the screen alone (`screen`), so a bump inside a patch with flat edges keeps its points.
fn inner_from_outer(outer: array<f32, 3>, screen: f32, flat: bool) -> f32 {
    let finest = max(max(outer[0], outer[1]), outer[2]);
    return select(max(finest, screen), finest, flat);
}


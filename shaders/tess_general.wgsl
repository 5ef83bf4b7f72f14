// OpenGL's triangle tessellator in general on the GPU: one invocation tessellates one patch of
// its own levels (three outer, one inner) and spacing into its own slice of the point and
// triangle buffers. It mirrors src/tess/general.rs step for step, in the same 16.16 fixed
// point, so the two agree to the bit (tests/general_pattern.rs).

#include "tess_general_core.wgsl"

// Rust twin: `render::tess::general_pattern::GeneralParams`.
struct GeneralParams {
    patches: u32,
    // SPACING_EQUAL, SPACING_FRACTIONAL_ODD or SPACING_FRACTIONAL_EVEN.
    spacing: u32,
    // Room for each patch's points and triangles.
    points_per_patch: u32,
    triangles_per_patch: u32,
}

// Rust twin: `render::tess::general_pattern::PatchCounts`.
struct PatchCounts {
    points: u32,
    triangles: u32,
    // What `pattern_counts` says the patch has, which the adaptive draw allocates by.
    counted_points: u32,
    counted_triangles: u32,
}

@group(0) @binding(0) var<uniform> params: GeneralParams;
@group(0) @binding(1) var<storage, read> levels: array<PatchLevels>;
// Each point as its (u, v) in 16.16 fixed point.
@group(0) @binding(2) var<storage, read_write> points: array<vec2<u32>>;
// Three point indices a triangle (a vec3 array would be padded to four).
@group(0) @binding(3) var<storage, read_write> triangles: array<u32>;
@group(0) @binding(4) var<storage, read_write> counts: array<PatchCounts>;

fn store_point(b: ptr<function, Builder>, index: u32, u: u32, v: u32) {
    points[(*b).point_base + index] = vec2<u32>(u, v);
}

// Three point indices a triangle (a vec3 array would be padded to four).
fn store_triangle(b: ptr<function, Builder>, index: u32, x: u32, y: u32, z: u32) {
    let at = 3u * ((*b).triangle_base + index);
    triangles[at] = x;
    triangles[at + 1u] = y;
    triangles[at + 2u] = z;
}

@compute @workgroup_size(64)
fn build_general(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = id.x;
    if p >= params.patches {
        return;
    }
    var b: Builder;
    b.point_base = p * params.points_per_patch;
    b.triangle_base = p * params.triangles_per_patch;
    b.point_room = params.points_per_patch;
    b.triangle_room = params.triangles_per_patch;
    tessellate(&b, levels[p], params.spacing);
    let counted = pattern_counts(levels[p], params.spacing);
    counts[p] = PatchCounts(b.points, b.triangles, counted.x, counted.y);
}

// Adaptive tessellation's compute passes, in the order the renderer dispatches them
// (src/render/tess/adaptive.rs):
//   measure_edges  every distinct edge gets its level from its projected length (1 where
//                  its heights are flat on screen);
//   count_patches  every visible patch's triangle count at those levels, summed;
//   fit_budget     one invocation: the scale that keeps the sum within the triangle budget;
//   scale_edges    every edge's final level (the scale applied, clamped);
//   emit_patches   per mesh part: every visible patch tessellated into the emitted lists, at
//                  the offsets an atomic counter hands out;
//   close_part     one invocation per part: the part's indexed indirect draw, and the
//                  indirect dispatch of its domain pass over the points it emitted.
// Culled patches emit nothing. A patch that does not fit the lists is dropped, with every
// patch after it in the lists, so no draw reads what was not written this frame.
#include "frame.wgsl"
#include "tess_general_core.wgsl"
#include "patch_data.wgsl"
#include "tess_adaptive_common.wgsl"

// Rust twin: `render::tess::adaptive::AdaptiveParams`. One copy per mesh part, at a dynamic offset.
struct AdaptiveParams {
    // This part's patches: mesh triangles first_patch .. first_patch + part_patches.
    first_patch: u32,
    part_patches: u32,
    // Which entry of `state.args` this part's draw is.
    part: u32,
    // Every patch and distinct edge of the mesh.
    patches: u32,
    edges: u32,
    // SPACING_* (tess_general_core.wgsl).
    spacing: u32,
    // 1: patches that face away are culled too (back-face culling is on).
    cull_back: u32,
    // 3 for triangles, 6 for the line-list wireframe.
    indices_per_triangle: u32,
    // The most triangles a frame may emit, and the lists' room.
    budget: u32,
    triangle_room: u32,
    point_room: u32,
    // 0: displace as the thesis does (no shared-edge rule), so the bounds follow it.
    watertight: u32,
    // 0: no patch is culled (the tests compare against it).
    cull_patches: u32,
    // INNER_* below (`settings::InnerLevel`).
    inner_rule: u32,
}

const INNER_FINEST: u32 = 0u;
const INNER_AREA: u32 = 1u;
const INNER_AREA_LEAST: f32 = 3.0;

// The frame's counters, reset by the renderer before the passes. Rust twin:
// `render::tess::adaptive::AdaptiveCounters` (which reads them back for the stats).
struct AdaptiveCounters {
    // Triangles the visible patches want at the current scale (counted, then reset, by each
    // count and fit).
    wanted: atomic<u32>,
    // The first count: at the unscaled levels.
    first_wanted: u32,
    // Triangles and points handed out.
    triangles: atomic<u32>,
    points: atomic<u32>,
    // The first triangle offset that did not fit (0xffffffff: none).
    overflow_at: atomic<u32>,
    culled: atomic<u32>,
    dropped: atomic<u32>,
    // Emitted patches whose inner level the flatness rule lowered.
    flat: atomic<u32>,
    // Where the next part's triangles and points start (close_part writes them).
    part_start: u32,
    point_start: u32,
    // The budget's scale of every level (1: within budget).
    scale: f32,
    // The most points one emitted patch has (the domain pass's slices a patch).
    most_points: atomic<u32>,
    // Emitted patches by inner level: 1, 2–3, 4–7, 8–15, 16–31, 32–63, 64 and above.
    histogram: array<atomic<u32>, 8>,
}

// The counters, then each mesh part's draw and domain pass (copied to the indirect buffer
// after the passes).
struct AdaptiveState {
    counters: AdaptiveCounters,
    args: array<PartArgs>,
}

@group(1) @binding(0) var<uniform> params: AdaptiveParams;
@group(1) @binding(1) var<storage, read> mesh_vertices: array<f32>;
@group(1) @binding(2) var<storage, read> mesh_indices: array<u32>;
@group(1) @binding(3) var<storage, read> weld: array<WeldRecord>;
@group(1) @binding(4) var<storage, read> patches: array<PatchRecord>;
@group(1) @binding(5) var<storage, read_write> adaptive_edges: array<AdaptiveEdge>;
@group(1) @binding(6) var<storage, read_write> state: AdaptiveState;
@group(1) @binding(7) var<storage, read_write> emitted_points: array<EmittedPoint>;
@group(1) @binding(8) var<storage, read_write> emitted_indices: array<u32>;
@group(1) @binding(9) var<storage, read_write> adaptive_patches: array<AdaptivePatch>;

const NO_OVERFLOW: u32 = 0xffffffffu;
// Culling's spare room: bounds are grown by this share of the displacement range.
const BOUNDS_SLACK: f32 = 0.05;
// sin(15°): how far past edge-on a patch must face away to be culled.
const BACK_MARGIN: f32 = 0.26;

fn world_position(p: vec3<f32>) -> vec3<f32> {
    return (frame.model * vec4<f32>(p, 1.0)).xyz;
}

fn world_direction(d: vec3<f32>) -> vec3<f32> {
    let nm = mat3x3<f32>(frame.normal_matrix[0].xyz, frame.normal_matrix[1].xyz, frame.normal_matrix[2].xyz);
    return normalize(nm * d);
}

@compute @workgroup_size(64)
fn measure_edges(@builtin(global_invocation_id) id: vec3<u32>) {
    let e = id.x;
    if e >= params.edges {
        return;
    }
    let edge = adaptive_edges[e];
    let a = world_position(vertex_position(edge.start));
    let c = world_position(vertex_position(edge.end));
    let screen = level_for(distance(a, c), distance(0.5 * (a + c), frame.camera_pos));
    let spread = min(dot(world_direction(displace_direction(edge.start)), world_direction(displace_direction(edge.end))), 1.0);
    let extent = displacement_extent(vec2<f32>(edge.height_min, edge.height_max), spread);
    let near = min(distance(a, frame.camera_pos), distance(c, frame.camera_pos));
    adaptive_edges[e].screen = screen;
    adaptive_edges[e].level = select(screen, 1.0, is_flat(extent, near));
}

// The smallest cosine between the corners' displacement directions: how far interpolated
// (renormalised) directions can bow out between them.
fn direction_spread(directions: array<vec3<f32>, 3>) -> f32 {
    var cos_min = 1.0;
    for (var i = 0u; i < 3u; i++) {
        cos_min = min(cos_min, dot(directions[i], directions[(i + 1u) % 3u]));
    }
    return cos_min;
}

// How far apart, in world units, the points of a piece of surface with heights in `h` can be
// displaced from the flat triangle through its corners: the heights' range, and how far the
// interpolated directions (of smallest cosine `cos_min` between corners) bow out at the
// highest height.
fn displacement_extent(h: vec2<f32>, cos_min: f32) -> f32 {
    let r = abs(frame.displace_ratio);
    return r * ((h.y - h.x) + max(abs(h.x), abs(h.y)) * (1.0 - cos_min));
}

// The patch's heights project to under the flatness threshold from its nearest corner.
fn patch_flat(tri: u32) -> bool {
    let idx = patch_corners(tri);
    var directions: array<vec3<f32>, 3>;
    var near = 3.4e38;
    for (var i = 0u; i < 3u; i++) {
        directions[i] = world_direction(displace_direction(idx[i]));
        near = min(near, distance(world_position(vertex_position(idx[i])), frame.camera_pos));
    }
    let h = adaptive_patches[tri];
    return is_flat(displacement_extent(vec2<f32>(h.height_min, h.height_max), direction_spread(directions)), near);
}

// The patch's six bounding points: each corner at the lowest and the highest displacement.
struct Prism {
    low: array<vec3<f32>, 3>,
    high: array<vec3<f32>, 3>,
    directions: array<vec3<f32>, 3>,
}

fn patch_prism(tri: u32) -> Prism {
    let idx = patch_corners(tri);
    let r = frame.displace_ratio;
    var p: Prism;
    for (var i = 0u; i < 3u; i++) {
        let pos = world_position(vertex_position(idx[i]));
        var dir = world_direction(displace_direction(idx[i]));
        if params.watertight == 0u {
            dir = world_direction(vertex_normal(idx[i]));
        }
        p.directions[i] = dir;
        p.low[i] = pos + dir * min(r, 0.0);
        p.high[i] = pos + dir * max(r, 0.0);
    }
    return p;
}

// Outside the view frustum, with the bounding sphere of the prism grown by how far the
// interpolated (renormalised) directions can bow out past it.
fn outside_frustum(p: Prism) -> bool {
    var centre = vec3<f32>(0.0);
    for (var i = 0u; i < 3u; i++) {
        centre += (p.low[i] + p.high[i]) / 6.0;
    }
    var radius = 0.0;
    for (var i = 0u; i < 3u; i++) {
        radius = max(radius, max(distance(centre, p.low[i]), distance(centre, p.high[i])));
    }
    radius += abs(frame.displace_ratio) * ((1.0 - max(direction_spread(p.directions), 0.0)) + BOUNDS_SLACK);
    let m = frame.view_proj;
    let row = array<vec4<f32>, 4>(
        vec4<f32>(m[0][0], m[1][0], m[2][0], m[3][0]),
        vec4<f32>(m[0][1], m[1][1], m[2][1], m[3][1]),
        vec4<f32>(m[0][2], m[1][2], m[2][2], m[3][2]),
        vec4<f32>(m[0][3], m[1][3], m[2][3], m[3][3]),
    );
    // wgpu's clip volume: -w <= x, y <= w and 0 <= z <= w.
    let planes = array<vec4<f32>, 6>(row[3] + row[0], row[3] - row[0], row[3] + row[1], row[3] - row[1], row[2], row[3] - row[2]);
    for (var k = 0u; k < 6u; k++) {
        let n = planes[k];
        let len = length(n.xyz);
        if len > 0.0 && (dot(n.xyz, centre) + n.w) / len < -radius {
            return true;
        }
    }
    return false;
}

// Facing away: the eye is behind the face's plane and behind every corner direction's plane,
// through all six points, by at least BACK_MARGIN (the sine of the angle). The margin keeps
// the patches near the silhouette, whose relief can turn single micro-triangles towards the
// eye; steeper relief than that margin allows can still lose a silhouette pixel
// (ARCHITECTURE.md, Known limits).
fn faces_away(p: Prism) -> bool {
    let face = normalize(cross(p.low[1] - p.low[0], p.low[2] - p.low[0]));
    for (var j = 0u; j < 6u; j++) {
        var q = p.low[j % 3u];
        if j >= 3u {
            q = p.high[j % 3u];
        }
        let to_eye = normalize(frame.camera_pos - q);
        if dot(face, to_eye) > -BACK_MARGIN {
            return false;
        }
        for (var i = 0u; i < 3u; i++) {
            if dot(p.directions[i], to_eye) > -BACK_MARGIN {
                return false;
            }
        }
    }
    return true;
}

fn patch_visible(tri: u32) -> bool {
    if params.cull_patches == 0u {
        return true;
    }
    let p = patch_prism(tri);
    return !outside_frustum(p) && !(params.cull_back != 0u && faces_away(p));
}

// The inner level the patch's area calls for: an inner level n puts about 3n²/4 points in
// the patch, so n = sqrt(4A/3) / s makes one point per s² for a target of s pixels a segment.
// As the edges, from the sphere round the patch, so that it does not shrink edge-on.
fn area_level(tri: u32) -> f32 {
    let idx = patch_corners(tri);
    let a = world_position(vertex_position(idx[0]));
    let b = world_position(vertex_position(idx[1]));
    let c = world_position(vertex_position(idx[2]));
    let area = 0.5 * length(cross(b - a, c - a));
    return level_for(sqrt(area * (4.0 / 3.0)), distance((a + b + c) / 3.0, frame.camera_pos));
}

// The patch's levels at the budget's scale `k` (1 once `scale_edges` has made them final).
fn scaled_levels(tri: u32, k: f32, flat: bool) -> PatchLevels {
    let e = patches[tri].edges;
    let outer = array<f32, 3>(
        clamp_level(adaptive_edges[e[1].id].level * k),
        clamp_level(adaptive_edges[e[2].id].level * k),
        clamp_level(adaptive_edges[e[0].id].level * k),
    );
    if params.inner_rule == INNER_AREA {
        // No pass stores the area's level, so it takes the budget's whole scale, where `k` is
        // what the edges still lack. It is at least 3 (or the finest outer level, if lower):
        // odd spacing puts the inner ring a fractional segment from the edges, so an inner level
        // just above 1 beside finer edges makes a band of slivers that displacement folds over.
        let finest = max(max(outer[0], outer[1]), outer[2]);
        let area = clamp_level(area_level(tri) * state.counters.scale);
        return PatchLevels(outer, max(select(area, 1.0, flat), min(finest, INNER_AREA_LEAST)));
    }
    let screen = max(max(adaptive_edges[e[0].id].screen, adaptive_edges[e[1].id].screen), adaptive_edges[e[2].id].screen);
    return PatchLevels(outer, inner_from_outer(outer, clamp_level(screen * k), flat));
}

@compute @workgroup_size(64)
fn count_patches(@builtin(global_invocation_id) id: vec3<u32>) {
    let tri = id.x;
    if tri >= params.patches || !patch_visible(tri) {
        return;
    }
    let levels = scaled_levels(tri, state.counters.scale, patch_flat(tri));
    atomicAdd(&state.counters.wanted, pattern_counts(levels, params.spacing).y);
}

// Run after each count: lowers the scale where the count exceeds the budget. Triangles grow
// with the square of the level, but levels round up and cannot go below 1, so one step falls
// short; the renderer counts and fits a few times.
@compute @workgroup_size(1)
fn fit_budget() {
    let wanted = atomicLoad(&state.counters.wanted);
    if state.counters.first_wanted == 0u {
        state.counters.first_wanted = wanted;
    }
    // The first step takes triangles as growing with the square of the scale, as they do while
    // inner levels follow it. Later steps take them as linear, as they are once levels reach
    // their floors (or the area's inner level is held at its least), so that the last count
    // fits.
    if wanted > params.budget {
        let step = f32(params.budget) / f32(wanted);
        state.counters.scale *= select(step, sqrt(step), state.counters.first_wanted == wanted) * 0.95;
    }
    atomicStore(&state.counters.wanted, 0u);
}

@compute @workgroup_size(64)
fn scale_edges(@builtin(global_invocation_id) id: vec3<u32>) {
    let e = id.x;
    if e >= params.edges {
        return;
    }
    let k = state.counters.scale;
    adaptive_edges[e].level = clamp_level(adaptive_edges[e].level * k);
    adaptive_edges[e].screen = clamp_level(adaptive_edges[e].screen * k);
}

// The patch `emit_patches` is tessellating, for `store_point`.
var<private> current_patch: u32;

fn store_point(b: ptr<function, Builder>, index: u32, u: u32, v: u32) {
    emitted_points[(*b).point_base + index] = EmittedPoint(current_patch, u, v);
}

fn store_triangle(b: ptr<function, Builder>, index: u32, x: u32, y: u32, z: u32) {
    let base = (*b).point_base;
    let at = params.indices_per_triangle * ((*b).triangle_base + index);
    if params.indices_per_triangle == 6u {
        // The line-list wireframe: the triangle's three edges.
        emitted_indices[at] = base + x;
        emitted_indices[at + 1u] = base + y;
        emitted_indices[at + 2u] = base + y;
        emitted_indices[at + 3u] = base + z;
        emitted_indices[at + 4u] = base + z;
        emitted_indices[at + 5u] = base + x;
        return;
    }
    emitted_indices[at] = base + x;
    emitted_indices[at + 1u] = base + y;
    emitted_indices[at + 2u] = base + z;
}

fn histogram_bucket(inner: f32) -> u32 {
    return min(u32(floor(log2(max(inner, 1.0)))), 6u);
}

@compute @workgroup_size(64)
fn emit_patches(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.part_patches {
        return;
    }
    let tri = params.first_patch + id.x;
    adaptive_patches[tri].points = 0u;
    if !patch_visible(tri) {
        atomicAdd(&state.counters.culled, 1u);
        return;
    }
    let flat = patch_flat(tri);
    let levels = scaled_levels(tri, 1.0, flat);
    let counts = pattern_counts(levels, params.spacing);
    // Once the lists are full nothing more is handed out, so the counters cannot wrap.
    if atomicLoad(&state.counters.triangles) > params.triangle_room || atomicLoad(&state.counters.points) > params.point_room {
        atomicAdd(&state.counters.dropped, 1u);
        return;
    }
    let first_triangle = atomicAdd(&state.counters.triangles, counts.y);
    let first_point = atomicAdd(&state.counters.points, counts.x);
    let fits_triangles = first_triangle <= params.triangle_room && counts.y <= params.triangle_room - first_triangle;
    let fits_points = first_point <= params.point_room && counts.x <= params.point_room - first_point;
    if !(fits_triangles && fits_points) {
        atomicMin(&state.counters.overflow_at, first_triangle);
        atomicAdd(&state.counters.dropped, 1u);
        return;
    }
    atomicAdd(&state.counters.histogram[histogram_bucket(levels.inner)], 1u);
    if flat && levels.inner < scaled_levels(tri, 1.0, false).inner {
        atomicAdd(&state.counters.flat, 1u);
    }
    adaptive_patches[tri].inner = levels.inner;
    adaptive_patches[tri].first_point = first_point;
    adaptive_patches[tri].points = counts.x;
    atomicMax(&state.counters.most_points, counts.x);
    current_patch = tri;
    var b: Builder;
    b.point_base = first_point;
    b.triangle_base = first_triangle;
    b.point_room = counts.x;
    b.triangle_room = counts.y;
    tessellate(&b, levels, params.spacing);
}

// The most workgroups in one dimension of a dispatch.
const MAX_GROUPS: u32 = 65535u;

@compute @workgroup_size(1)
fn close_part() {
    let handed_out = atomicLoad(&state.counters.triangles);
    let end = min(min(handed_out, atomicLoad(&state.counters.overflow_at)), params.triangle_room);
    let start = state.counters.part_start;
    let count = select(0u, end - start, end > start);
    let ipt = params.indices_per_triangle;
    // The part's points: what its patches were handed, within the room. A dropped patch's
    // record names no points, so its slots are not evaluated, and no drawn index names them.
    let points_end = min(atomicLoad(&state.counters.points), params.point_room);
    let first_point = state.counters.point_start;
    let points = select(0u, points_end - first_point, points_end > first_point);
    // The domain pass: x (and z past MAX_GROUPS) the part's patches, y slices of their points.
    let groups = (params.part_patches + DOMAIN_WORKGROUP - 1u) / DOMAIN_WORKGROUP;
    let x = min(groups, MAX_GROUPS);
    let z = (groups + MAX_GROUPS - 1u) / MAX_GROUPS;
    let y = (atomicLoad(&state.counters.most_points) + DOMAIN_SLICE - 1u) / DOMAIN_SLICE;
    state.args[params.part] = PartArgs(count * ipt, 1u, start * ipt, 0, 0u, x, select(0u, y, points > 0u), z, first_point, points);
    state.counters.part_start = max(handed_out, start);
    state.counters.point_start = max(points_end, first_point);
}

// Displacement mapping (thesis 6.5) on the compute-built tessellation pattern. wgpu has no
// tessellation stages, so a compute domain pass plays the evaluation shader: it evaluates and
// displaces points into a vertex buffer, and the draw's vertex stage only fetches them
// (`vs_displaced`). Uniform mode: every (patch, pattern point) of a chunk of patches
// (`cs_domain`; src/render/tess/displacement.rs). Adaptive mode: every point the pattern
// pass emitted, which names its patch (`cs_domain_adaptive`; tess_adaptive.wgsl,
// src/render/tess/adaptive.rs).
#include "frame.wgsl"
#include <material>
#include "shading.wgsl"
#include "varyings.wgsl"
#include "tess_common.wgsl"
#include "patch_data.wgsl"
#include "tess_adaptive_common.wgsl"
#include "bump.wgsl"
#include "tess_levels.wgsl"

// Rust twin: `render::tess::displacement::PartUniforms`.
struct PartUniforms {
    // The part's first triangle: the domain pass's patch i is triangle base_triangle + i.
    base_triangle: u32,
    // The part's triangles (the visibility buffer's shading pass shades the part's pixels).
    triangles: u32,
    // 0: displace as the thesis does (interpolated normal, own UV), which cracks at hard edges
    // and UV seams; kept to show the cracks the watertight path closes.
    watertight: u32,
    // 1 for the part whose visibility-buffer shading pass adds the background (the first).
    shades_background: u32,
}

@group(2) @binding(0) var<uniform> part: PartUniforms;
@group(2) @binding(1) var<storage, read> pattern: array<PatternPoint>;
@group(2) @binding(2) var<storage, read> mesh_vertices: array<f32>;
@group(2) @binding(3) var<storage, read> mesh_indices: array<u32>;
// Per vertex; equal for all vertices at one position.
@group(2) @binding(4) var<storage, read> weld: array<WeldRecord>;
// Per triangle.
@group(2) @binding(5) var<storage, read> patches: array<PatchRecord>;
// Adaptive mode's domain pass only: the edges' levels, the emitted points and the patches'
// inner levels.
@group(3) @binding(0) var<storage, read> adaptive_edges: array<AdaptiveEdge>;
@group(3) @binding(1) var<storage, read> emitted_points: array<EmittedPoint>;
@group(3) @binding(2) var<storage, read> adaptive_patches: array<AdaptivePatch>;

// Rust twin: `render::tess::displacement::DomainChunk`.
struct DomainChunk {
    // The chunk's first patch, counted from the part's first.
    first_patch: u32,
    patches: u32,
    // Points in one patch's pattern.
    points: u32,
}

// One evaluated, displaced point in model space, as the domain pass writes it and the draw
// fetches it (`DOMAIN_LAYOUT`). Rust twin: `render::tess::displacement::DisplacedPoint`.
struct DisplacedPoint {
    position: vec3<f32>,
    tess_level: f32,
    normal: vec3<f32>,
    height_mip: f32,
    tangent: vec4<f32>,
    uv: vec2<f32>,
    // The patch (its triangle) and the point's (u, v) in it as pack2x16unorm: what the
    // visibility buffer's pixels interpolate to find their surface point (visibility.wgsl).
    patch_index: u32,
    patch_uv: u32,
}

// Rust twin: `render::tess::adaptive::DomainWindow`.
struct DomainWindow {
    // The emitted points `domain_out` holds: first_point .. first_point + points (one storage
    // binding holds 2 million points, and the emitted list can hold more).
    first_point: u32,
    points: u32,
}

// The domain passes' points; uniform mode's chunk, or adaptive mode's window.
@group(3) @binding(8) var<uniform> chunk: DomainChunk;
@group(3) @binding(9) var<storage, read_write> domain_out: array<DisplacedPoint>;
@group(3) @binding(11) var<uniform> domain_window: DomainWindow;

// What displacement needs at one point: where it is, which way it moves, where the height is
// read and at which detail (log2 of the uv distance one pattern segment spans).
struct DisplaceInput {
    position: vec3<f32>,
    direction: vec3<f32>,
    uv: vec2<f32>,
    log2_uv_step: f32,
    // The level the point was tessellated at (its edge's on an edge), for the level view.
    level: f32,
}

// A patch's corners and edges, read once: the domain pass reads them where every invocation of
// a workgroup reads the same addresses (one patch a workgroup), which a CPU adapter loads once
// for all its lanes instead of lane by lane.
struct PatchInputs {
    position: array<vec3<f32>, 3>,
    // The welded displacement directions.
    direction: array<vec3<f32>, 3>,
    normal: array<vec3<f32>, 3>,
    tangent: array<vec4<f32>, 3>,
    uv: array<vec2<f32>, 3>,
    // The uv and log2 uv length each corner is displaced with (its weld record's).
    corner_uv: array<vec2<f32>, 3>,
    corner_log2_uv: array<f32, 3>,
    edges: array<EdgeRecord, 3>,
}

fn patch_inputs(tri: u32) -> PatchInputs {
    let idx = patch_corners(tri);
    var c: PatchInputs;
    for (var k = 0u; k < 3u; k++) {
        let v = idx[k];
        c.position[k] = vertex_position(v);
        c.direction[k] = displace_direction(v);
        c.normal[k] = vertex_normal(v);
        c.tangent[k] = vertex_tangent(v);
        c.uv[k] = vertex_uv(v);
        c.corner_uv[k] = weld[v].corner_uv;
        c.corner_log2_uv[k] = weld[v].corner_log2_uv;
    }
    c.edges = patches[tri].edges;
    return c;
}

fn mix3(a: array<vec3<f32>, 3>, b: vec3<f32>) -> vec3<f32> {
    return b.x * a[0] + b.y * a[1] + b.z * a[2];
}

fn mix2(a: array<vec2<f32>, 3>, b: vec3<f32>) -> vec2<f32> {
    return b.x * a[0] + b.y * a[1] + b.z * a[2];
}

// Boundary points are evaluated from data both neighbouring patches share, in a canonical
// order, with the same operations: their positions agree to the bit and the mesh stays closed.
fn displace_input(pt: PatternPoint, c: ptr<function, PatchInputs>, b: vec3<f32>) -> DisplaceInput {
    let n = f32(pt.level);
    let log2_n = log2(n);
    if part.watertight == 0u {
        return unwelded_input(c, b, n, log2_n);
    }
    if pt.kind == POINT_CORNER {
        return corner_input(c, pt.index, (*c).corner_log2_uv[pt.index] - log2_n, n);
    }
    if pt.kind == POINT_EDGE {
        return edge_input(c, pt.index, pt.step, pt.level, n, log2_n);
    }
    return interior_input(c, b, n, log2_n);
}

// The thesis' way, without the shared-edge rule: interpolated normal and the patch's own uv,
// with the mip of the patch's `level`. It cracks at hard edges and uv seams.
fn unwelded_input(c: ptr<function, PatchInputs>, b: vec3<f32>, level: f32, log2_height: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = mix3((*c).position, b);
    d.direction = normalize(mix3((*c).normal, b));
    d.uv = mix2((*c).uv, b);
    d.log2_uv_step = (*c).edges[0].log2_uv_length - log2_height;
    d.level = level;
    return d;
}

// An interior point: the patch's own data, with the mip of its finest edge at `level`.
fn interior_input(c: ptr<function, PatchInputs>, b: vec3<f32>, level: f32, log2_height: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = mix3((*c).position, b);
    d.direction = normalize(mix3((*c).direction, b));
    d.uv = mix2((*c).uv, b);
    let edges = &(*c).edges;
    let e = max(max((*edges)[0].log2_uv_length, (*edges)[1].log2_uv_length), (*edges)[2].log2_uv_length);
    d.log2_uv_step = e - log2_height;
    d.level = level;
    return d;
}

// A point on patch edge `e` at `t` (0..1 from corner e to corner e+1, as a fraction
// `step / segments` whose two parts both patches hold), from the canonical edge record.
fn edge_input(c: ptr<function, PatchInputs>, e: u32, step: u32, segments: u32, level: f32, log2_height: f32) -> DisplaceInput {
    var a = e;
    var z = (e + 1u) % 3u;
    let edge = (*c).edges[e];
    var s = step;
    if edge.reversed != 0u {
        let swap = a;
        a = z;
        z = swap;
        s = segments - s;
    }
    let t = f32(s) / f32(segments);
    var d: DisplaceInput;
    let pa = (*c).position[a];
    d.position = pa + ((*c).position[z] - pa) * t;
    let da = (*c).direction[a];
    d.direction = normalize(da + ((*c).direction[z] - da) * t);
    d.uv = edge.start_uv + (edge.end_uv - edge.start_uv) * t;
    d.log2_uv_step = edge.log2_uv_length - log2_height;
    d.level = level;
    return d;
}

fn corner_input(c: ptr<function, PatchInputs>, k: u32, log2_uv_step: f32, level: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = (*c).position[k];
    d.direction = (*c).direction[k];
    d.uv = (*c).corner_uv[k];
    d.log2_uv_step = log2_uv_step;
    d.level = level;
    return d;
}

// The patch's shading frame and uv at barycentrics `b`, model space: the displaced points'
// and, per pixel, the visibility buffer's.
struct PatchFrame {
    normal: vec3<f32>,
    tangent: vec4<f32>,
    uv: vec2<f32>,
}

fn patch_frame(c: ptr<function, PatchInputs>, b: vec3<f32>) -> PatchFrame {
    var f: PatchFrame;
    f.normal = mix3((*c).normal, b);
    let t = &(*c).tangent;
    let tangent = b.x * (*t)[0] + b.y * (*t)[1] + b.z * (*t)[2];
    let sign = select(-1.0, 1.0, (*t)[0].w >= 0.0);
    f.tangent = vec4<f32>(tangent.xyz, sign);
    f.uv = mix2((*c).uv, b);
    return f;
}

// The displaced point of patch `tri`: the height at the point's mip moves it along its
// direction; the shading frame is the patch's own, interpolated.
fn displaced_point(d: DisplaceInput, c: ptr<function, PatchInputs>, b: vec3<f32>, tri: u32) -> DisplacedPoint {
    // The mip whose texels are as far apart as the pattern's points, so that height detail
    // finer than the mesh can follow is filtered out instead of aliasing into the surface.
    let size = height_size();
    let mip = max(d.log2_uv_step + log2(max(size.x, size.y)), 0.0);
    let h = height_exact(d.uv, mip);
    var p: DisplacedPoint;
    p.position = d.position + d.direction * (h * frame.displace_ratio);
    let f = patch_frame(c, b);
    p.normal = f.normal;
    p.tangent = f.tangent;
    p.uv = f.uv;
    p.tess_level = d.level;
    p.height_mip = mip;
    p.patch_index = tri;
    p.patch_uv = pack2x16unorm(b.xy);
    return p;
}

// A displaced point to clip and world space.
fn displaced_vertex(p: DisplacedPoint) -> VertexOut {
    var out = surface_vertex(p.position, p.normal, p.uv, p.tangent);
    out.tess_level = p.tess_level;
    out.height_mip = p.height_mip;
    return out;
}

// A patch's levels this frame: its outer levels in GL's order (`patch_outer_levels`) and its
// inner level.
struct AdaptiveLevels {
    outer: array<f32, 3>,
    inner: f32,
}

// An emitted point's input. Its fixed-point (u, v) says where it lies: a weight of one is a
// corner, a zero weight an edge (outer level i lies where weight i is zero), and the edge's
// fraction is the weight of its end corner, out of FXP_ONE on both patches. Which corner or
// edge is chosen before evaluating, so that each kind is evaluated once: a CPU adapter runs
// every branch for every lane, three corners and three edges included.
fn adaptive_input(uv: vec2<u32>, c: ptr<function, PatchInputs>, b: vec3<f32>, levels: AdaptiveLevels) -> DisplaceInput {
    let inner = levels.inner;
    if part.watertight == 0u {
        return unwelded_input(c, b, inner, log2(height_level(inner)));
    }
    let w = FXP_ONE - uv.x - uv.y;
    var corner = 3u;
    if uv.x == FXP_ONE {
        corner = 0u;
    } else if uv.y == FXP_ONE {
        corner = 1u;
    } else if w == FXP_ONE {
        corner = 2u;
    }
    // Patch edge e runs from corner e to corner e + 1, where weight e + 2 is zero; its outer
    // level is number e + 2.
    var edge = 3u;
    var step = 0u;
    if w == 0u {
        edge = 0u;
        step = uv.y;
    } else if uv.x == 0u {
        edge = 1u;
        step = w;
    } else if uv.y == 0u {
        edge = 2u;
        step = uv.x;
    }
    if corner < 3u {
        let world = (frame.model * vec4<f32>((*c).position[corner], 1.0)).xyz;
        return corner_input(c, corner, corner_log2_step(world, (*c).corner_log2_uv[corner]), inner);
    }
    if edge < 3u {
        let level = levels.outer[(edge + 2u) % 3u];
        return edge_input(c, edge, step, FXP_ONE, level, log2(height_level(level)));
    }
    // Heights as fine as the finest edge's, as the area's inner level can be coarser: a band
    // between an edge and the inner ring then joins points read at the same mip.
    let outer = levels.outer;
    let finest = max(max(outer[0], outer[1]), max(outer[2], inner));
    return interior_input(c, b, inner, log2(height_level(finest)));
}

// Uniform mode's domain pass: invocation (x, y) evaluates points y * DOMAIN_SLICE.. of the
// chunk's patch x. It runs on every core of a CPU adapter, where a draw's vertex stage runs on
// one thread, and reads a patch's corners and edges once for a slice of its points; the
// invocations beside it take the same slice of other patches, so the pattern is read at one
// address by all.
@compute @workgroup_size(64)
fn cs_domain(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= chunk.patches {
        return;
    }
    let tri = part.base_triangle + chunk.first_patch + id.x;
    var c = patch_inputs(tri);
    let first = id.y * DOMAIN_SLICE;
    let end = min(first + DOMAIN_SLICE, chunk.points);
    for (var slot = first; slot < end; slot++) {
        let pt = pattern[slot];
        domain_out[id.x * chunk.points + slot] = displaced_point(displace_input(pt, &c, pt.bary), &c, pt.bary, tri);
    }
}

// Adaptive mode's domain pass: invocation (x, y) evaluates emitted points y * DOMAIN_SLICE.. of
// the part's patch x (z counts past the most groups a dimension has), those that lie in the
// window. A patch's points lie together in the emitted list, so its corners, edges and levels
// are read once for a slice, as in uniform mode: read per point (on a CPU adapter, lane by
// lane) they cost as much as the rest of the pass. The pattern pass's close_part sized the
// (indirect) dispatch.
@compute @workgroup_size(DOMAIN_WORKGROUP)
fn cs_domain_adaptive(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = id.z * groups.x * DOMAIN_WORKGROUP + id.x;
    if k >= part.triangles {
        return;
    }
    let tri = part.base_triangle + k;
    let record = adaptive_patches[tri];
    let first = id.y * DOMAIN_SLICE;
    if first >= record.points {
        return;
    }
    var c = patch_inputs(tri);
    let levels = AdaptiveLevels(patch_outer_levels(tri), record.inner);
    let end = min(first + DOMAIN_SLICE, record.points);
    for (var j = first; j < end; j++) {
        let i = record.first_point + j;
        if i < domain_window.first_point || i - domain_window.first_point >= domain_window.points {
            continue;
        }
        let uv = vec2<u32>(emitted_points[i].u, emitted_points[i].v);
        let u = f32(uv.x) / f32(FXP_ONE);
        let v = f32(uv.y) / f32(FXP_ONE);
        let b = vec3<f32>(u, v, 1.0 - u - v);
        domain_out[i - domain_window.first_point] = displaced_point(adaptive_input(uv, &c, b, levels), &c, b, tri);
    }
}

// What the draw fetches of a displaced point (`DOMAIN_LAYOUT`).
struct DisplacedIn {
    @location(0) position_level: vec4<f32>,
    @location(1) normal_mip: vec4<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
}

// Both modes' draw: the domain pass's points, through the pattern's indices repeated for a
// group of patches (uniform), or the indices the pattern pass emitted (adaptive).
@vertex
fn vs_displaced(v: DisplacedIn) -> VertexOut {
    var p: DisplacedPoint;
    p.position = v.position_level.xyz;
    p.tess_level = v.position_level.w;
    p.normal = v.normal_mip.xyz;
    p.height_mip = v.normal_mip.w;
    p.tangent = v.tangent;
    p.uv = v.uv;
    return displaced_vertex(p);
}

// The thesis' fragment stage: the normal is bump-mapped from the height map (bump.wgsl), then
// lit with the specular map.
@early_depth_test(force) // in-pass feedback
@fragment
fn fs_displace(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    if frame.tess_debug != 0u {
        return facing_output(raw_output(tess_level_colour(in.tess_level)), front);
    }
    let t = material_texels(in.uv, false);
    return facing_output(shade(surface_point(in.world_pos, bump_normal(in), t)), front);
}

#include "visibility.wgsl"


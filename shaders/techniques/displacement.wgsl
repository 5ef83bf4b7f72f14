// Displacement mapping (thesis 6.5) on the compute-built tessellation pattern. wgpu has no
// tessellation stages, so the vertex stage plays the evaluation shader. Uniform mode:
// instance = patch (mesh triangle), vertex = pattern point (src/render/techniques/
// displacement.rs). Adaptive mode: vertex = an emitted point, which names its patch
// (tess_adaptive.wgsl, src/render/adaptive.rs).
#include "frame.wgsl"
#include <material>
#include "shading.wgsl"
#include "varyings.wgsl"
#include "tess_common.wgsl"
#include "patch_data.wgsl"
#include "tess_adaptive_common.wgsl"
#include "bump.wgsl"
#include "tess_levels.wgsl"

// Rust twin: `render::techniques::displacement::PartUniforms`.
struct PartUniforms {
    // The part's first triangle: instance i draws triangle base_triangle + i.
    base_triangle: u32,
    // 0: displace as the thesis does (interpolated normal, own UV), which cracks at hard edges
    // and UV seams; kept to show the cracks the watertight path closes.
    watertight: u32,
}

@group(2) @binding(0) var<uniform> part: PartUniforms;
@group(2) @binding(1) var<storage, read> pattern: array<PatternPoint>;
@group(2) @binding(2) var<storage, read> mesh_vertices: array<f32>;
@group(2) @binding(3) var<storage, read> mesh_indices: array<u32>;
// Per vertex; equal for all vertices at one position.
@group(2) @binding(4) var<storage, read> weld: array<WeldRecord>;
// Per triangle.
@group(2) @binding(5) var<storage, read> patches: array<PatchRecord>;
// Adaptive mode only: the edges' levels, the emitted points and the patches' inner levels.
@group(3) @binding(0) var<storage, read> adaptive_edges: array<AdaptiveEdge>;
@group(3) @binding(1) var<storage, read> emitted_points: array<EmittedPoint>;
@group(3) @binding(2) var<storage, read> adaptive_patches: array<AdaptivePatch>;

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

// Boundary points are evaluated from data both neighbouring patches share, in a canonical
// order, with the same operations: their positions agree to the bit and the mesh stays closed.
fn displace_input(pt: PatternPoint, idx: array<u32, 3>, tri: u32, b: vec3<f32>) -> DisplaceInput {
    let n = f32(pt.level);
    let log2_n = log2(n);
    if part.watertight == 0u {
        return unwelded_input(idx, tri, b, n, log2_n);
    }
    if pt.kind == POINT_CORNER {
        let v = idx[pt.index];
        return corner_input(v, weld[v].corner_log2_uv - log2_n, n);
    }
    if pt.kind == POINT_EDGE {
        return edge_input(idx, tri, pt.index, pt.step, pt.level, n, log2_n);
    }
    return interior_input(idx, tri, b, n, log2_n);
}

// The thesis' way, without the shared-edge rule: interpolated normal and the patch's own uv,
// with the mip of the patch's `level`. It cracks at hard edges and uv seams.
fn unwelded_input(idx: array<u32, 3>, tri: u32, b: vec3<f32>, level: f32, log2_height: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = b.x * vertex_position(idx[0]) + b.y * vertex_position(idx[1]) + b.z * vertex_position(idx[2]);
    d.direction = normalize(b.x * vertex_normal(idx[0]) + b.y * vertex_normal(idx[1]) + b.z * vertex_normal(idx[2]));
    d.uv = b.x * vertex_uv(idx[0]) + b.y * vertex_uv(idx[1]) + b.z * vertex_uv(idx[2]);
    d.log2_uv_step = patches[tri].edges[0].log2_uv_length - log2_height;
    d.level = level;
    return d;
}

// An interior point: the patch's own data, with the mip of its finest edge at `level`.
fn interior_input(idx: array<u32, 3>, tri: u32, b: vec3<f32>, level: f32, log2_height: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = b.x * vertex_position(idx[0]) + b.y * vertex_position(idx[1]) + b.z * vertex_position(idx[2]);
    d.direction = normalize(b.x * displace_direction(idx[0]) + b.y * displace_direction(idx[1]) + b.z * displace_direction(idx[2]));
    d.uv = b.x * vertex_uv(idx[0]) + b.y * vertex_uv(idx[1]) + b.z * vertex_uv(idx[2]);
    let edges = patches[tri].edges;
    let e = max(max(edges[0].log2_uv_length, edges[1].log2_uv_length), edges[2].log2_uv_length);
    d.log2_uv_step = e - log2_height;
    d.level = level;
    return d;
}

// A point on patch edge `e` at `t` (0..1 from corner e to corner e+1, as a fraction
// `step / segments` whose two parts both patches hold), from the canonical edge record.
fn edge_input(idx: array<u32, 3>, tri: u32, e: u32, step: u32, segments: u32, level: f32, log2_height: f32) -> DisplaceInput {
    var a = idx[e];
    var c = idx[(e + 1u) % 3u];
    let edge = patches[tri].edges[e];
    var s = step;
    if edge.reversed != 0u {
        let swap = a;
        a = c;
        c = swap;
        s = segments - s;
    }
    let t = f32(s) / f32(segments);
    var d: DisplaceInput;
    let pa = vertex_position(a);
    d.position = pa + (vertex_position(c) - pa) * t;
    let da = displace_direction(a);
    d.direction = normalize(da + (displace_direction(c) - da) * t);
    d.uv = edge.start_uv + (edge.end_uv - edge.start_uv) * t;
    d.log2_uv_step = edge.log2_uv_length - log2_height;
    d.level = level;
    return d;
}

fn corner_input(v: u32, log2_uv_step: f32, level: f32) -> DisplaceInput {
    var d: DisplaceInput;
    d.position = vertex_position(v);
    d.direction = displace_direction(v);
    d.uv = weld[v].corner_uv;
    d.log2_uv_step = log2_uv_step;
    d.level = level;
    return d;
}

// The displaced vertex: the height at the point's mip moves it along its direction; the
// shading frame is the patch's own, interpolated.
fn displaced_vertex(d: DisplaceInput, idx: array<u32, 3>, b: vec3<f32>) -> VertexOut {
    // The mip whose texels are as far apart as the pattern's points, so that height detail
    // finer than the mesh can follow is filtered out instead of aliasing into the surface.
    let size = height_size();
    let mip = max(d.log2_uv_step + log2(max(size.x, size.y)), 0.0);
    let h = height_exact(d.uv, mip);
    let displaced = d.position + d.direction * (h * frame.displace_ratio);

    let normal = b.x * vertex_normal(idx[0]) + b.y * vertex_normal(idx[1]) + b.z * vertex_normal(idx[2]);
    let tangent = b.x * vertex_tangent(idx[0]) + b.y * vertex_tangent(idx[1]) + b.z * vertex_tangent(idx[2]);
    let uv = b.x * vertex_uv(idx[0]) + b.y * vertex_uv(idx[1]) + b.z * vertex_uv(idx[2]);
    let sign = select(-1.0, 1.0, vertex_tangent(idx[0]).w >= 0.0);
    var out = surface_vertex(displaced, normal, uv, vec4<f32>(tangent.xyz, sign));
    out.tess_level = d.level;
    out.height_mip = mip;
    return out;
}

fn evaluate(slot: u32, instance: u32) -> VertexOut {
    let tri = part.base_triangle + instance;
    let idx = patch_corners(tri);
    let pt = pattern[slot];
    let b = pt.bary;
    let d = displace_input(pt, idx, tri, b);
    return displaced_vertex(d, idx, b);
}

// An emitted point's input. Its fixed-point (u, v) says where it lies: a weight of one is a
// corner, a zero weight an edge (outer level i lies where weight i is zero), and the edge's
// fraction is the weight of its end corner, out of FXP_ONE on both patches.
fn adaptive_input(p: EmittedPoint, idx: array<u32, 3>, b: vec3<f32>) -> DisplaceInput {
    let outer = patch_outer_levels(p.patch_index);
    let inner = adaptive_patches[p.patch_index].inner;
    if part.watertight == 0u {
        return unwelded_input(idx, p.patch_index, b, inner, log2(height_level(inner)));
    }
    let w = FXP_ONE - p.u - p.v;
    var corner = 3u;
    if p.u == FXP_ONE {
        corner = 0u;
    } else if p.v == FXP_ONE {
        corner = 1u;
    } else if w == FXP_ONE {
        corner = 2u;
    }
    if corner < 3u {
        let v = idx[corner];
        let world = (frame.model * vec4<f32>(vertex_position(v), 1.0)).xyz;
        return corner_input(v, corner_log2_step(world, weld[v].corner_log2_uv), inner);
    }
    // Patch edge e runs from corner e to corner e + 1, where weight e + 2 is zero.
    if w == 0u {
        return edge_input(idx, p.patch_index, 0u, p.v, FXP_ONE, outer[2], log2(height_level(outer[2])));
    }
    if p.u == 0u {
        return edge_input(idx, p.patch_index, 1u, w, FXP_ONE, outer[0], log2(height_level(outer[0])));
    }
    if p.v == 0u {
        return edge_input(idx, p.patch_index, 2u, p.u, FXP_ONE, outer[1], log2(height_level(outer[1])));
    }
    return interior_input(idx, p.patch_index, b, inner, log2(height_level(inner)));
}

// Adaptive mode: the vertex is an emitted point, through the index list the compute passes
// wrote; it names its patch.
@vertex
fn vs_displace_adaptive(@builtin(vertex_index) i: u32) -> VertexOut {
    let p = emitted_points[i];
    let idx = patch_corners(p.patch_index);
    let u = f32(p.u) / f32(FXP_ONE);
    let v = f32(p.v) / f32(FXP_ONE);
    let b = vec3<f32>(u, v, 1.0 - u - v);
    return displaced_vertex(adaptive_input(p, idx, b), idx, b);
}

// Instance = patch; vertex = pattern point, through the index buffer the pre-pass wrote
// (pattern triangles, or line-list edges for the wireframe fallback).
@vertex
fn vs_displace(@builtin(vertex_index) slot: u32, @builtin(instance_index) instance: u32) -> VertexOut {
    return evaluate(slot, instance);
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

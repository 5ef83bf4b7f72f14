// Displacement mapping (thesis 6.5) on the compute-built tessellation pattern. wgpu has no
// tessellation stages, so the vertex stage plays the evaluation shader: instance = patch
// (mesh triangle), vertex = pattern point. Rust side: src/render/techniques/displacement.rs.
#include "frame.wgsl"
#include <material>
#include "shading.wgsl"
#include "varyings.wgsl"
#include "tess_common.wgsl"
#include "bump.wgsl"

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
// What every vertex at one position shares. Rust twin: `tess::patches::WeldRecord`.
struct WeldRecord {
    // The displacement direction: the mean of the normals at this position.
    direction: vec3<f32>,
    // log2 of the uv length of the shortest edge at this position.
    corner_log2_uv: f32,
    // The uv the corner is displaced with.
    corner_uv: vec2<f32>,
}

// One edge of a patch as both patches that share it see it. Rust twin:
// `tess::patches::EdgeRecord`.
struct EdgeRecord {
    // uv at the edge's canonical start and end.
    start_uv: vec2<f32>,
    end_uv: vec2<f32>,
    log2_uv_length: f32,
    // 1 where the canonical order runs from corner e+1 to corner e.
    reversed: u32,
}

// A patch's three edges, edge e from corner e to corner e+1. Rust twin:
// `tess::patches::PatchRecord`.
struct PatchRecord {
    edges: array<EdgeRecord, 3>,
}

// The mesh's `Vertex` records, packed floats (`scene::mesh::Vertex`): position, normal, uv,
// tangent at the offsets below.
const VERTEX_FLOATS: u32 = 12u;
const VERTEX_NORMAL: u32 = 3u;
const VERTEX_UV: u32 = 6u;
const VERTEX_TANGENT: u32 = 8u;
@group(2) @binding(2) var<storage, read> mesh_vertices: array<f32>;
@group(2) @binding(3) var<storage, read> mesh_indices: array<u32>;
// Per vertex; equal for all vertices at one position.
@group(2) @binding(4) var<storage, read> weld: array<WeldRecord>;
// Per triangle.
@group(2) @binding(5) var<storage, read> patches: array<PatchRecord>;

fn vertex_position(i: u32) -> vec3<f32> {
    let b = VERTEX_FLOATS * i;
    return vec3<f32>(mesh_vertices[b], mesh_vertices[b + 1u], mesh_vertices[b + 2u]);
}

fn vertex_normal(i: u32) -> vec3<f32> {
    let b = VERTEX_FLOATS * i + VERTEX_NORMAL;
    return vec3<f32>(mesh_vertices[b], mesh_vertices[b + 1u], mesh_vertices[b + 2u]);
}

fn vertex_uv(i: u32) -> vec2<f32> {
    let b = VERTEX_FLOATS * i + VERTEX_UV;
    return vec2<f32>(mesh_vertices[b], mesh_vertices[b + 1u]);
}

fn vertex_tangent(i: u32) -> vec4<f32> {
    let b = VERTEX_FLOATS * i + VERTEX_TANGENT;
    return vec4<f32>(mesh_vertices[b], mesh_vertices[b + 1u], mesh_vertices[b + 2u], mesh_vertices[b + 3u]);
}

fn displace_direction(i: u32) -> vec3<f32> {
    return weld[i].direction;
}

// What displacement needs at one point: where it is, which way it moves, where the height is
// read and at which detail (log2 of the uv distance one pattern segment spans).
struct DisplaceInput {
    position: vec3<f32>,
    direction: vec3<f32>,
    uv: vec2<f32>,
    log2_uv_step: f32,
}

// Boundary points are evaluated from data both neighbouring patches share, in a canonical
// order, with the same operations: their positions agree to the bit and the mesh stays closed.
fn displace_input(pt: PatternPoint, idx: array<u32, 3>, tri: u32, b: vec3<f32>) -> DisplaceInput {
    let n = f32(pt.level);
    let log2_n = log2(n);
    var d: DisplaceInput;
    if part.watertight == 0u {
        d.position = b.x * vertex_position(idx[0]) + b.y * vertex_position(idx[1]) + b.z * vertex_position(idx[2]);
        d.direction = normalize(b.x * vertex_normal(idx[0]) + b.y * vertex_normal(idx[1]) + b.z * vertex_normal(idx[2]));
        d.uv = b.x * vertex_uv(idx[0]) + b.y * vertex_uv(idx[1]) + b.z * vertex_uv(idx[2]);
        d.log2_uv_step = patches[tri].edges[0].log2_uv_length - log2_n;
        return d;
    }
    if pt.kind == POINT_CORNER {
        let v = idx[pt.index];
        d.position = vertex_position(v);
        d.direction = displace_direction(v);
        d.uv = weld[v].corner_uv;
        d.log2_uv_step = weld[v].corner_log2_uv - log2_n;
    } else if pt.kind == POINT_EDGE {
        var a = idx[pt.index];
        var c = idx[(pt.index + 1u) % 3u];
        let edge = patches[tri].edges[pt.index];
        var step = pt.step;
        if edge.reversed != 0u {
            let swap = a;
            a = c;
            c = swap;
            step = pt.level - step;
        }
        let t = f32(step) / n;
        let pa = vertex_position(a);
        d.position = pa + (vertex_position(c) - pa) * t;
        let da = displace_direction(a);
        d.direction = normalize(da + (displace_direction(c) - da) * t);
        d.uv = edge.start_uv + (edge.end_uv - edge.start_uv) * t;
        d.log2_uv_step = edge.log2_uv_length - log2_n;
    } else {
        d.position = b.x * vertex_position(idx[0]) + b.y * vertex_position(idx[1]) + b.z * vertex_position(idx[2]);
        d.direction = normalize(b.x * displace_direction(idx[0]) + b.y * displace_direction(idx[1]) + b.z * displace_direction(idx[2]));
        d.uv = b.x * vertex_uv(idx[0]) + b.y * vertex_uv(idx[1]) + b.z * vertex_uv(idx[2]);
        let edges = patches[tri].edges;
        let e = max(max(edges[0].log2_uv_length, edges[1].log2_uv_length), edges[2].log2_uv_length);
        d.log2_uv_step = e - log2_n;
    }
    return d;
}

fn evaluate(slot: u32, instance: u32) -> VertexOut {
    let tri = part.base_triangle + instance;
    let idx = array<u32, 3>(mesh_indices[3u * tri], mesh_indices[3u * tri + 1u], mesh_indices[3u * tri + 2u]);
    let pt = pattern[slot];
    let b = pt.bary;
    let d = displace_input(pt, idx, tri, b);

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
    return surface_vertex(displaced, normal, uv, vec4<f32>(tangent.xyz, sign));
}

// Instance = patch; vertex = pattern point, through the index buffer the pre-pass wrote
// (pattern triangles, or line-list edges for the wireframe fallback).
@vertex
fn vs_displace(@builtin(vertex_index) slot: u32, @builtin(instance_index) instance: u32) -> VertexOut {
    return evaluate(slot, instance);
}

// The thesis' fragment stage: the normal is bump-mapped from the height map (bump.wgsl), then
// lit with the specular map.
@fragment
fn fs_displace(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = bump_normal(in);
    let t = material_texels(in.uv, false);
    p.albedo = surface_albedo(t);
    p.specular = t.specular;
    return facing_output(shade(p), front);
}

// The mesh as the displaced vertex stage and the adaptive tessellation passes read it: packed
// vertices, the weld records and the patches' canonical edges (src/tess/patches.rs). The
// including shader binds `mesh_vertices`, `mesh_indices`, `weld` and `patches`.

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
    // The edge's index among the mesh's distinct edges (its adaptive level's record).
    id: u32,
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

// The three vertex indices of mesh triangle `tri`.
fn patch_corners(tri: u32) -> array<u32, 3> {
    return array<u32, 3>(mesh_indices[3u * tri], mesh_indices[3u * tri + 1u], mesh_indices[3u * tri + 2u]);
}

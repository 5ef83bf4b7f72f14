// Normal mapping (thesis pipeline 2): the normal map's tangent-space normal, turned into world
// space by the interpolated tangent frame.
#include "mesh_vertex.wgsl"

@fragment
fn fs_normal_map(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let t = material_texels(in.uv, true);
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(tangent_frame(in) * (t.normal * 2.0 - 1.0));
    p.albedo = surface_albedo(t);
    p.specular = t.specular;
    p.roughness = t.roughness;
    return facing_output(shade(p), front);
}

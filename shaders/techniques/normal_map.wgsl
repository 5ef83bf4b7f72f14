// Normal mapping (thesis pipeline 2): the normal map's tangent-space normal, turned into world
// space by the interpolated tangent frame.
#include "mesh_vertex.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_normal_map(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    let t = material_texels(in.uv, true);
    return facing_output(shade(surface_point(in.world_pos, mapped_normal(tangent_frame(in), t), t)), front);
}

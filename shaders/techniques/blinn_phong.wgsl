// Thesis pipeline 1, "Blinn-Phong": no surface detail, the interpolated normal lit by the chosen
// lighting model with the colour and specular maps.
#include "mesh_vertex.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_blinn_phong(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    let t = material_texels(in.uv, false);
    return facing_output(shade(surface_point(in.world_pos, safe_normalize(in.normal), t)), front);
}

// Bump mapping (Blinn 1978): the mesh's own surface, its normal tilted by the height map's
// slopes (bump.wgsl), as displacement shades, without moving a vertex.
#include "mesh_vertex.wgsl"
#include "bump.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_bump(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    let t = material_texels(in.uv, false);
    return facing_output(shade(surface_point(in.world_pos, bump_normal(in), t)), front);
}

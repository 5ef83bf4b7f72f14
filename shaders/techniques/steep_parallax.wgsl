// Steep parallax mapping (McGuire and McGuire 2005): the view ray marched through the height
// field in equal steps (more as the view grazes), the maps read at the first step at or below
// the field, then normal mapping there. The march is parallax_march.wgsl's.
#include "mesh_vertex.wgsl"
#include "parallax_march.wgsl"
#include "parallax_surface.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_steep_parallax(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    return facing_output(shade(parallax_point(in, false).point), front);
}

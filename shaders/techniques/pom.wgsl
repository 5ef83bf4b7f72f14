// Parallax occlusion mapping (Tatarchuk 2006): steep parallax mapping's march, with the hit
// placed between the last step above the field and the first below, where the lines through
// their heights cross, so the steps do not show as layers. The march is parallax_march.wgsl's.
#include "mesh_vertex.wgsl"
#include "parallax_march.wgsl"
#include "parallax_surface.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_pom(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    return facing_output(shade(parallax_point(in, true).point), front);
}

// Parallax occlusion mapping with soft self-shadowing (Tatarchuk 2006): from where the view
// ray meets the height field, a second march towards the light finds how far the field rises
// over that ray, and dims the light's share by it (parallax_march.wgsl), for each light.
#include "mesh_vertex.wgsl"
#include "parallax_march.wgsl"
#include "parallax_surface.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_pom_shadow(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    return facing_output(shade_self_shadowed(parallax_point(in, true)), front);
}

// Parallax mapping (Kaneko 2001) with offset limiting: each pixel reads its maps where the
// view ray meets the height field's level there, approximated by one step: uv + h·k·V.xy, in
// tangent space, without Kaneko's division by V.z (which sends grazing views far away). The
// height scale k is displacement's (the displace ratio over the world length per uv unit,
// times the bump scale), and height 0 is the surface itself, as in displacement; then it is
// normal mapping at the moved uv.
#include "mesh_vertex.wgsl"

@early_depth_test(force) // in-pass feedback
@fragment
fn fs_parallax(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    material_fragment(in.clip, in.height_mip);
    let tbn = tangent_frame(in);
    let v = normalize(frame.camera_pos - in.world_pos);
    // The GPU's v runs against the bitangent (see bump.wgsl).
    let view_uv = vec2<f32>(dot(v, tbn[0]), -dot(v, tbn[1]));
    let c = height_cross(in.uv);
    let h = (c.x + c.y + c.z + c.w) * 0.25;
    let uv = in.uv + view_uv * (h * frame.displace_ratio * frame.bump_factor);
    let t = material_texels(uv, true);
    return facing_output(shade(surface_point(in.world_pos, mapped_normal(tbn, t), t)), front);
}

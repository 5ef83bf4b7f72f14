// The mesh techniques: one vertex stage, one fragment entry point per technique.
#include "frame.wgsl"
#include "material_direct.wgsl"
#include "lighting.wgsl"
#include "varyings.wgsl"

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return surface_vertex(v.position, v.normal, v.uv, v.tangent);
}

@fragment
fn fs_blinn_phong(in: VertexOut) -> @location(0) vec4<f32> {
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(in.normal);
    p.albedo = surface_albedo(in.uv);
    p.specular = surface_specular(in.uv);
    return shade(p);
}

@fragment
fn fs_normal_map(in: VertexOut) -> @location(0) vec4<f32> {
    let texel = normal_sample(in.uv) * 2.0 - 1.0;
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(tangent_frame(in) * texel);
    p.albedo = surface_albedo(in.uv);
    p.specular = surface_specular(in.uv);
    return shade(p);
}

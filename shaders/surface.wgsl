// The mesh techniques: one vertex stage, one fragment entry point per technique.
#include "frame.wgsl"
#include "lighting.wgsl"

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let world = frame.model * vec4<f32>(v.position, 1.0);
    let nm = mat3x3<f32>(frame.normal_matrix[0].xyz, frame.normal_matrix[1].xyz, frame.normal_matrix[2].xyz);
    let m3 = mat3x3<f32>(frame.model[0].xyz, frame.model[1].xyz, frame.model[2].xyz);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = nm * v.normal;
    out.uv = v.uv;
    out.tangent = vec4<f32>(m3 * v.tangent.xyz, v.tangent.w);
    return out;
}

// Interpolation shortens normals; a zero-length one (degenerate input) falls back to +Y
// rather than producing NaN.
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    if len2 < 1e-20 {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return v * inverseSqrt(len2);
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
    let n = safe_normalize(in.normal);
    // Re-orthogonalise the interpolated tangent (Gram-Schmidt), as MikkTSpace expects.
    let t = safe_normalize(in.tangent.xyz - n * dot(n, in.tangent.xyz));
    let b = in.tangent.w * cross(n, t);
    let texel = textureSample(normal_map, material_sampler, in.uv).xyz * 2.0 - 1.0;
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(mat3x3<f32>(t, b, n) * texel);
    p.albedo = surface_albedo(in.uv);
    p.specular = surface_specular(in.uv);
    return shade(p);
}

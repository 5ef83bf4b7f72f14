// The mesh techniques: one vertex stage, one fragment entry point per technique.
#include "frame.wgsl"
#include <material>
#include "shading.wgsl"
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

// The virtual texture's feedback pass draws the undisplaced mesh, also for displacement: the
// pixels ask for nearly the same pages at a fraction of the vertex work.
fn feedback_vertex(v: VertexIn, height_mip: f32) -> FeedbackOut {
    var out: FeedbackOut;
    out.clip = surface_vertex(v.position, v.normal, v.uv, v.tangent).clip;
    out.uv = v.uv;
    out.height_mip = height_mip;
    return out;
}

@vertex
fn vs_feedback(v: VertexIn) -> FeedbackOut {
    return feedback_vertex(v, -1.0);
}

// For displacement: `corner_log2` is the vertex's weld record (src/tess/patches.rs), the log2
// uv length of its shortest edge. Over its tessellation level that is the uv step of the
// pattern, whose mip is the one displace.wgsl reads heights at (for the patch's corners, and
// within one level elsewhere).
@vertex
fn vs_feedback_displaced(v: VertexIn, @location(4) corner_log2: f32) -> FeedbackOut {
    let size = height_size();
    return feedback_vertex(v, max(corner_log2 - frame.feedback_tess_log2 + log2(max(size.x, size.y)), 0.0));
}

@fragment
fn fs_blinn_phong(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let t = material_texels(in.uv, false);
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(in.normal);
    p.albedo = surface_albedo(t);
    p.specular = t.specular;
    return facing_output(shade(p), front);
}

@fragment
fn fs_normal_map(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let t = material_texels(in.uv, true);
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(tangent_frame(in) * (t.normal * 2.0 - 1.0));
    p.albedo = surface_albedo(t);
    p.specular = t.specular;
    return facing_output(shade(p), front);
}

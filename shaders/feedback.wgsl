// The vertex stages of the virtual textures' feedback pass; its fragment stage, `fs_feedback`,
// is the virtual material module's (material_vt.wgsl), so this is composed with that module.
#include "mesh_vertex.wgsl"
#include "tess_levels.wgsl"
#include "parallax_march.wgsl"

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
// pattern, whose mip is the one techniques/displacement.wgsl reads heights at (for the
// patch's corners, and within one level elsewhere).
@vertex
fn vs_feedback_displaced(v: VertexIn, @location(4) corner_log2: f32) -> FeedbackOut {
    let size = height_size();
    return feedback_vertex(v, max(corner_log2 - frame.feedback_tess_log2 + log2(max(size.x, size.y)), 0.0));
}

// The techniques that march the view ray: its direction in the tangent frame, for
// `fs_feedback_ray` (material_vt.wgsl) to march as the technique does.
@vertex
fn vs_feedback_ray(v: VertexIn) -> FeedbackRayOut {
    let s = surface_vertex(v.position, v.normal, v.uv, v.tangent);
    var out: FeedbackRayOut;
    out.clip = s.clip;
    out.uv = v.uv;
    out.view = to_tangent_space(tangent_frame(s), frame.camera_pos - s.world_pos);
    return out;
}

// Adaptive displacement: the same from the level the vertex's shortest edge gets from the
// screen, as the displaced vertex stage reads its corners (tess_levels.wgsl). A stage of its
// own, so that uniform frames run none of it.
@vertex
fn vs_feedback_adaptive(v: VertexIn, @location(4) corner_log2: f32) -> FeedbackOut {
    let size = height_size();
    let step = corner_log2_step((frame.model * vec4<f32>(v.position, 1.0)).xyz, corner_log2);
    return feedback_vertex(v, max(step + log2(max(size.x, size.y)), 0.0));
}

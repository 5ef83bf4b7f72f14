// Per-frame resources shared by every surface technique. The Rust mirror is `FrameUniforms` in
// src/render/uniforms.rs: keep them in step. Materials (group 1) come from material_direct.wgsl
// or material_vt.wgsl, which give the same functions.

struct FrameUniforms {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
    // Inverse transpose of the model matrix's upper 3×3, padded to a mat4 for alignment.
    normal_matrix: mat4x4<f32>,
    camera_pos: vec4<f32>,
    // xyz: unit vector towards the light.
    light_dir: vec4<f32>,
    // rgb: light colour; a: ambient intensity.
    light_color: vec4<f32>,
    // x: specular power, y: displace ratio, z: bump factor, w: lod offset of this pass (the
    // virtual texture's feedback pass renders smaller, so its derivatives are larger).
    params: vec4<f32>,
    // x: colour texture on, y: show normals, z: the target stores sRGB (so raw values such as
    // normals are pre-linearised to come out unchanged), w: virtual texture debug view (0 off,
    // 1 mip level, 2 page).
    flags: vec4<u32>,
    // The feedback pass only. x: log2 of the tessellation level whose vertex-stage height
    // lookups it requests pages for; y: 1 when it does (the displaced technique), else 0.
    feedback: vec4<f32>,
    // 1: back faces are drawn in the flag colour instead of shaded (crack tests).
    flag_back_faces: u32,
}

@group(0) @binding(0) var<uniform> frame: FrameUniforms;

// What the material modules' `material_texels` returns: the fragment-stage maps at one uv,
// looked up together so that the virtual texture finds its pages once for all of them.
struct MaterialTexels {
    // Linear colour (or a debug view's colour).
    color: vec3<f32>,
    // The stored normal-map texel (0..1 per channel); zero unless asked for.
    normal: vec3<f32>,
    // Specular albedo times the specular map.
    specular: vec3<f32>,
}
@group(0) @binding(1) var material_sampler: sampler;


fn color_texture_on() -> bool {
    return frame.flags.x != 0u;
}

fn show_normals_on() -> bool {
    return frame.flags.y != 0u;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// A fragment stage's output, or the flag colour (BACK_FACE_FLAG in src/settings.rs) on a back
// face when the crack tests ask for it.
fn facing_output(color: vec4<f32>, front: bool) -> vec4<f32> {
    if frame.flag_back_faces != 0u && !front {
        return vec4<f32>(0.0, 1.0, 0.0, 1.0);
    }
    return color;
}

// A raw value (such as a normal mapped to 0..1) that must reach the image unchanged.
fn raw_output(v: vec3<f32>) -> vec4<f32> {
    if frame.flags.z != 0u {
        return vec4<f32>(srgb_to_linear(v), 1.0);
    }
    return vec4<f32>(v, 1.0);
}

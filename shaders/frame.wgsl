// Per-frame resources shared by every surface technique. The Rust twin is `FrameUniforms` in
// src/render/base/uniforms.rs (the tests check that the two agree). Materials (group 1) come from
// material_direct.wgsl or material_vt.wgsl (the `<material>` slot), which give the same
// functions.

// One light (`LightUniform` in src/render/base/uniforms.rs).
struct LightUniform {
    // A directional light's unit vector towards it (kind LIGHT_DIRECTIONAL), or a point
    // light's world position (kind LIGHT_POINT).
    vector: vec3<f32>,
    kind: u32,
    color: vec3<f32>,
    // Directional: the irradiance scale. Point: the irradiance at one world unit.
    intensity: f32,
}

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const MAX_LIGHTS: u32 = 4u;

struct FrameUniforms {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
    // Inverse transpose of the model matrix's upper 3×3, as a mat4 for alignment.
    normal_matrix: mat4x4<f32>,
    // The first `light_count` are lit with.
    lights: array<LightUniform, MAX_LIGHTS>,
    camera_pos: vec3<f32>,
    specular_power: f32,
    ambient: f32,
    light_count: u32,
    displace_ratio: f32,
    // Bump scale over the mesh's world length per uv unit.
    bump_factor: f32,
    // Mip offset of this pass: the feedback pass renders smaller, so its derivatives are
    // larger by this many levels.
    lod_offset: f32,
    // Mip bias of every material lookup.
    lod_bias: f32,
    color_texture: u32,
    show_normals: u32,
    // 1 when the target stores sRGB, so raw values such as normals are pre-linearised to
    // come out unchanged.
    target_srgb: u32,
    // The virtual texture's debug view: 0 off, 1 mip level, 2 page.
    vt_debug: u32,
    // 1: back faces are drawn in the flag colour instead of shaded (crack tests).
    flag_back_faces: u32,
    // The feedback pass only: log2 of the tessellation level whose vertex-stage height
    // lookups it requests pages for, where `feedback_vertex_heights` is 1 (displacement).
    feedback_tess_log2: f32,
    feedback_vertex_heights: u32,
    // The lighting models' parameters (`settings::Reflectance`): Cook-Torrance's m and glTF's
    // roughness; Schlick's f0 (Cook-Torrance); the diffuse share K (Cook-Torrance); glTF's
    // metallic.
    roughness: f32,
    fresnel_f0: f32,
    diffuse_share: f32,
    metallic: f32,
    // Adaptive tessellation (`tess_adaptive` 1): an edge's level is its world length times
    // `tess_per_length` over its distance from the eye, clamped to 1..tess_max.
    tess_per_length: f32,
    tess_max: f32,
    // The mesh's mean world length per uv unit (corner levels from uv lengths).
    world_per_uv: f32,
    tess_adaptive: u32,
    // 1: displacement shows its tessellation levels (tess_level_colour) instead of shading.
    tess_debug: u32,
    // Adaptive mode's flatness threshold, in the units `level_for` returns (0: off).
    tess_flat_level: f32,
    // The main pass's page requests (material_vt.wgsl): one pixel of each square tile of
    // `feedback_tile` pixels a side writes a request each frame (0: the main pass writes none),
    // the tile's slot in a row of `feedback_tiles_x`; which pixel turns with `feedback_frame`.
    feedback_tile: u32,
    feedback_tiles_x: u32,
    feedback_frame: u32,
    // The inverse of view_proj: the visibility buffer's shading pass finds its points' world
    // positions from their depths.
    inverse_view_proj: mat4x4<f32>,
    // The clear colour (linear RGBA), which the visibility buffer's shading pass gives its
    // empty samples.
    background: vec4<f32>,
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
    // The roughness map's factor (the specular map's alpha; 1 where there is none): the
    // physically based models' roughness is the panel's times this.
    roughness: f32,
}
@group(0) @binding(1) var material_sampler: sampler;
// Trilinear without anisotropy, for lookups that filter anisotropically by probes of their
// own (`probed` in material_direct.wgsl).
@group(0) @binding(2) var probe_sampler: sampler;


fn color_texture_on() -> bool {
    return frame.color_texture != 0u;
}

fn show_normals_on() -> bool {
    return frame.show_normals != 0u;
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
    if frame.target_srgb != 0u {
        return vec4<f32>(srgb_to_linear(v), 1.0);
    }
    return vec4<f32>(v, 1.0);
}

// Shading shared by every surface technique: the point a technique hands over, the albedo
// switch, the debug views. The lighting model itself fills the `<lighting>` slot: one file
// under lighting/, chosen by the composer (src/render/lighting.rs lists them), offering
// `lighting_model` (the interface in src/render/gpu_interface.rs).
#include <lighting>

struct SurfacePoint {
    world_pos: vec3<f32>,
    // Unit shading normal, world space.
    normal: vec3<f32>,
    albedo: vec3<f32>,
    specular: vec3<f32>,
}

// The albedo a technique shades with: the colour map, or white with the texture switched off.
fn surface_albedo(t: MaterialTexels) -> vec3<f32> {
    return select(vec3<f32>(1.0), t.color, color_texture_on());
}

// Shades a point, or shows its normal when that switch is on.
fn shade(p: SurfacePoint) -> vec4<f32> {
    if show_normals_on() {
        return raw_output(p.normal * 0.5 + 0.5);
    }
    // A debug view's colours are shown as they are, unlit.
    if frame.vt_debug != 0u {
        return raw_output(p.albedo);
    }
    return vec4<f32>(lighting_model(p), 1.0);
}

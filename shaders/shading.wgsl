// Shading shared by every surface technique: the point a technique hands over, the albedo
// switch, the debug views, the ambient term and the sum over the frame's lights. The lighting
// model itself fills the `<lighting>` slot: one file under lighting/, chosen by the composer
// (src/render/pipelines/lighting.rs lists them), offering `lighting_model`, one light's share (the
// interface in src/render/pipelines/gpu_interface.rs).
#include "light_vectors.wgsl"
#include <lighting>

struct SurfacePoint {
    world_pos: vec3<f32>,
    // Unit shading normal, world space.
    normal: vec3<f32>,
    albedo: vec3<f32>,
    specular: vec3<f32>,
    // The roughness map's factor (`MaterialTexels::roughness`).
    roughness: f32,
}

// The albedo a technique shades with: the colour map, or white with the texture switched off.
fn surface_albedo(t: MaterialTexels) -> vec3<f32> {
    return select(vec3<f32>(1.0), t.color, color_texture_on());
}

// The point a technique hands to `shade`: where it is, its unit shading normal, and the maps
// read there.
fn surface_point(world_pos: vec3<f32>, normal: vec3<f32>, t: MaterialTexels) -> SurfacePoint {
    return SurfacePoint(world_pos, normal, surface_albedo(t), t.specular, t.roughness);
}

// Whether a debug view (the normal, or the virtual texture's colours) replaces shading.
fn debug_view_on() -> bool {
    return show_normals_on() || frame.vt_debug != 0u;
}

// What a debug view shows, unlit.
fn debug_output(p: SurfacePoint) -> vec4<f32> {
    if show_normals_on() {
        return raw_output(p.normal * 0.5 + 0.5);
    }
    return raw_output(p.albedo);
}

// Ambient × albedo (thesis 6.5), which every lighting model starts from.
fn ambient_term(p: SurfacePoint) -> vec3<f32> {
    return frame.ambient * p.albedo;
}

// The share of the frame's light `i` at `p`: the lighting model's response to it, times its
// colour, intensity and falloff.
fn light_term(p: SurfacePoint, i: u32) -> vec3<f32> {
    let light = frame.lights[i];
    let lv = light_vectors(p, light_towards(light, p.world_pos));
    return light_irradiance(light, p.world_pos) * lighting_model(p, lv);
}

// Shades a point under every light of the frame, or shows a debug view.
fn shade(p: SurfacePoint) -> vec4<f32> {
    if debug_view_on() {
        return debug_output(p);
    }
    var c = ambient_term(p);
    for (var i = 0u; i < min(frame.light_count, MAX_LIGHTS); i++) {
        c += light_term(p, i);
    }
    return vec4<f32>(c, 1.0);
}

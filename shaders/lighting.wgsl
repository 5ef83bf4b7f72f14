// Blinn-Phong as thesis 6.5 writes it: ambient = ambient intensity × albedo, diffuse =
// max(N·L, 0) × albedo, specular = max(N·H, 0)^power × specular albedo × specular map.

struct SurfacePoint {
    world_pos: vec3<f32>,
    // Unit shading normal, world space.
    normal: vec3<f32>,
    albedo: vec3<f32>,
    specular: vec3<f32>,
}

fn blinn_phong(p: SurfacePoint) -> vec3<f32> {
    let l = normalize(frame.light_dir);
    let v = normalize(frame.camera_pos - p.world_pos);
    let h = normalize(l + v);
    let n_dot_l = max(dot(p.normal, l), 0.0);
    let ambient = frame.ambient * p.albedo;
    let diffuse = n_dot_l * p.albedo;
    // No highlight on faces turned from the light, where N·H can still be positive.
    let spec = select(0.0, pow(max(dot(p.normal, h), 0.0), frame.specular_power), n_dot_l > 0.0);
    return ambient + frame.light_color * (diffuse + spec * p.specular);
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
    return vec4<f32>(blinn_phong(p), 1.0);
}

// Blinn-Phong as thesis 6.5 writes it, per light: diffuse = max(N·L, 0) × albedo, specular =
// max(N·H, 0)^power × specular albedo × specular map (shading.wgsl adds ambient × albedo).

fn lighting_model(p: SurfacePoint, lv: LightVectors) -> vec3<f32> {
    let n_dot_l = max(lv.n_dot_l, 0.0);
    // No highlight on faces turned from the light, where N·H can still be positive.
    let spec = select(0.0, pow(max(dot(p.normal, lv.h), 0.0), frame.specular_power), n_dot_l > 0.0);
    return n_dot_l * p.albedo + spec * p.specular;
}

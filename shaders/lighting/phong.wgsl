// Phong (thesis ch. 3), per light: the highlight from the mirror direction, max(R·V, 0)^power
// with R = reflect(−L, N), scaled by the specular map; otherwise as Blinn-Phong.

fn lighting_model(p: SurfacePoint, lv: LightVectors) -> vec3<f32> {
    let r = reflect(-lv.l, p.normal);
    let n_dot_l = max(lv.n_dot_l, 0.0);
    // No highlight on faces turned from the light.
    let spec = select(0.0, pow(max(dot(r, lv.v), 0.0), frame.specular_power), n_dot_l > 0.0);
    return n_dot_l * p.albedo + spec * p.specular;
}

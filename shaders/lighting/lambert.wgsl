// Lambert (thesis ch. 3), per light: albedo × max(N·L, 0). No highlight, so the specular map
// is not read.

fn lighting_model(p: SurfacePoint, lv: LightVectors) -> vec3<f32> {
    return max(lv.n_dot_l, 0.0) * p.albedo;
}

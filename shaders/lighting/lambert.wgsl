// Lambert (thesis ch. 3): ambient plus diffuse, I = ambient × albedo + light × albedo ×
// max(N·L, 0). No highlight, so the specular map is not read.

fn lighting_model(p: SurfacePoint) -> vec3<f32> {
    let n_dot_l = max(dot(p.normal, normalize(frame.light_dir)), 0.0);
    return frame.ambient * p.albedo + frame.light_color * (n_dot_l * p.albedo);
}

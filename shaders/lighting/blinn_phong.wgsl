// Blinn-Phong as thesis 6.5 writes it: ambient = ambient intensity × albedo, diffuse =
// max(N·L, 0) × albedo, specular = max(N·H, 0)^power × specular albedo × specular map.

fn lighting_model(p: SurfacePoint) -> vec3<f32> {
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

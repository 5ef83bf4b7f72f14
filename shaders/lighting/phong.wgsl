// Phong (thesis ch. 3): the highlight from the mirror direction, max(R·V, 0)^power with
// R = reflect(−L, N), scaled by the specular map; otherwise as Blinn-Phong.

fn lighting_model(p: SurfacePoint) -> vec3<f32> {
    let l = normalize(frame.light_dir);
    let v = normalize(frame.camera_pos - p.world_pos);
    let r = reflect(-l, p.normal);
    let n_dot_l = max(dot(p.normal, l), 0.0);
    let diffuse = n_dot_l * p.albedo;
    // No highlight on faces turned from the light.
    let spec = select(0.0, pow(max(dot(r, v), 0.0), frame.specular_power), n_dot_l > 0.0);
    return frame.ambient * p.albedo + frame.light_color * (diffuse + spec * p.specular);
}

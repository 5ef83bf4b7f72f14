// The glTF 2.0 metallic-roughness BRDF (the specification's appendix B): GGX distribution
// with α = roughness², the height-correlated Smith visibility, Schlick's Fresnel with f0 =
// mix(0.04, albedo, metallic), and a Lambertian diffuse of (1 − F)(1 − metallic) albedo / π.
// Light is irradiance scaled by π, so a white Lambertian surface is as bright as under
// Lambert. roughness is `frame.roughness` times the roughness map (`p.roughness`), metallic
// `frame.metallic`; the specular map scales the specular lobe.

fn lighting_model(p: SurfacePoint, lv: LightVectors) -> vec3<f32> {
    if lv.n_dot_l <= 0.0 || lv.n_dot_v <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_h = max(dot(p.normal, lv.h), 0.0);
    let v_dot_h = max(dot(lv.v, lv.h), 0.0);
    let roughness = max(frame.roughness * p.roughness, MIN_ROUGHNESS);
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let denom = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    let d = a2 / (LIGHT_PI * denom * denom);
    let vis = 0.5 / (lv.n_dot_l * sqrt(lv.n_dot_v * lv.n_dot_v * (1.0 - a2) + a2) + lv.n_dot_v * sqrt(lv.n_dot_l * lv.n_dot_l * (1.0 - a2) + a2));
    let f0 = mix(vec3<f32>(0.04), p.albedo, frame.metallic);
    let f = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - v_dot_h, 5.0);
    let diffuse = (vec3<f32>(1.0) - f) * (1.0 - frame.metallic) * p.albedo / LIGHT_PI;
    let specular = f * (d * vis) * p.specular;
    return LIGHT_PI * lv.n_dot_l * (diffuse + specular);
}

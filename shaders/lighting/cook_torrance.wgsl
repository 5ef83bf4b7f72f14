// Cook-Torrance exactly as the thesis writes it (ch. 3), per light: r = (N·L)(K·albedo +
// (1 − K)·r_s), r_s = F·D·G / (π (N·L)(N·V)), with Schlick's Fresnel F = f0 + (1 − f0)(1 −
// V·H)^5, Beckmann's D = exp(((N·H)² − 1) / (m²(N·H)²)) / (π m² (N·H)⁴) and the geometric
// attenuation G = min(1, 2(N·H)(N·V)/(V·H), 2(N·H)(N·L)/(L·H)) (L·H = V·H for the half
// vector). m is `frame.roughness` times the roughness map (`p.roughness`), f0
// `frame.fresnel_f0`, K `frame.diffuse_share`; the specular map scales r_s.

fn lighting_model(p: SurfacePoint, lv: LightVectors) -> vec3<f32> {
    if lv.n_dot_l <= 0.0 || lv.n_dot_v <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_h = max(dot(p.normal, lv.h), 1e-4);
    let v_dot_h = max(dot(lv.v, lv.h), 1e-4);
    let m = max(frame.roughness * p.roughness, MIN_ROUGHNESS);
    let m2 = m * m;
    let nh2 = n_dot_h * n_dot_h;
    let d = exp((nh2 - 1.0) / (m2 * nh2)) / (LIGHT_PI * m2 * nh2 * nh2);
    let f = frame.fresnel_f0 + (1.0 - frame.fresnel_f0) * pow(1.0 - v_dot_h, 5.0);
    let g = min(1.0, min(2.0 * n_dot_h * lv.n_dot_v / v_dot_h, 2.0 * n_dot_h * lv.n_dot_l / v_dot_h));
    let r_s = f * d * g / (LIGHT_PI * lv.n_dot_l * lv.n_dot_v);
    let k = frame.diffuse_share;
    return lv.n_dot_l * (k * p.albedo + (1.0 - k) * r_s * p.specular);
}

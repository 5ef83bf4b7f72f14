// What every lighting model starts from: where a light's rays come from and how much of it
// arrives (`LightUniform` in frame.wgsl), and the unit vectors towards the light (L),
// towards the eye (V) and half-way (H), with the cosines the formulas take.

const LIGHT_PI: f32 = 3.14159265358979;
// The smallest roughness (`settings::MIN_ROUGHNESS`): Beckmann's and GGX's peaks grow without
// bound as it falls.
const MIN_ROUGHNESS: f32 = 0.02;
// A point light closer than this is as bright as at this distance (no infinity on contact).
const LIGHT_NEAREST: f32 = 1e-2;

struct LightVectors {
    l: vec3<f32>,
    v: vec3<f32>,
    h: vec3<f32>,
    n_dot_l: f32,
    n_dot_v: f32,
}

// The unit vector from `at` towards the light.
fn light_towards(light: LightUniform, at: vec3<f32>) -> vec3<f32> {
    if light.kind == LIGHT_POINT {
        let d = light.vector - at;
        return d / max(length(d), LIGHT_NEAREST);
    }
    return light.vector;
}

// The light's irradiance at `at` on a surface facing it: colour × intensity, over the squared
// distance for a point light.
fn light_irradiance(light: LightUniform, at: vec3<f32>) -> vec3<f32> {
    var falloff = 1.0;
    if light.kind == LIGHT_POINT {
        let d = max(distance(light.vector, at), LIGHT_NEAREST);
        falloff = 1.0 / (d * d);
    }
    return light.color * (light.intensity * falloff);
}

// L, V, H and the cosines at `p` for the unit direction `l` towards a light.
fn light_vectors(p: SurfacePoint, l: vec3<f32>) -> LightVectors {
    var o: LightVectors;
    o.l = l;
    o.v = normalize(frame.camera_pos - p.world_pos);
    o.h = normalize(o.l + o.v);
    o.n_dot_l = dot(p.normal, o.l);
    o.n_dot_v = dot(p.normal, o.v);
    return o;
}

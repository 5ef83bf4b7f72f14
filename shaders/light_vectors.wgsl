// What every lighting model starts from: the unit vectors towards the light (L), towards the
// eye (V) and half-way (H), and the cosines the formulas take.

const LIGHT_PI: f32 = 3.14159265358979;

struct LightVectors {
    l: vec3<f32>,
    v: vec3<f32>,
    h: vec3<f32>,
    n_dot_l: f32,
    n_dot_v: f32,
}

fn light_vectors(p: SurfacePoint) -> LightVectors {
    var o: LightVectors;
    o.l = normalize(frame.light_dir);
    o.v = normalize(frame.camera_pos - p.world_pos);
    o.h = normalize(o.l + o.v);
    o.n_dot_l = dot(p.normal, o.l);
    o.n_dot_v = dot(p.normal, o.v);
    return o;
}

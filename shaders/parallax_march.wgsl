// The view ray through a pixel, marched through the height field: what steep parallax mapping,
// parallax occlusion mapping and its self-shadowing (techniques/steep_parallax.wgsl, pom.wgsl,
// pom_shadow.wgsl) and their feedback pass (feedback.wgsl) share.
//
// The field is displacement's: a point of height h (0..1) lies h × `parallax_depth()` uv units
// from the surface along its normal, above it for a positive displace ratio and below it for a
// negative one. Elevations here are in those uv units, signed. A ray seen through the surface
// at uv0 with tangent-space direction `view` (towards the eye, +x along u, +y along the image's
// v, +z out of the surface) is at uv0 + view.xy / view.z × elevation. It is marched from the
// field's top elevation to its bottom in equal steps; the first step at or below the field is
// the hit. Every loop runs a fixed count with the found point held by `select`, so control flow
// stays uniform and the material's derivatives stay defined after it.

// The most steps a ray takes; grazing views take all of them.
const PARALLAX_MAX_STEPS: u32 = 32u;
// Steps of a ray seen head-on (Tatarchuk's count rises from this to the most as views graze).
const PARALLAX_MIN_STEPS: f32 = 8.0;
// The flattest view the march follows: below it the ray's reach is held (offset limiting), so
// grazing views do not send it across the texture.
const PARALLAX_MIN_VIEW_Z: f32 = 0.25;

// World units of height per unit of the height map, over the world length of one uv unit,
// times the bump scale: the uv units one unit of height stands for (as parallax.wgsl).
fn parallax_depth() -> f32 {
    return frame.displace_ratio * frame.bump_factor;
}

// The mip the march reads heights at: the pixel's own footprint, from the surface's uv (the
// material adds the LOD biases).
fn parallax_mip(uv: vec2<f32>) -> f32 {
    let size = height_size();
    let footprint = max(length(dpdx(uv) * size), length(dpdy(uv) * size));
    return max(log2(max(footprint, 1e-6)), 0.0);
}

// A world-space direction in the march's tangent frame (`tbn` as `tangent_frame` gives it):
// +x along u, +y along the image's v (the GPU's v runs against the bitangent, see bump.wgsl),
// +z out.
fn to_tangent_space(tbn: mat3x3<f32>, d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(d, tbn[0]), -dot(d, tbn[1]), dot(d, tbn[2]));
}

// The ray's uv step per unit of elevation.
fn parallax_slope(view: vec3<f32>) -> vec2<f32> {
    return view.xy / max(view.z, PARALLAX_MIN_VIEW_Z);
}

struct ParallaxHit {
    uv: vec2<f32>,
    // The hit's elevation (uv units, signed as `parallax_depth()`).
    elevation: f32,
}

// Where the ray through `uv` meets the field. `steps`: how many of the march's steps count
// (at most PARALLAX_MAX_STEPS); `refine`: place the hit between the last step above the field
// and the first at or below it, where the straight lines through their heights cross
// (parallax occlusion mapping), instead of at the first step below (steep parallax mapping).
fn parallax_march(uv: vec2<f32>, view: vec3<f32>, mip: f32, steps: f32, refine: bool) -> ParallaxHit {
    let depth = parallax_depth();
    let top = max(depth, 0.0);
    let bottom = min(depth, 0.0);
    let slope = parallax_slope(view);
    let n = clamp(steps, 1.0, f32(PARALLAX_MAX_STEPS));
    var found = false;
    var hit = ParallaxHit(uv, bottom);
    var previous_z = top;
    var previous_gap = -1.0;
    for (var i = 0u; i <= PARALLAX_MAX_STEPS; i++) {
        let s = min(f32(i) / n, 1.0);
        let z = mix(top, bottom, s);
        let at = uv + slope * z;
        // Above the field while the field's elevation there is below the ray's.
        let gap = height_exact(at, mip) * depth - z;
        let lands = !found && gap >= 0.0;
        let w = select(0.0, previous_gap / (previous_gap - gap), refine && i > 0u && previous_gap < 0.0);
        let z_hit = mix(z, previous_z + (z - previous_z) * w, f32(refine));
        hit = ParallaxHit(select(hit.uv, uv + slope * z_hit, lands), select(hit.elevation, z_hit, lands));
        found = found || lands;
        previous_z = z;
        previous_gap = gap;
    }
    return hit;
}

// Steps for a view: Tatarchuk's count, rising as the view grazes.
fn parallax_steps(view: vec3<f32>) -> f32 {
    return mix(f32(PARALLAX_MAX_STEPS), PARALLAX_MIN_STEPS, clamp(view.z, 0.0, 1.0));
}

// How much of the light reaches the hit: the ray towards the light (tangent space) marched
// from the hit up to the field's top; each step under the field darkens by how far under it
// is, the more the nearer the hit (Tatarchuk's soft shadows). 1: lit, 0: in shadow.
fn parallax_light_visibility(hit: ParallaxHit, light: vec3<f32>, mip: f32) -> f32 {
    if light.z <= 0.0 {
        return 0.0;
    }
    let depth = parallax_depth();
    if depth == 0.0 {
        return 1.0;
    }
    let top = max(depth, 0.0);
    let slope = parallax_slope(light);
    var shadow = 0.0;
    let n = f32(PARALLAX_SHADOW_STEPS);
    for (var i = 1u; i <= PARALLAX_SHADOW_STEPS; i++) {
        let s = f32(i) / n;
        let z = mix(hit.elevation, top, s);
        let under = height_exact(hit.uv + slope * (z - hit.elevation), mip) * depth - z;
        // In units of the field's whole height, nearer steps weigh more.
        shadow = max(shadow, under / abs(depth) * (1.0 - s) * PARALLAX_SHADOW_SOFTNESS);
    }
    return 1.0 - clamp(shadow, 0.0, 1.0);
}

const PARALLAX_SHADOW_STEPS: u32 = 16u;
// How fast a point darkens as the field rises over its light ray: 8 darkens it fully under a
// rise of an eighth of the field's height close by.
const PARALLAX_SHADOW_SOFTNESS: f32 = 8.0;

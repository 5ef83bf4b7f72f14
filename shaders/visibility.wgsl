// Displacement's visibility buffer: the displaced draw writes, per sample, only which surface
// point it sees (its patch, the point's (u, v) in the patch, the depth; the height mip and
// the level ride along for the page requests and the level view), and a full-screen pass
// shades each distinct surface point among a pixel's samples once. The forward path shades
// every triangle's pixels, and a rasteriser shades whole blocks per triangle (llvmpipe 4×4, a GPU
// 2×2), which at a pixel a segment is many times per covered pixel. Included by
// techniques/displacement.wgsl, whose patch data and evaluation it shares; Rust side:
// src/render/tess/visibility.rs.

// What the visibility draw's vertex stage fetches of a displaced point (`VISIBLE_LAYOUT`).
struct VisibleIn {
    @location(0) position_level: vec4<f32>,
    @location(1) normal_mip: vec4<f32>,
    @location(4) surface: vec2<u32>,
}

struct VisibleOut {
    @builtin(position) clip: vec4<f32>,
    // The patch index in two 12-bit halves, interpolated and rounded: lavapipe draws flat
    // varyings through its slow per-primitive path, at many times the cost of the draw.
    @location(0) patch_index: vec2<f32>,
    @location(1) patch_uv: vec2<f32>,
    @location(2) height_mip: f32,
    @location(3) tess_level: f32,
}

// A sample's patch word: 0 where no surface was drawn, else its triangle + 1, with this bit
// set where a back face was drawn.
const VISIBLE_BACK: u32 = 0x80000000u;
// Patches the interpolated index can name (`visibility::MAX_PATCHES`).
const VISIBLE_MAX_PATCHES: u32 = 0x1000000u;
// Samples a pixel may have (`visibility::MAX_SAMPLES`).
const VISIBLE_MAX_SAMPLES: u32 = 8u;

// The displaced draw's vertex stage for the visibility buffer: the same clip position as
// `vs_displaced`, so the same samples are covered at the same depths.
@vertex
fn vs_visible(v: VisibleIn) -> VisibleOut {
    var out: VisibleOut;
    let world = frame.model * vec4<f32>(v.position_level.xyz, 1.0);
    out.clip = frame.view_proj * world;
    out.patch_index = vec2<f32>(f32(v.surface.x >> 12u), f32(v.surface.x & 0xfffu));
    out.patch_uv = unpack2x16unorm(v.surface.y);
    out.height_mip = v.normal_mip.w;
    out.tess_level = v.position_level.w;
    return out;
}

// What a visibility sample stores (`visibility::SURFACE_FORMAT`, `DETAIL_FORMAT`).
struct VisibleTargets {
    // The patch word in two halves, then (u, v) as 16-bit fractions.
    @location(0) surface: vec4<u32>,
    // The height mip and the tessellation level.
    @location(1) detail: vec2<f32>,
}

@fragment
fn fs_visible(in: VisibleOut, @builtin(front_facing) front: bool) -> VisibleTargets {
    let index = vec2<u32>(round(in.patch_index));
    let word = ((index.x << 12u) + index.y + 1u) | select(VISIBLE_BACK, 0u, front);
    let uv = vec2<u32>(round(saturate(in.patch_uv) * 65535.0));
    var out: VisibleTargets;
    out.surface = vec4<u32>(word & 0xffffu, word >> 16u, uv.x, uv.y);
    out.detail = vec2<f32>(in.height_mip, in.tess_level);
    return out;
}

@group(3) @binding(12) var visible_surface: texture_multisampled_2d<u32>;
@group(3) @binding(13) var visible_detail: texture_multisampled_2d<f32>;
@group(3) @binding(14) var visible_depth: texture_depth_multisampled_2d;

// One sample of the visibility buffer.
struct Visible {
    uv: vec2<f32>,
    depth: f32,
    detail: vec2<f32>,
}

// Sample `s` of `pixel`, whose surface texel `w` the caller has read.
fn visible_at(pixel: vec2<i32>, s: u32, w: vec4<u32>) -> Visible {
    var v: Visible;
    v.uv = vec2<f32>(w.zw) / 65535.0;
    v.depth = textureLoad(visible_depth, pixel, i32(s));
    v.detail = textureLoad(visible_detail, pixel, i32(s)).xy;
    return v;
}

// One triangle over the whole target.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(corner * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0), 0.0, 1.0);
}

// The shading pass of one mesh part (its material's group): each distinct surface point
// among a pixel's samples (a micro-triangle's: the draw stored the same patch and (u, v) for
// each sample it covered) shaded once, weighted by its samples, as the forward path shades
// each triangle once per pixel and the resolve averages the samples. The points are found
// first and the shading loop runs over them: a CPU adapter runs a loop's body for every lane
// until its last lane leaves, and code behind a branch for every lane, so a loop over the
// samples that skipped repeats shaded every sample, and this one shades a block of pixels as
// often as its pixel with the most points needs. The first part's pass adds the background's
// share, and the parts' passes add up.
@fragment
fn fs_shade_visible(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(pos.xy);
    let n = min(textureNumSamples(visible_surface), VISIBLE_MAX_SAMPLES);
    var words: array<vec4<u32>, VISIBLE_MAX_SAMPLES>;
    var empty = 0u;
    var mine = 0u;
    for (var s = 0u; s < n; s++) {
        words[s] = textureLoad(visible_surface, pixel, i32(s));
        let word = patch_word(words[s]);
        empty += u32(word == 0u);
        mine |= u32(word != 0u && patch_of(word) - part.base_triangle < part.triangles) << s;
    }
    var sum = vec4<f32>(0.0);
    if part.shades_background != 0u {
        sum = f32(empty) * frame.background;
    }
    let points = distinct_points(&words, mine, n);
    for (var k = 0u; k < points.count; k++) {
        let s = points.first[k];
        let word = patch_word(words[s]);
        let v = visible_at(pixel, s, words[s]);
        sum += f32(points.samples[k]) * shade_visible(pos.xy, patch_of(word), v, (word & VISIBLE_BACK) == 0u);
    }
    return sum / f32(n);
}

// A sample's patch word from its surface texel, and the patch it names.
fn patch_word(w: vec4<u32>) -> u32 {
    return w.x | (w.y << 16u);
}

fn patch_of(word: u32) -> u32 {
    return (word & ~VISIBLE_BACK) - 1u;
}

// The distinct surface points among a pixel's samples: for each, its first sample and how many
// samples see it.
struct DistinctPoints {
    first: array<u32, VISIBLE_MAX_SAMPLES>,
    samples: array<u32, VISIBLE_MAX_SAMPLES>,
    count: u32,
}

// The distinct points among the samples in `mine`, in the order of their first samples.
fn distinct_points(words: ptr<function, array<vec4<u32>, VISIBLE_MAX_SAMPLES>>, mine: u32, n: u32) -> DistinctPoints {
    var out: DistinctPoints;
    var taken = 0u;
    for (var s = 0u; s < n; s++) {
        if (((mine & ~taken) >> s) & 1u) == 0u {
            continue;
        }
        var count = 0u;
        for (var r = s; r < n; r++) {
            let same = all((*words)[r] == (*words)[s]);
            count += u32(same);
            taken |= u32(same) << r;
        }
        out.first[out.count] = s;
        out.samples[out.count] = count;
        out.count += 1u;
    }
    return out;
}

// `fs_displace` at a visibility-buffer point: the same frame and maps, with derivatives from
// the surface instead of from the pixel quad.
fn shade_visible(pos: vec2<f32>, tri: u32, v: Visible, front: bool) -> vec4<f32> {
    var c = patch_inputs(tri);
    let b = vec3<f32>(v.uv, 1.0 - v.uv.x - v.uv.y);
    let f = patch_frame(&c, b);
    let size = vec2<f32>(textureDimensions(visible_surface));
    let ndc = vec2<f32>(pos.x / size.x * 2.0 - 1.0, 1.0 - pos.y / size.y * 2.0);
    var in = surface_vertex(vec3<f32>(0.0), f.normal, f.uv, f.tangent);
    in.clip = vec4<f32>(pos, v.depth, 1.0);
    in.world_pos = unproject(ndc, v.depth);
    in.height_mip = v.detail.x;
    in.tess_level = v.detail.y;
    material_fragment(in.clip, in.height_mip);
    if frame.tess_debug != 0u {
        return facing_output(raw_output(tess_level_colour(in.tess_level)), front);
    }
    let g = displaced_uv_gradients(&c, b, in.world_pos, ndc, size);
    let t = material_texels_grad(in.uv, g[0], g[1], false);
    return facing_output(shade(surface_point(in.world_pos, bump_normal_grad(in, g[0], g[1]), t)), front);
}

// The world point at `ndc` and `depth`.
fn unproject(ndc: vec2<f32>, depth: f32) -> vec3<f32> {
    let p = frame.inverse_view_proj * vec4<f32>(ndc, depth, 1.0);
    return p.xyz / p.w;
}

// The uv's screen derivatives at `world`, at barycentrics `b` of patch `c`, on the displaced
// surface as the forward path's micro-triangles have them: the patch's edges tilted by the
// height's slope along them (read with the flat patch's derivatives first), then
// `uv_gradients` on that plane. Quad differences would mix patches, uv seams and the
// background.
fn displaced_uv_gradients(c: ptr<function, PatchInputs>, b: vec3<f32>, world: vec3<f32>, ndc: vec2<f32>, size: vec2<f32>) -> array<vec2<f32>, 2> {
    let w2 = (frame.model * vec4<f32>((*c).position[2], 1.0)).xyz;
    var e0 = (frame.model * vec4<f32>((*c).position[0], 1.0)).xyz - w2;
    var e1 = (frame.model * vec4<f32>((*c).position[1], 1.0)).xyz - w2;
    let duv0 = (*c).uv[0] - (*c).uv[2];
    let duv1 = (*c).uv[1] - (*c).uv[2];
    let uv = mix2((*c).uv, b);
    let rays = neighbour_rays(ndc, size);
    let flat = uv_gradients(mat2x3<f32>(e0, e1), mat2x2<f32>(duv0, duv1), world, rays);
    let h = height_cross_grad(uv, flat[0], flat[1]);
    let texels = height_size();
    let slope = vec2<f32>((h.x - h.y) * 0.5 * texels.x, (h.z - h.w) * 0.5 * texels.y);
    let direction = normalize((frame.model * vec4<f32>(mix3((*c).direction, b), 0.0)).xyz) * frame.displace_ratio;
    e0 += direction * dot(slope, duv0);
    e1 += direction * dot(slope, duv1);
    return uv_gradients(mat2x3<f32>(e0, e1), mat2x2<f32>(duv0, duv1), world, rays);
}

// The view rays through the next pixel right and the next pixel down: origins and directions.
struct Rays {
    origin: array<vec3<f32>, 2>,
    direction: array<vec3<f32>, 2>,
}

fn neighbour_rays(ndc: vec2<f32>, size: vec2<f32>) -> Rays {
    let steps = array<vec2<f32>, 2>(vec2<f32>(2.0 / size.x, 0.0), vec2<f32>(0.0, -2.0 / size.y));
    var rays: Rays;
    for (var k = 0u; k < 2u; k++) {
        rays.origin[k] = unproject(ndc + steps[k], 0.0);
        rays.direction[k] = unproject(ndc + steps[k], 0.5) - rays.origin[k];
    }
    return rays;
}

// The uv's screen derivatives at `world` on the plane spanned by `edges` (world vectors along
// which the uv changes by `duv`): where the neighbouring pixels' `rays` meet the plane, in the
// edges' coordinates, then in uv.
fn uv_gradients(edges: mat2x3<f32>, duv: mat2x2<f32>, world: vec3<f32>, rays: Rays) -> array<vec2<f32>, 2> {
    let e0 = edges[0];
    let e1 = edges[1];
    let normal = cross(e0, e1);
    let g = vec3<f32>(dot(e0, e0), dot(e0, e1), dot(e1, e1));
    let det = max(g.x * g.z - g.y * g.y, 1e-30);
    var out: array<vec2<f32>, 2>;
    for (var k = 0u; k < 2u; k++) {
        let d = ray_on_plane(rays.origin[k], rays.direction[k], world, normal) - world;
        let r = vec2<f32>(dot(d, e0), dot(d, e1));
        let b = vec2<f32>(g.z * r.x - g.y * r.y, g.x * r.y - g.y * r.x) / det;
        let step = duv * b;
        // Grazing rays meet the plane far away: at most the whole texture, never infinite.
        out[k] = select(step, vec2<f32>(1.0, 0.0), !(dot(step, step) < 1.0));
    }
    return out;
}

// Where the ray from `a` along `dir` meets the plane through `point` with `normal`.
fn ray_on_plane(a: vec3<f32>, dir: vec3<f32>, point: vec3<f32>, normal: vec3<f32>) -> vec3<f32> {
    let den = dot(dir, normal);
    let t = dot(point - a, normal) / select(den, 1e-30, abs(den) < 1e-30);
    return a + dir * t;
}

// A material's maps as ordinary textures (group 1). material_vt.wgsl gives the same functions
// through the virtual texture; shaders call only these, never the textures themselves.
// Rust side: src/render/materials/direct.rs.

// Rust twin: `render::base::uniforms::MaterialUniforms`.
struct MaterialUniforms {
    // Multiplied by the specular map.
    specular_color: vec3<f32>,
    // The height pyramid in `height_atlas`: the finest level stored, the level-0 size, and
    // the pyramid's level count.
    height_first_level: u32,
    height_size: vec2<u32>,
    height_levels: u32,
}

@group(1) @binding(0) var<uniform> material: MaterialUniforms;
@group(1) @binding(1) var color_map: texture_2d<f32>;
@group(1) @binding(2) var normal_map: texture_2d<f32>;
@group(1) @binding(3) var specular_map: texture_2d<f32>;
@group(1) @binding(4) var height_map: texture_2d<f32>;
// Every mip of `height_map` in one level (src/render/tess/height_atlas.rs), read with texel loads.
@group(1) @binding(5) var height_atlas: texture_2d<f32>;

// Whether the fragment stage's lookups take `frame.lod_bias`: a pipeline constant, so that the
// pipelines for no bias hold no biased lookups (on lavapipe their mere presence, behind a
// branch on a uniform, doubles a frame's time).
override LOD_BIASED: bool = false;

// Whether the lookups with given derivatives filter anisotropically by probes of their own
// (`probed`) instead of by the sampler: the visibility buffer's shading pass, whose
// derivatives differ from pixel to pixel, which lavapipe's anisotropic sampler then filters
// lane by lane at fifty times the cost. `GRAD_MAX_PROBES` is the sampler's anisotropy.
override GRAD_PROBES: bool = false;
override GRAD_MAX_PROBES: u32 = 8u;

// Where the fragment is: direct textures need no page requests.
fn material_fragment(position: vec4<f32>, height_mip: f32) {}

// Fragment-stage lookups, filtered by the sampler from the screen-space derivatives of `uv`.
// `with_normal` is a constant at every call, so the normal map is read only where shaded.
fn material_texels(uv: vec2<f32>, with_normal: bool) -> MaterialTexels {
    if LOD_BIASED {
        return material_texels_biased(uv, with_normal);
    }
    var t: MaterialTexels;
    t.color = textureSample(color_map, material_sampler, uv).rgb;
    if with_normal {
        t.normal = textureSample(normal_map, material_sampler, uv).xyz;
    }
    let s = textureSample(specular_map, material_sampler, uv);
    t.specular = material.specular_color * s.rgb;
    t.roughness = s.a;
    return t;
}

// `material_texels` with the footprint of given derivatives (a uv that jumps between pixels,
// as a parallax march's does, takes its surface's), biased as `material_texels` is.
fn material_texels_grad(uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>, with_normal: bool) -> MaterialTexels {
    let k = select(1.0, exp2(frame.lod_bias), LOD_BIASED);
    if GRAD_PROBES {
        return material_texels_probed(uv, dx * k, dy * k, with_normal);
    }
    var t: MaterialTexels;
    t.color = textureSampleGrad(color_map, material_sampler, uv, dx * k, dy * k).rgb;
    if with_normal {
        t.normal = textureSampleGrad(normal_map, material_sampler, uv, dx * k, dy * k).xyz;
    }
    let s = textureSampleGrad(specular_map, material_sampler, uv, dx * k, dy * k);
    t.specular = material.specular_color * s.rgb;
    t.roughness = s.a;
    return t;
}

// `material_texels_grad` through `probed`.
fn material_texels_probed(uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>, with_normal: bool) -> MaterialTexels {
    var t: MaterialTexels;
    t.color = probed(color_map, uv, dx, dy).rgb;
    if with_normal {
        t.normal = probed(normal_map, uv, dx, dy).xyz;
    }
    let s = probed(specular_map, uv, dx, dy);
    t.specular = material.specular_color * s.rgb;
    t.roughness = s.a;
    return t;
}

// A trilinear, anisotropic lookup of `map` with the footprint of derivatives `dx`, `dy`: up
// to `GRAD_MAX_PROBES` explicit-level taps along the footprint's major axis, averaged, as
// the virtual texture filters (`vt_texels_at`).
fn probed(map: texture_2d<f32>, uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(map));
    let lx = length(dx * size);
    let ly = length(dy * size);
    let major = max(max(lx, ly), 1e-6);
    let minor = max(min(lx, ly), 1e-6);
    let probes = u32(clamp(ceil(major / minor), 1.0, f32(GRAD_MAX_PROBES)));
    let axis = select(dy, dx, lx >= ly);
    let lod = log2(major / f32(probes));
    var sum = vec4<f32>(0.0);
    for (var i = 0u; i < probes; i++) {
        let at = uv + axis * ((f32(i) + 0.5) / f32(probes) - 0.5);
        sum += textureSampleLevel(map, probe_sampler, at, lod);
    }
    return sum / f32(probes);
}

// `material_texels` biased by `frame.lod_bias`, as the virtual texture's lookups are. Only
// with a bias: lavapipe's textureSampleBias with 0 is not textureSample to the bit.
fn material_texels_biased(uv: vec2<f32>, with_normal: bool) -> MaterialTexels {
    var t: MaterialTexels;
    t.color = textureSampleBias(color_map, material_sampler, uv, frame.lod_bias).rgb;
    if with_normal {
        t.normal = textureSampleBias(normal_map, material_sampler, uv, frame.lod_bias).xyz;
    }
    let s = textureSampleBias(specular_map, material_sampler, uv, frame.lod_bias);
    t.specular = material.specular_color * s.rgb;
    t.roughness = s.a;
    return t;
}

// Heights one level-0 texel to either side of `uv`: (+u, −u, +v, −v), for bump mapping.
fn height_cross(uv: vec2<f32>) -> vec4<f32> {
    let d = 1.0 / height_size();
    let b = frame.lod_bias;
    if LOD_BIASED {
        return vec4<f32>(
            textureSampleBias(height_map, material_sampler, uv + vec2<f32>(d.x, 0.0), b).r,
            textureSampleBias(height_map, material_sampler, uv - vec2<f32>(d.x, 0.0), b).r,
            textureSampleBias(height_map, material_sampler, uv + vec2<f32>(0.0, d.y), b).r,
            textureSampleBias(height_map, material_sampler, uv - vec2<f32>(0.0, d.y), b).r,
        );
    }
    return vec4<f32>(
        textureSample(height_map, material_sampler, uv + vec2<f32>(d.x, 0.0)).r,
        textureSample(height_map, material_sampler, uv - vec2<f32>(d.x, 0.0)).r,
        textureSample(height_map, material_sampler, uv + vec2<f32>(0.0, d.y)).r,
        textureSample(height_map, material_sampler, uv - vec2<f32>(0.0, d.y)).r,
    );
}

// `height_cross` filtered by given uv derivatives, biased as `material_texels_grad` is.
fn height_cross_grad(uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> vec4<f32> {
    let d = 1.0 / height_size();
    let k = select(1.0, exp2(frame.lod_bias), LOD_BIASED);
    let gx = dx * k;
    let gy = dy * k;
    if GRAD_PROBES {
        return vec4<f32>(
            probed(height_map, uv + vec2<f32>(d.x, 0.0), gx, gy).r,
            probed(height_map, uv - vec2<f32>(d.x, 0.0), gx, gy).r,
            probed(height_map, uv + vec2<f32>(0.0, d.y), gx, gy).r,
            probed(height_map, uv - vec2<f32>(0.0, d.y), gx, gy).r,
        );
    }
    return vec4<f32>(
        textureSampleGrad(height_map, material_sampler, uv + vec2<f32>(d.x, 0.0), gx, gy).r,
        textureSampleGrad(height_map, material_sampler, uv - vec2<f32>(d.x, 0.0), gx, gy).r,
        textureSampleGrad(height_map, material_sampler, uv + vec2<f32>(0.0, d.y), gx, gy).r,
        textureSampleGrad(height_map, material_sampler, uv - vec2<f32>(0.0, d.y), gx, gy).r,
    );
}

// Level-0 size of the height map in texels.
fn height_size() -> vec2<f32> {
    return vec2<f32>(material.height_size);
}

fn height_level_size(level: u32) -> vec2<u32> {
    return max(material.height_size >> vec2<u32>(level), vec2<u32>(1u));
}

// Mirror of `AtlasLayout` in src/render/tess/height_atlas.rs.
fn height_atlas_origin(level: u32) -> vec2<u32> {
    let first = material.height_first_level;
    let base = height_level_size(first);
    let wide = base.x >= base.y;
    var along = 0u;
    for (var l = first + 1u; l < level; l++) {
        let s = height_level_size(l);
        along += select(s.y, s.x, wide);
    }
    if level == first {
        return vec2<u32>(0u);
    }
    return select(vec2<u32>(base.x, along), vec2<u32>(along, base.y), wide);
}

// One bilinear tap of a mip level, wrapping as the material sampler does.
fn height_bilinear(uv: vec2<f32>, level: u32) -> f32 {
    let size = vec2<i32>(height_level_size(level));
    let origin = vec2<i32>(height_atlas_origin(level));
    let x = uv * vec2<f32>(size) - 0.5;
    let f = x - floor(x);
    let i = vec2<i32>(floor(x));
    let i0 = ((i % size) + size) % size;
    let i1 = (i0 + 1) % size;
    let h00 = textureLoad(height_atlas, origin + i0, 0).r;
    let h10 = textureLoad(height_atlas, origin + vec2<i32>(i1.x, i0.y), 0).r;
    let h01 = textureLoad(height_atlas, origin + vec2<i32>(i0.x, i1.y), 0).r;
    let h11 = textureLoad(height_atlas, origin + i1, 0).r;
    return mix(mix(h00, h10, f.x), mix(h01, h11, f.x), f.y);
}

// Trilinear height at a fractional mip, filtered by hand from level-0 loads of the atlas, so
// that every invocation evaluating a shared point gets the same bits (see height_atlas.rs).
fn height_exact(uv: vec2<f32>, mip: f32) -> f32 {
    let first = f32(material.height_first_level);
    let last = f32(material.height_levels - 1u);
    let m = clamp(mip + frame.lod_bias, first, last);
    let l0 = floor(m);
    let l1 = min(l0 + 1.0, last);
    return mix(height_bilinear(uv, u32(l0)), height_bilinear(uv, u32(l1)), m - l0);
}

// The viewer's render scale: the 3D view drawn at a fraction of the window's size, stretched
// over the window's frame with bilinear filtering before the panel is drawn over it
// (src/render/record/upscale.rs).

@group(0) @binding(0) var scaled: texture_2d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;

struct Stretched {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

// A triangle that covers the whole target, with the uv of the scaled frame at each corner.
@vertex
fn vs_upscale(@builtin(vertex_index) i: u32) -> Stretched {
    let corner = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: Stretched;
    out.position = vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
    out.uv = vec2<f32>(corner.x, 1.0 - corner.y);
    return out;
}

@fragment
fn fs_upscale(in: Stretched) -> @location(0) vec4<f32> {
    return textureSample(scaled, linear_clamp, in.uv);
}

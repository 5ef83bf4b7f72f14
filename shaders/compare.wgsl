// Compare mode's split frame: the right side's picture laid over the frame from the divider
// on, with the divider drawn (src/render/record/compare.rs). The frame's pass covers the divider and
// what lies right of it (a scissor rectangle), so every pixel it runs for is the right side's
// or the divider's.

struct CompareParams {
    // The first column of the right side, in pixels.
    divider_x: u32,
    // Columns the divider covers on either side of divider_x.
    divider_half_width: u32,
}

@group(0) @binding(0) var<uniform> params: CompareParams;
@group(0) @binding(1) var right_side: texture_2d<f32>;

// Linear light: a light grey that stands apart from dark backgrounds and lit surfaces alike.
const DIVIDER_COLOR: vec4<f32> = vec4<f32>(0.8, 0.8, 0.8, 1.0);

// A triangle that covers the whole target.
@vertex
fn vs_compare(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_compare(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(position.xy);
    if pixel.x + params.divider_half_width >= params.divider_x && pixel.x < params.divider_x + params.divider_half_width {
        return DIVIDER_COLOR;
    }
    return textureLoad(right_side, pixel, 0);
}

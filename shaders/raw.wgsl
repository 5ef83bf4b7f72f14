// The benchmark's yardstick: `count` flat-shaded triangles with no buffers, textures or
// lighting, laid as a grid over a square of the screen, to measure the adapter's raw triangle
// rate beside the displaced draw of the same number of triangles.

// Rust twin: `render::record::raw::RawParams`.
struct RawParams {
    // Grid cells per row; each cell holds two triangles.
    columns: u32,
    rows: u32,
    // The square's half size in clip space.
    half_size: f32,
}

@group(0) @binding(0) var<uniform> raw: RawParams;

@vertex
fn vs_raw(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let triangle = vertex / 3u;
    let cell = triangle / 2u;
    let corner = vertex % 3u;
    let x = cell % raw.columns;
    let y = (cell / raw.columns) % raw.rows;
    // The two triangles of a cell: (0,0),(1,0),(1,1) and (0,0),(1,1),(0,1), counter-clockwise.
    var offsets = array<vec2<f32>, 6>(vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 1.0), vec2(0.0, 0.0), vec2(1.0, 1.0), vec2(0.0, 1.0));
    let o = offsets[(triangle % 2u) * 3u + corner];
    let uv = (vec2<f32>(f32(x), f32(y)) + o) / vec2<f32>(f32(raw.columns), f32(raw.rows));
    return vec4<f32>((uv * 2.0 - 1.0) * raw.half_size, 0.5, 1.0);
}

@fragment
fn fs_raw() -> @location(0) vec4<f32> {
    return vec4<f32>(0.8, 0.8, 0.8, 1.0);
}

// Adaptive tessellation's levels from the screen (the frame uniforms' `tess_*`), which the
// compute passes, the displaced vertex stage and the feedback pass share.

// Levels just above 1 are taken as 1. In fractional odd spacing an inner level of 1 + ε puts
// its ring of points a rounding away from the patch's edges, exactly on them in fixed point:
// points on an edge that the neighbour does not have, which displacement would tear open.
// The inner level is the largest outer one, so snapping the outer levels keeps it away too.
const LEVEL_SNAP: f32 = 1.015625;

fn clamp_level(level: f32) -> f32 {
    if level < LEVEL_SNAP {
        return 1.0;
    }
    return min(level, frame.tess_max);
}

// The level an edge of `world_length` gets at `distance` from the eye: its length in pixels
// (the projected diameter of the sphere round it) over the target pixels per segment.
fn level_for(world_length: f32, distance: f32) -> f32 {
    return world_length * frame.tess_per_length / max(distance, 1e-6);
}

// Flat: `extent` world units of displacement at `distance` from the eye project to less than
// the flatness threshold (`frame.tess_flat_level`, in the units `level_for` returns; 0 when
// the flatness rule is off).
fn is_flat(extent: f32, distance: f32) -> bool {
    return level_for(extent, distance) < frame.tess_flat_level;
}

// Adaptive mode reads heights this many times finer than its points lie apart (but never
// finer than the highest level's spacing): its points then sit on the surface a fine uniform
// level shows, instead of on a smoothed one. Measured against uniform 64 on the sphere at one
// pixel a segment (docs/benchmarks.md): FLIP 0.034 above it at the points' own
// spacing, 0.0057 at eight times finer.
const HEIGHT_DETAIL: f32 = 8.0;

// The level whose pattern spacing an adaptive point's height is read at (uniform mode reads
// at the point's own level).
fn height_level(level: f32) -> f32 {
    return min(level * HEIGHT_DETAIL, max(frame.tess_max, level));
}

// log2 of the uv step a mesh corner's height is read at, where many patches of different
// levels meet: from the corner's own record and position alone (the level its shortest edge
// would get), so that every patch computes the same.
fn corner_log2_step(world_pos: vec3<f32>, corner_log2_uv: f32) -> f32 {
    let length = exp2(corner_log2_uv) * frame.world_per_uv;
    let level = clamp_level(level_for(length, distance(world_pos, frame.camera_pos)));
    return corner_log2_uv - log2(height_level(level));
}

// The level view's colours (Rust twin: `render::tess::adaptive::LEVEL_COLOURS`, which the panel's
// legend shows): levels 1, 2–3, 4–7, 8–15, 16–31, 32–63 and 64, as the stats' histogram.
fn tess_level_colour(level: f32) -> vec3<f32> {
    let palette = array<vec3<f32>, 7>(
        vec3<f32>(0.2, 0.2, 0.8), vec3<f32>(0.1, 0.6, 0.9), vec3<f32>(0.1, 0.8, 0.4), vec3<f32>(0.7, 0.9, 0.1),
        vec3<f32>(1.0, 0.7, 0.1), vec3<f32>(1.0, 0.3, 0.1), vec3<f32>(0.9, 0.1, 0.6),
    );
    return palette[min(u32(max(floor(log2(max(level, 1.0))), 0.0)), 6u)];
}

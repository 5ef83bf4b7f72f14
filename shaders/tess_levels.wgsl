// Adaptive tessellation's levels from the screen (the frame uniforms' `tess_*`), which the
// compute passes, the displaced vertex stage and the feedback pass share.

fn clamp_level(level: f32) -> f32 {
    return clamp(level, 1.0, frame.tess_max);
}

// The level an edge of `world_length` gets at `distance` from the eye: its length in pixels
// (the projected diameter of the sphere round it) over the target pixels per segment.
fn level_for(world_length: f32, distance: f32) -> f32 {
    return world_length * frame.tess_per_length / max(distance, 1e-6);
}

// log2 of the uv step at a mesh corner, where many patches of different levels meet: from the
// corner's own record and position alone (the level its shortest edge would get), so that
// every patch computes the same.
fn corner_log2_step(world_pos: vec3<f32>, corner_log2_uv: f32) -> f32 {
    let length = exp2(corner_log2_uv) * frame.world_per_uv;
    let level = clamp_level(level_for(length, distance(world_pos, frame.camera_pos)));
    return corner_log2_uv - log2(level);
}

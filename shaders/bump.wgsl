// Bump mapping (Blinn 1978) from the height map: the interpolated normal tilted by the
// height's slopes, by central differences one texel apart. Displacement's fragment stage and
// the bump technique share it.

// The bump-mapped unit normal at `in`. The displace ratio is in world units per unit of
// height, and the bump factor is the bump scale over the mesh's world length per uv unit, so
// the default tilts by the displaced surface's own slope.
fn bump_normal(in: VertexOut) -> vec3<f32> {
    return bump_from_heights(in, height_cross(in.uv));
}

// `bump_normal` with the height taps filtered by given uv derivatives (the visibility
// buffer's, whose pixels have no quad to take them from).
fn bump_normal_grad(in: VertexOut, dx: vec2<f32>, dy: vec2<f32>) -> vec3<f32> {
    return bump_from_heights(in, height_cross_grad(in.uv, dx, dy));
}

// The normal at `in` tilted by the heights `h` of `height_cross` around it.
fn bump_from_heights(in: VertexOut, h: vec4<f32>) -> vec3<f32> {
    let tbn = tangent_frame(in);
    let size = height_size();
    // Height slopes per uv unit. The GPU's v runs down the image while the bitangent points up
    // it (towards the OBJ's +v), hence the sign of the v slope.
    let dh_du = (h.x - h.y) * 0.5 * size.x;
    let dh_dv = -(h.z - h.w) * 0.5 * size.y;
    let k = frame.displace_ratio * frame.bump_factor;
    return safe_normalize(tbn[2] - k * (dh_du * tbn[0] + dh_dv * tbn[1]));
}

// Bump mapping (Blinn 1978) from the height map: the interpolated normal tilted by the
// height's slopes, by central differences one texel apart. Displacement's fragment stage and
// the bump technique share it.

// The bump-mapped unit normal at `in`. The displace ratio is in world units per unit of
// height, and the bump factor is the bump scale over the mesh's world length per uv unit, so
// the default tilts by the displaced surface's own slope.
fn bump_normal(in: VertexOut) -> vec3<f32> {
    let tbn = tangent_frame(in);
    let size = height_size();
    let h = height_cross(in.uv);
    // Height slopes per uv unit. The GPU's v runs down the image while the bitangent points up
    // it (towards the OBJ's +v), hence the sign of the v slope.
    let dh_du = (h.x - h.y) * 0.5 * size.x;
    let dh_dv = -(h.z - h.w) * 0.5 * size.y;
    let k = frame.displace_ratio * frame.bump_factor;
    return safe_normalize(tbn[2] - k * (dh_du * tbn[0] + dh_dv * tbn[1]));
}

// The surface point the parallax-march techniques (steep parallax, parallax occlusion mapping
// and its self-shadowing) shade: the maps read where the view ray meets the height field
// (parallax_march.wgsl), normal-mapped there, in the surface's own tangent frame. The
// including shader has the mesh vertex stage, the material and shading.

struct ParallaxPoint {
    point: SurfacePoint,
    hit: ParallaxHit,
    mip: f32,
    tbn: mat3x3<f32>,
}

// The point a pixel shows, with `refine` as `parallax_march` takes it.
fn parallax_point(in: VertexOut, refine: bool) -> ParallaxPoint {
    let tbn = tangent_frame(in);
    let view = to_tangent_space(tbn, normalize(frame.camera_pos - in.world_pos));
    let mip = parallax_mip(in.uv);
    let hit = parallax_march(in.uv, view, mip, parallax_steps(view), refine);
    // The maps' footprint is the surface's: the landed uv jumps from pixel to pixel.
    let t = material_texels_grad(hit.uv, dpdx(in.uv), dpdy(in.uv), true);
    return ParallaxPoint(surface_point(in.world_pos, mapped_normal(tbn, t), t), hit, mip, tbn);
}

// `shade`, with each light's share scaled by how much of it reaches the hit through the
// height field (`parallax_light_visibility`); the ambient term stays.
fn shade_self_shadowed(s: ParallaxPoint) -> vec4<f32> {
    if debug_view_on() {
        return debug_output(s.point);
    }
    var c = ambient_term(s.point);
    for (var i = 0u; i < min(frame.light_count, MAX_LIGHTS); i++) {
        let towards = to_tangent_space(s.tbn, light_towards(frame.lights[i], s.point.world_pos));
        c += parallax_light_visibility(s.hit, towards, s.mip) * light_term(s.point, i);
    }
    return vec4<f32>(c, 1.0);
}

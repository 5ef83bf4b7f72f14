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
    var p: SurfacePoint;
    p.world_pos = in.world_pos;
    p.normal = safe_normalize(tbn * (t.normal * 2.0 - 1.0));
    p.albedo = surface_albedo(t);
    p.specular = t.specular;
    return ParallaxPoint(p, hit, mip, tbn);
}

// `shade`, with the light's share scaled by `visibility` (the ambient term stays): every
// lighting model is ambient × albedo plus the light's term.
fn shade_with_visibility(p: SurfacePoint, visibility: f32) -> vec4<f32> {
    let lit = shade(p);
    if show_normals_on() || frame.vt_debug != 0u {
        return lit;
    }
    let ambient = frame.ambient * p.albedo;
    return vec4<f32>(ambient + (lit.rgb - ambient) * visibility, lit.a);
}

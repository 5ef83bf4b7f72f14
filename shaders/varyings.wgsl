// What every surface vertex stage hands its fragment stage, and the helpers both use.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    // Displacement's tessellation level at the vertex, for the level view (0 elsewhere).
    @location(5) tess_level: f32,
    // The mip displacement's vertex stage read heights at (negative: it read none), for the
    // virtual texture's page requests.
    @location(6) height_mip: f32,
}

// What the virtual texture's feedback pass hands its fragment stage: the uv, and the mip at
// which displacement's vertex stage reads heights there (negative: it reads none).
// The feedback pass of the techniques that march the view ray (parallax_march.wgsl): the uv,
// and the direction towards the eye in the surface's tangent frame, where the march starts.
struct FeedbackRayOut {
    @builtin(position) clip: vec4<f32>,
    @location(2) uv: vec2<f32>,
    @location(5) view: vec3<f32>,
}

struct FeedbackOut {
    @builtin(position) clip: vec4<f32>,
    @location(2) uv: vec2<f32>,
    @location(4) height_mip: f32,
}

// Interpolation shortens normals; a zero-length one (degenerate input) falls back to +Y
// rather than producing NaN.
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    if len2 < 1e-20 {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return v * inverseSqrt(len2);
}

// The interpolated tangent frame (T, B, N), re-orthogonalised (Gram-Schmidt) as MikkTSpace
// expects.
fn tangent_frame(in: VertexOut) -> mat3x3<f32> {
    let n = safe_normalize(in.normal);
    let t = safe_normalize(in.tangent.xyz - n * dot(n, in.tangent.xyz));
    return mat3x3<f32>(t, in.tangent.w * cross(n, t), n);
}

// A model-space surface point to clip and world space, with its shading frame.
fn surface_vertex(position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, tangent: vec4<f32>) -> VertexOut {
    let world = frame.model * vec4<f32>(position, 1.0);
    let nm = mat3x3<f32>(frame.normal_matrix[0].xyz, frame.normal_matrix[1].xyz, frame.normal_matrix[2].xyz);
    let m3 = mat3x3<f32>(frame.model[0].xyz, frame.model[1].xyz, frame.model[2].xyz);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = nm * normal;
    out.uv = uv;
    out.tangent = vec4<f32>(m3 * tangent.xyz, tangent.w);
    out.tess_level = 0.0;
    out.height_mip = -1.0;
    return out;
}

// The normal map's texel in `t` as a world-space unit normal, by the tangent frame `tbn`.
fn mapped_normal(tbn: mat3x3<f32>, t: MaterialTexels) -> vec3<f32> {
    return safe_normalize(tbn * (t.normal * 2.0 - 1.0));
}

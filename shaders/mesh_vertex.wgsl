// The vertex stage of every technique that shades the mesh as it is (`Geometry::Mesh` in
// src/render/techniques/): each technique file includes this and adds its fragment stage.
#include "frame.wgsl"
#include <material>
#include "shading.wgsl"
#include "varyings.wgsl"

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return surface_vertex(v.position, v.normal, v.uv, v.tangent);
}

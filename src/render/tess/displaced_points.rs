//! What both modes' domain passes write and the displaced draw fetches: one evaluated,
//! displaced point (`DisplacedPoint` in shaders/techniques/displacement.wgsl) and its vertex
//! layout. Uniform mode's chunks (`techniques::displacement`) and adaptive mode's emitted points
//! (`adaptive`) both size their buffers by it.

crate::gpu_struct! {
    /// One evaluated, displaced point in model space, as the domain pass writes it and the
    /// draw fetches it ([`DOMAIN_LAYOUT`]).
    pub struct DisplacedPoint {
        pub position: [f32; 3],
        pub tess_level: f32,
        pub normal: [f32; 3],
        pub height_mip: f32,
        pub tangent: [f32; 4],
        pub uv: [f32; 2],
        /// The patch (its triangle) and the point's (u, v) in it as `pack2x16unorm`, for the
        /// visibility buffer.
        pub patch_index: u32,
        pub patch_uv: u32,
    }
}

/// The domain pass's points as the draw's vertex buffer (`DisplacedIn` in displacement.wgsl).
pub const DOMAIN_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<DisplacedPoint>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![
        0 => Float32x4, 1 => Float32x4, 2 => Float32x4, 3 => Float32x2
    ],
};

/// What the visibility buffer's draw fetches of the same points (`VisibleIn` in
/// visibility.wgsl): the position and level, the height mip, the patch and its (u, v).
pub const VISIBLE_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<DisplacedPoint>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[
        wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x4, offset: 0, shader_location: 0 },
        wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x4, offset: 16, shader_location: 1 },
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Uint32x2,
            offset: std::mem::offset_of!(DisplacedPoint, patch_index) as u64,
            shader_location: 4,
        },
    ],
};

//! Shared leaves: the formats, the one pipeline builder, the uniform structs and the mesh's
//! buffers. Nothing here imports anything above it in `render/`.

pub mod formats;
pub mod mesh_gpu;
pub mod pipeline;
pub mod uniforms;

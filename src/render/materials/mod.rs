//! How a scene's materials reach the shaders: bound directly as textures (`direct`), or
//! through a virtual texture (`virtual_texture`) with the feedback that streams its pages, and
//! the uploader that picks between them (`upload`).

pub mod direct;
pub mod feedback;
pub mod upload;
pub mod virtual_texture;

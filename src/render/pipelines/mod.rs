//! Every pipeline the renderer draws with, and what it is made from: the WGSL sources and
//! their composition, the interface both sides share, the lighting models and the techniques'
//! rows.

pub mod gpu_interface;
pub mod lighting;
pub mod pipeline_set;
pub mod shaders;
pub mod techniques;

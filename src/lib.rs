//! tessera: surface-detail techniques on wgpu. See ARCHITECTURE.md for the map of the code.

pub mod app;
pub mod assets;
pub mod bake;
pub mod bench;
pub mod chart;
pub mod cli;
pub mod gallery;
pub mod gpu;
pub mod headless;
pub mod output;
pub mod quality;
pub mod render;
pub mod scene;
pub mod settings;
pub mod soak;
pub mod surface_detail;
pub mod tess;
pub mod texture;
pub mod vt;

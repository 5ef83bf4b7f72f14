//! Parallax mapping: see shaders/techniques/parallax.wgsl.

use super::{DetailInfo, Geometry, technique_shader};

const SHADER: (&str, &str) = technique_shader!("parallax.wgsl");

pub const INFO: DetailInfo = DetailInfo {
    name: "parallax",
    aliases: &[],
    label: "Parallax mapping (Kaneko 2001, offset limiting)",
    file: SHADER.0,
    source: SHADER.1,
    vertex: "vs_main",
    fragment: "fs_parallax",
    geometry: Geometry::Mesh,
    uses_height: true,
    marches_view_ray: false,
    needs_uvs: true,
};

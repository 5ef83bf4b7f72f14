//! Bump mapping: see shaders/techniques/bump.wgsl.

use super::{DetailInfo, Geometry, technique_shader};

const SHADER: (&str, &str) = technique_shader!("bump.wgsl");

pub const INFO: DetailInfo = DetailInfo {
    name: "bump",
    aliases: &[],
    label: "Bump mapping (Blinn 1978)",
    file: SHADER.0,
    source: SHADER.1,
    vertex: "vs_main",
    fragment: "fs_bump",
    geometry: Geometry::Mesh,
    uses_height: true,
    marches_view_ray: false,
    needs_uvs: true,
};

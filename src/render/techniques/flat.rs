//! Flat detail, the thesis' pipeline 1 (which it calls Blinn-Phong, after its lighting): the
//! interpolated vertex normal, with the colour and specular maps.

use super::{DetailInfo, Geometry, technique_shader};

const SHADER: (&str, &str) = technique_shader!("flat.wgsl");

pub const INFO: DetailInfo = DetailInfo {
    name: "blinn-phong",
    aliases: &["flat"],
    label: "Flat (thesis pipeline 1)",
    file: SHADER.0,
    source: SHADER.1,
    vertex: "vs_main",
    fragment: "fs_flat",
    geometry: Geometry::Mesh,
    uses_height: false,
    marches_view_ray: false,
    needs_uvs: false,
};

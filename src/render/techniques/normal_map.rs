//! Normal mapping, the thesis' pipeline 2: the normal map's tangent-space normal in the
//! interpolated tangent frame.

use super::{DetailInfo, Geometry, technique_shader};

const SHADER: (&str, &str) = technique_shader!("normal_map.wgsl");

pub const INFO: DetailInfo = DetailInfo {
    name: "normal-map",
    aliases: &[],
    label: "Normal mapping",
    file: SHADER.0,
    source: SHADER.1,
    vertex: "vs_main",
    fragment: "fs_normal_map",
    geometry: Geometry::Mesh,
    uses_height: false,
    marches_view_ray: false,
    needs_uvs: true,
};

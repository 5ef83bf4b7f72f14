//! The techniques that march the view ray through the height field: steep parallax mapping,
//! parallax occlusion mapping and its self-shadowing. Their march is shaders/parallax_march.wgsl,
//! which their feedback pass shares, so the virtual texture is asked for the pages their rays
//! land on.

use super::{DetailInfo, Geometry, technique_shader};

const STEEP_SHADER: (&str, &str) = technique_shader!("steep_parallax.wgsl");
const POM_SHADER: (&str, &str) = technique_shader!("pom.wgsl");
const POM_SHADOW_SHADER: (&str, &str) = technique_shader!("pom_shadow.wgsl");

pub const STEEP: DetailInfo = DetailInfo {
    name: "steep-parallax",
    aliases: &[],
    label: "Steep parallax mapping (McGuire 2005)",
    file: STEEP_SHADER.0,
    source: STEEP_SHADER.1,
    vertex: "vs_main",
    fragment: "fs_steep_parallax",
    geometry: Geometry::Mesh,
    uses_height: true,
    marches_view_ray: true,
    needs_uvs: true,
};

pub const POM: DetailInfo = DetailInfo {
    name: "pom",
    aliases: &["parallax-occlusion"],
    label: "Parallax occlusion mapping (Tatarchuk 2006)",
    file: POM_SHADER.0,
    source: POM_SHADER.1,
    vertex: "vs_main",
    fragment: "fs_pom",
    geometry: Geometry::Mesh,
    uses_height: true,
    marches_view_ray: true,
    needs_uvs: true,
};

pub const POM_SHADOW: DetailInfo = DetailInfo {
    name: "pom-shadow",
    aliases: &[],
    label: "Parallax occlusion mapping, self-shadowed",
    file: POM_SHADOW_SHADER.0,
    source: POM_SHADOW_SHADER.1,
    vertex: "vs_main",
    fragment: "fs_pom_shadow",
    geometry: Geometry::Mesh,
    uses_height: true,
    marches_view_ray: true,
    needs_uvs: true,
};

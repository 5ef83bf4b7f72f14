//! The surface-detail techniques: how a technique finds the surface it lights (the lighting
//! model, `render::lighting`, then lights it). Each is one module here and one WGSL file under
//! `shaders/techniques/`; [`info`] is the registry, one line per technique.

pub mod bump;
pub mod displacement;
pub mod flat;
pub mod normal_map;
pub mod parallax;
pub mod parallax_march;

use crate::settings::SurfaceDetail;

/// How a technique makes the triangles it shades.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// The mesh as it is, through the shared vertex stage (`vs_main`, mesh_vertex.wgsl); the
    /// technique's file adds its fragment stage.
    Mesh,
    /// The tessellation pattern, displaced per patch by the technique's own vertex stage
    /// ([`displacement`]). A mesh that cannot be tessellated is drawn with normal mapping
    /// instead, the closest technique that needs no pattern.
    Tessellated,
}

/// A surface-detail detail: its names, its WGSL and its entry points.
#[derive(Debug)]
pub struct DetailInfo {
    /// The name `--technique` takes (and reference images and reports use).
    pub name: &'static str,
    /// Other names `--technique` takes.
    pub aliases: &'static [&'static str],
    /// What the panel shows.
    pub label: &'static str,
    /// The file's path under the shader folder.
    pub file: &'static str,
    /// The file as compiled in.
    pub source: &'static str,
    pub vertex: &'static str,
    pub fragment: &'static str,
    pub geometry: Geometry,
    /// Whether it reads textures across the surface, which needs UVs.
    pub needs_uvs: bool,
    /// Whether it reads the height map, so that the displace ratio and the bump scale apply.
    pub uses_height: bool,
    /// Whether it reads the maps where the view ray meets the height field
    /// (parallax_march.wgsl), so that its feedback pass marches the ray too.
    pub marches_view_ray: bool,
}

/// A technique's WGSL file: its path under the shader folder and its text, compiled in.
macro_rules! technique_shader {
    ($file:literal) => {
        (concat!("techniques/", $file), include_str!(concat!("../../../shaders/techniques/", $file)))
    };
}
pub(crate) use technique_shader;

/// The registry: every technique's description. To add one, add its `SurfaceDetail` variant,
/// its module and WGSL file, and its line here.
pub fn info(detail: SurfaceDetail) -> &'static DetailInfo {
    match detail {
        SurfaceDetail::Flat => &flat::INFO,
        SurfaceDetail::NormalMap => &normal_map::INFO,
        SurfaceDetail::Displacement => &displacement::INFO,
        SurfaceDetail::Bump => &bump::INFO,
        SurfaceDetail::Parallax => &parallax::INFO,
        SurfaceDetail::SteepParallax => &parallax_march::STEEP,
        SurfaceDetail::Pom => &parallax_march::POM,
        SurfaceDetail::PomShadow => &parallax_march::POM_SHADOW,
    }
}

/// The technique `--technique NAME` names, by its name or an alias.
pub fn by_name(name: &str) -> Option<SurfaceDetail> {
    SurfaceDetail::ALL.into_iter().find(|&d| info(d).name == name || info(d).aliases.contains(&name))
}

/// What a technique draws with on a mesh of this kind: itself, or for a tessellated technique
/// on a mesh that cannot be tessellated, normal mapping.
pub fn mesh_stand_in(detail: SurfaceDetail) -> SurfaceDetail {
    match info(detail).geometry {
        Geometry::Mesh => detail,
        Geometry::Tessellated => SurfaceDetail::NormalMap,
    }
}

/// The technique a material is drawn with when `detail` is asked for: normal mapping in place
/// of a mesh technique that reads height, where the material has no height map (the height
/// stand-in is flat, so there is nothing for it to show). Displacement keeps its tessellated
/// mesh, displaced by nothing.
pub fn for_material(detail: SurfaceDetail, has_height: bool) -> SurfaceDetail {
    let i = info(detail);
    if i.uses_height && i.geometry == Geometry::Mesh && !has_height { SurfaceDetail::NormalMap } else { detail }
}

/// What the log and the panel say when `detail` is drawn as normal mapping on some of
/// `materials` (name, has height), one line naming them; `None` when it is drawn as asked.
pub fn fallback_note<'a>(
    detail: SurfaceDetail,
    materials: impl IntoIterator<Item = (&'a str, bool)>,
) -> Option<String> {
    let lacking: Vec<&str> =
        materials.into_iter().filter(|&(_, has)| for_material(detail, has) != detail).map(|(n, _)| n).collect();
    (!lacking.is_empty())
        .then(|| format!("{}: no height map in {}, drawn as normal mapping", info(detail).name, lacking.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        let mut names: Vec<&str> = SurfaceDetail::ALL
            .iter()
            .flat_map(|&d| std::iter::once(info(d).name).chain(info(d).aliases.iter().copied()))
            .collect();
        for d in SurfaceDetail::ALL {
            assert_eq!(by_name(info(d).name), Some(d));
        }
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a name or alias is given twice");
        assert_eq!(by_name("flat"), Some(SurfaceDetail::Flat));
        assert_eq!(by_name("phong"), None);
    }

    #[test]
    fn the_stand_in_is_a_mesh_technique() {
        for d in SurfaceDetail::ALL {
            assert_eq!(info(mesh_stand_in(d)).geometry, Geometry::Mesh);
        }
    }
}

//! The surface-detail techniques' renderer side: their rows come from the one table
//! (`surface_detail.rs`), what a mesh or material draws with in their place, and the GPU code
//! of the tessellated one (`displacement`).

use crate::settings::SurfaceDetail;
pub use crate::surface_detail::{DetailInfo, Geometry};

/// The technique's row of the table (`surface_detail.rs`).
pub fn info(detail: SurfaceDetail) -> &'static DetailInfo {
    detail.info()
}

/// The technique `--technique NAME` names, by its name or an alias.
pub fn by_name(name: &str) -> Option<SurfaceDetail> {
    SurfaceDetail::by_name(name)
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
    fn the_stand_in_is_a_mesh_technique() {
        for d in SurfaceDetail::ALL {
            assert_eq!(info(mesh_stand_in(d)).geometry, Geometry::Mesh);
        }
    }
}

//! Where the height map is flat: adaptive tessellation's second source of levels (thesis ch. 8,
//! future work 2). From a material's min/max pyramid (`vt::bounds`) every distinct mesh edge
//! and every patch gets the range of heights it can be displaced by, once per scene. The level pass then gives level 1 to an
//! edge or patch whose range, × the displace ratio, projects to less than a fraction of a
//! pixel: a flat triangle shows it as well as any finer pattern.

use glam::Vec2;

use super::patches::PatchData;
use crate::scene::Scene;
use crate::scene::mesh::Mesh;
use crate::vt::bounds::HeightBounds;

/// The heights each distinct edge and each patch can be displaced by, as (min, max) in 0..1.
pub struct HeightRanges {
    /// Per distinct edge (`PatchData::canonical`).
    pub edges: Vec<[f32; 2]>,
    /// Per patch (mesh triangle).
    pub patches: Vec<[f32; 2]>,
}

/// Any height at all: where a patch's material has no bounds.
const ANY_HEIGHT: [f32; 2] = [0.0, 1.0];

fn union(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0].min(b[0]), a[1].max(b[1])]
}

fn bounds_of(points: &[Vec2]) -> (Vec2, Vec2) {
    points
        .iter()
        .fold((Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)), |(lo, hi), &p| (lo.min(p), hi.max(p)))
}

/// Every edge's and patch's range. `bounds[t]` is patch t's material's pyramid (`None`: any
/// height). An edge takes the heights it is displaced with on each side: its canonical uvs and
/// its corners' under each patch's material. A patch takes its own uv triangle's and its edges'.
pub fn height_ranges(mesh: &Mesh, data: &PatchData, bounds: &[Option<&HeightBounds>]) -> HeightRanges {
    let mut edges = vec![[f32::INFINITY, f32::NEG_INFINITY]; data.canonical.len()];
    let mut patches = Vec::with_capacity(data.edges.len());
    for (t, record) in data.edges.iter().enumerate() {
        let Some(b) = bounds.get(t).copied().flatten() else {
            patches.push(ANY_HEIGHT);
            for e in &record.edges {
                edges[e.id as usize] = ANY_HEIGHT;
            }
            continue;
        };
        let corners: [u32; 3] = std::array::from_fn(|i| mesh.indices[3 * t + i]);
        let own = corners.map(|v| Vec2::from(mesh.vertices[v as usize].uv));
        let (lo, hi) = bounds_of(&own);
        let mut patch = b.range(lo, hi);
        for (e, edge) in record.edges.iter().enumerate() {
            let welded = [corners[e], corners[(e + 1) % 3]].map(|v| Vec2::from(data.weld[v as usize].corner_uv));
            let (lo, hi) = bounds_of(&[edge.start_uv.into(), edge.end_uv.into(), welded[0], welded[1]]);
            let range = b.range(lo, hi);
            edges[edge.id as usize] = union(edges[edge.id as usize], range);
            patch = union(patch, range);
        }
        patches.push(patch);
    }
    // An edge no patch reached (none exist, but a record must hold a range).
    for e in &mut edges {
        if e[0] > e[1] {
            *e = ANY_HEIGHT;
        }
    }
    HeightRanges { edges, patches }
}

/// [`height_ranges`] for a scene: each patch under its part's material, bounded by its page
/// source where that can bound its heights (a generator knows them), else by its decoded
/// height map (a page file's is assembled whole). A material that exists only as pages whose
/// source cannot bound them (the procedural rock) may be displaced by any height, so its
/// patches are never flat.
pub fn scene_height_ranges(scene: &Scene, data: &PatchData) -> HeightRanges {
    let bounds: Vec<Option<HeightBounds>> = scene
        .materials
        .iter()
        .map(|m| {
            let paged = m.source.as_ref().and_then(|s| s.height_bounds());
            paged.or_else(|| (!m.virtual_only).then(|| HeightBounds::new(&m.height)).flatten())
        })
        .collect();
    let mut per_patch = vec![None; data.edges.len()];
    for (part, &material) in scene.mesh.parts.iter().zip(&scene.part_materials) {
        let (first, end) = (part.indices.start as usize / 3, part.indices.end as usize / 3);
        for slot in per_patch.iter_mut().take(end).skip(first) {
            *slot = bounds[material].as_ref();
        }
    }
    height_ranges(&scene.mesh, data, &per_patch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::TextureData;

    #[test]
    fn a_constant_map_gives_every_patch_and_edge_one_height() {
        let mesh = crate::scene::mesh::Mesh::from_obj_text(
            &crate::assets::models::BuiltinModel::Cube.obj_text(),
            std::path::Path::new("cube.obj"),
        )
        .unwrap();
        let data = PatchData::new(&mesh);
        let flat = HeightBounds::new(&TextureData::constant_height(40000)).unwrap();
        let all = vec![Some(&flat); data.edges.len()];
        let r = height_ranges(&mesh, &data, &all);
        let h = 40000.0 / 65535.0;
        assert!(r.edges.iter().chain(&r.patches).all(|&x| x == [h, h]));
        let none = vec![None; data.edges.len()];
        let r = height_ranges(&mesh, &data, &none);
        assert!(r.edges.iter().chain(&r.patches).all(|&x| x == ANY_HEIGHT));
    }
}

//! What the displaced draw needs per mesh vertex and per patch edge so that neighbouring
//! patches agree on every shared point.
//!
//! Displacing along interpolated vertex normals with each triangle's own UVs tears a mesh apart
//! where coincident vertices differ: at hard edges (the cube's corners carry three normals) and
//! at UV seams (two UVs, so two heights). Here every position shared by several vertices gets
//! one displacement direction (the normalised sum of their normals) and one UV (the first
//! vertex's). Every edge shared by two triangles is evaluated in one canonical direction from
//! one set of UVs and one mip level, its owner's (the first triangle that has it). The shader
//! evaluates boundary points from these with identical operations, so both sides produce the
//! same bits.

use std::collections::HashMap;

use bytemuck::Zeroable;
use glam::{Vec2, Vec3};

use crate::scene::mesh::Mesh;

/// A log2 uv length for edges of zero uv length, far below any real mip bias.
const NO_UV_LENGTH: f32 = -30.0;

crate::gpu_struct! {
    /// What every vertex at one position shares (`WeldRecord` in techniques/displacement.wgsl).
    pub struct WeldRecord {
        /// The displacement direction: the mean of the normals at this position.
        pub direction: [f32; 3],
        /// log2 of the uv length of the shortest edge at this position.
        pub corner_log2_uv: f32,
        /// The uv the corner is displaced with: its first vertex's.
        pub corner_uv: [f32; 2],
        pub _pad: [f32; 2],
    }
}

crate::gpu_struct! {
    /// One edge of a patch, as both patches that share it see it (`EdgeRecord` in
    /// techniques/displacement.wgsl).
    pub struct EdgeRecord {
        /// uv at the edge's canonical start and end (the canonical order is by position group).
        pub start_uv: [f32; 2],
        pub end_uv: [f32; 2],
        pub log2_uv_length: f32,
        /// 1 where the canonical order runs against the patch's, from corner e+1 to corner e.
        pub reversed: u32,
        /// The edge's index in [`PatchData::canonical`], the same for both patches.
        pub id: u32,
        pub _pad: u32,
    }
}

crate::gpu_struct! {
    /// One distinct edge of the mesh (`CanonicalEdge` in tess_adaptive.wgsl): a vertex at its
    /// canonical start and one at its end, whose positions the adaptive level pass measures.
    pub struct CanonicalEdge {
        pub start: u32,
        pub end: u32,
    }
}

crate::gpu_struct! {
    /// A patch's three edges, edge e from corner e to corner e+1 (`PatchRecord` in
    /// techniques/displacement.wgsl).
    pub struct PatchRecord {
        pub edges: [EdgeRecord; 3],
    }
}

pub struct PatchData {
    /// Per mesh vertex.
    pub weld: Vec<WeldRecord>,
    /// Per triangle.
    pub edges: Vec<PatchRecord>,
    /// Per distinct edge, in the order of first use.
    pub canonical: Vec<CanonicalEdge>,
}

impl PatchData {
    // One function on purpose: the weld groups and the canonical edges are two passes over the
    // same triangles whose shared indexing reads best in one place.
    pub fn new(mesh: &Mesh) -> Self {
        let key = |i: u32| mesh.vertices[i as usize].position.map(f32::to_bits);
        let mut group_of_position: HashMap<[u32; 3], u32> = HashMap::new();
        let group: Vec<u32> = (0..mesh.vertices.len() as u32)
            .map(|i| {
                let next = group_of_position.len() as u32;
                *group_of_position.entry(key(i)).or_insert(next)
            })
            .collect();
        let groups = group_of_position.len();

        let mut normal_sum = vec![Vec3::ZERO; groups];
        let mut first_vertex = vec![u32::MAX; groups];
        for (i, v) in mesh.vertices.iter().enumerate() {
            let g = group[i] as usize;
            normal_sum[g] += Vec3::from(v.normal);
            first_vertex[g] = first_vertex[g].min(i as u32);
        }
        let direction: Vec<Vec3> = normal_sum
            .iter()
            .zip(&first_vertex)
            .map(|(s, &f)| s.try_normalize().unwrap_or(Vec3::from(mesh.vertices[f as usize].normal)))
            .collect();

        // Canonical edges: ordered by group id, with the first triangle's UVs.
        let uv = |i: u32| Vec2::from(mesh.vertices[i as usize].uv);
        let mut canonical: HashMap<(u32, u32), (Vec2, Vec2, u32)> = HashMap::new();
        let mut distinct = Vec::new();
        let mut corner_log2 = vec![f32::MAX; groups];
        let triangles = mesh.indices.len() / 3;
        let mut edges = Vec::with_capacity(triangles);
        for t in mesh.indices.chunks_exact(3) {
            let mut record = PatchRecord::zeroed();
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                let (ga, gb) = (group[a as usize], group[b as usize]);
                let flip = ga > gb;
                let (lo, hi) = if flip { (b, a) } else { (a, b) };
                let (uv_lo, uv_hi, id) = *canonical.entry((ga.min(gb), ga.max(gb))).or_insert_with(|| {
                    distinct.push(CanonicalEdge { start: lo, end: hi });
                    (uv(lo), uv(hi), distinct.len() as u32 - 1)
                });
                let len = (uv_hi - uv_lo).length();
                let log2 = if len > 0.0 && len.is_finite() { len.log2() } else { NO_UV_LENGTH };
                record.edges[e] = EdgeRecord {
                    start_uv: uv_lo.into(),
                    end_uv: uv_hi.into(),
                    log2_uv_length: log2,
                    reversed: u32::from(flip),
                    id,
                    _pad: 0,
                };
                for g in [ga, gb] {
                    corner_log2[g as usize] = corner_log2[g as usize].min(log2);
                }
            }
            edges.push(record);
        }
        let weld = (0..mesh.vertices.len())
            .map(|i| {
                let g = group[i] as usize;
                let d = direction[g];
                let c = uv(first_vertex[g]);
                let lod = if corner_log2[g] == f32::MAX { NO_UV_LENGTH } else { corner_log2[g] };
                WeldRecord { direction: d.into(), corner_log2_uv: lod, corner_uv: c.into(), _pad: [0.0; 2] }
            })
            .collect();
        Self { weld, edges, canonical: distinct }
    }
}

/// Mean world (model) length per uv unit over the mesh's triangle edges (1 where no edge has a
/// uv length): what turns height slopes per uv unit into surface slopes for bump mapping.
pub fn world_per_uv(mesh: &Mesh) -> f32 {
    let (mut world_sum, mut uv_sum) = (0.0f64, 0.0f64);
    for t in mesh.indices.chunks_exact(3) {
        for e in 0..3 {
            let (a, b) = (&mesh.vertices[t[e] as usize], &mesh.vertices[t[(e + 1) % 3] as usize]);
            let len = (Vec2::from(a.uv) - Vec2::from(b.uv)).length();
            let world = (Vec3::from(a.position) - Vec3::from(b.position)).length();
            if len > 0.0 && world.is_finite() && len.is_finite() {
                world_sum += f64::from(world);
                uv_sum += f64::from(len);
            }
        }
    }
    if uv_sum > 0.0 { (world_sum / uv_sum) as f32 } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn cube() -> Mesh {
        let text = crate::assets::models::BuiltinModel::Cube.obj_text();
        Mesh::from_obj_text(&text, Path::new("cube.obj")).unwrap()
    }

    #[test]
    fn coincident_vertices_share_one_direction_and_uv() {
        let mesh = cube();
        let data = PatchData::new(&mesh);
        let mut by_position: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
        for (i, v) in mesh.vertices.iter().enumerate() {
            by_position.entry(v.position.map(f32::to_bits)).or_default().push(i);
        }
        assert_eq!(by_position.len(), 8);
        for members in by_position.values() {
            assert_eq!(members.len(), 3, "each cube corner joins three faces");
            for &m in members {
                assert_eq!(bytemuck::bytes_of(&data.weld[m]), bytemuck::bytes_of(&data.weld[members[0]]));
            }
            // The corner's direction is the diagonal: equal parts of the three face normals.
            let d = Vec3::from(data.weld[members[0]].direction);
            let p = Vec3::from(mesh.vertices[members[0]].position).normalize();
            assert!((d - p).length() < 1e-5, "{d} vs {p}");
        }
    }

    #[test]
    fn shared_edges_carry_the_same_canonical_data_on_both_sides() {
        let mesh = cube();
        let data = PatchData::new(&mesh);
        let key = |i: u32| mesh.vertices[i as usize].position.map(f32::to_bits);
        type PositionKey = [u32; 3];
        let mut seen: HashMap<(PositionKey, PositionKey), Vec<[f32; 6]>> = HashMap::new();
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            for e in 0..3 {
                let (a, b) = (key(tri[e]), key(tri[(e + 1) % 3]));
                let r = &data.edges[t].edges[e];
                let k = if a < b { (a, b) } else { (b, a) };
                let [s, n] = [r.start_uv, r.end_uv];
                seen.entry(k).or_default().push([s[0], s[1], n[0], n[1], r.log2_uv_length, r.id as f32]);
            }
        }
        // 12 triangles, 18 distinct edges (12 cube edges + 6 face diagonals), each used twice.
        assert_eq!(seen.len(), 18);
        assert_eq!(data.canonical.len(), 18);
        for (k, uses) in &seen {
            assert_eq!(uses.len(), 2, "{k:?}");
            assert_eq!(uses[0], uses[1], "{k:?}");
        }
    }

    #[test]
    fn world_per_uv_measures_the_mapping() {
        // The cube's faces are 2 units wide and map to one uv tile.
        let w = world_per_uv(&cube());
        assert!((w - 2.0).abs() < 1e-4, "{w}");
    }
}

//! Triangle meshes from OBJ files: triangulated, with smooth normals where the file has none,
//! MikkTSpace tangents, and positions scaled into the unit box the default camera frames.
//!
//! UV convention, handled here and nowhere else: OBJ (like OpenGL) puts v = 0 at the bottom of
//! an image, wgpu and `image` put row 0 at the top. Tangents are generated from the file's own
//! UVs, so the bitangent points towards +v (the image top), which is the OpenGL ("green up")
//! normal-map convention that common bakers write; then v is flipped once, `v' = 1 - v`, so the
//! GPU samples images exactly as they are stored, without flipping any texture.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One GPU vertex; the layout is shared with `shaders/mesh.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    /// GPU convention: v = 0 at the top of the image.
    pub uv: [f32; 2],
    /// xyz the tangent (+u direction), w the bitangent sign: B = w * cross(N, T).
    pub tangent: [f32; 4],
}

/// The maps an OBJ's MTL file names for one material, resolved against the MTL's folder.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    pub name: String,
    pub color: Option<PathBuf>,
    pub normal: Option<PathBuf>,
    pub specular: Option<PathBuf>,
    pub height: Option<PathBuf>,
}

/// A run of indices drawn with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPart {
    pub name: String,
    pub indices: Range<u32>,
    /// Index into [`Mesh::materials`], if the part names a material the MTL file defines.
    pub material: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct Mesh {
    pub source: PathBuf,
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub parts: Vec<MeshPart>,
    pub materials: Vec<MtlMaterial>,
    /// False when the file has no `vt` lines: UVs are then zero, and techniques that sample
    /// textures across the surface refuse the mesh.
    pub has_uvs: bool,
    /// Warnings met while loading (missing MTL, computed normals...), already logged.
    pub warnings: Vec<String>,
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("{}: cannot read OBJ file", path.display()))?;
        Self::from_obj_text(&text, path)
    }

    /// Parses OBJ text; `path` names the file in messages and anchors relative MTL paths.
    pub fn from_obj_text(text: &str, path: &Path) -> Result<Self> {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let options =
            tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
        let mtl_problem = std::cell::RefCell::new(None);
        let (models, materials) = tobj::load_obj_buf(&mut std::io::Cursor::new(text.as_bytes()), &options, |mtl| {
            let full = dir.join(mtl);
            let r = tobj::load_mtl(&full);
            if let Err(e) = &r {
                *mtl_problem.borrow_mut() = Some(format!("{}: {e}", full.display()));
            }
            r
        })
        .map_err(|e| anyhow::anyhow!("{}: malformed OBJ: {e}", path.display()))?;

        let mut warnings = Vec::new();
        let materials = match materials {
            Ok(m) => m,
            Err(_) => {
                if let Some(p) = mtl_problem.into_inner() {
                    warnings.push(format!("material library {p}; using the default material"));
                }
                Vec::new()
            }
        };
        let materials: Vec<MtlMaterial> = materials.iter().map(|m| mtl_material(m, &dir, &mut warnings)).collect();

        let mut mesh = Mesh {
            source: path.to_path_buf(),
            vertices: Vec::new(),
            indices: Vec::new(),
            parts: Vec::new(),
            materials,
            has_uvs: true,
            warnings,
        };
        let mut any_missing_normals = false;
        for model in &models {
            let m = &model.mesh;
            if m.indices.is_empty() {
                continue;
            }
            let count = m.positions.len() / 3;
            let base = mesh.vertices.len() as u32;
            let has_normals = m.normals.len() == m.positions.len();
            let has_uvs = m.texcoords.len() / 2 == count;
            mesh.has_uvs &= has_uvs;
            any_missing_normals |= !has_normals;
            for i in 0..count {
                let p = [m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]];
                if p.iter().any(|c| !c.is_finite()) {
                    bail!("{}: vertex {} has a non-finite position", path.display(), i + 1);
                }
                let n =
                    if has_normals { [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]] } else { [0.0; 3] };
                // Still the file's convention (v up) until tangents exist; flipped below.
                let uv = if has_uvs { [m.texcoords[2 * i], m.texcoords[2 * i + 1]] } else { [0.0; 2] };
                let uv = if uv.iter().all(|c| c.is_finite()) { uv } else { [0.0; 2] };
                mesh.vertices.push(Vertex { position: p, normal: n, uv, tangent: [0.0; 4] });
            }
            let start = mesh.indices.len() as u32;
            for &i in &m.indices {
                if i as usize >= count {
                    bail!("{}: face index {} is out of range", path.display(), i + 1);
                }
                mesh.indices.push(base + i);
            }
            let material = m.material_id.filter(|&id| id < mesh.materials.len());
            mesh.parts.push(MeshPart { name: model.name.clone(), indices: start..mesh.indices.len() as u32, material });
        }
        if mesh.indices.is_empty() {
            bail!("{}: the OBJ file has no faces", path.display());
        }
        if any_missing_normals {
            mesh.warnings.push("some vertices have no normals; computed smooth, area-weighted normals".into());
            compute_smooth_normals(&mut mesh.vertices, &mesh.indices);
        }
        for v in &mut mesh.vertices {
            v.normal = sane_unit(Vec3::from(v.normal), Vec3::Y).into();
        }
        if !mesh.has_uvs {
            mesh.warnings.push("the OBJ file has no texture coordinates (vt)".into());
        }
        compute_tangents(&mut mesh.vertices, &mesh.indices);
        for v in &mut mesh.vertices {
            v.uv[1] = 1.0 - v.uv[1];
        }
        fit_unit_box(&mut mesh.vertices);
        for w in &mesh.warnings {
            log::warn!("{}: {w}", path.display());
        }
        Ok(mesh)
    }
}

/// The file name is the last word of a map statement: MTL options (`-bm 0.5 file.png`) come
/// before it.
fn mtl_map(value: Option<&String>, dir: &Path) -> Option<PathBuf> {
    value.and_then(|v| v.split_whitespace().last()).map(|f| dir.join(f))
}

fn mtl_material(m: &tobj::Material, dir: &Path, warnings: &mut Vec<String>) -> MtlMaterial {
    let mut found = |label: &str, p: Option<PathBuf>| match p {
        Some(p) if !p.is_file() => {
            warnings.push(format!(
                "material {}: {label} map {} does not exist; using the default",
                m.name,
                p.display()
            ));
            None
        }
        p => p,
    };
    let normal = mtl_map(m.normal_texture.as_ref().or(m.unknown_param.get("norm")), dir);
    MtlMaterial {
        name: m.name.clone(),
        color: found("colour", mtl_map(m.diffuse_texture.as_ref(), dir)),
        normal: found("normal", normal),
        specular: found("specular", mtl_map(m.specular_texture.as_ref(), dir)),
        height: found("height", mtl_map(m.unknown_param.get("disp"), dir)),
    }
}

/// A unit vector from `v`, or `fallback` where `v` is zero or not finite (degenerate input).
fn sane_unit(v: Vec3, fallback: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO || !n.is_finite() { fallback } else { n }
}

/// Smooth normals for vertices that have none: face normals weighted by area (the unnormalised
/// cross product), summed over all vertices at the same position, so the split vertices of a UV
/// seam still shade as one surface.
fn compute_smooth_normals(vertices: &mut [Vertex], indices: &[u32]) {
    use std::collections::HashMap;
    let key = |p: [f32; 3]| p.map(f32::to_bits);
    let mut sums: HashMap<[u32; 3], Vec3> = HashMap::new();
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(vertices[i as usize].position));
        let n = (b - a).cross(c - a);
        if !n.is_finite() {
            continue;
        }
        for &i in t {
            *sums.entry(key(vertices[i as usize].position)).or_default() += n;
        }
    }
    for v in vertices.iter_mut() {
        if Vec3::from(v.normal) == Vec3::ZERO {
            v.normal = sums.get(&key(v.position)).copied().unwrap_or(Vec3::ZERO).into();
        }
    }
}

struct MikkGeometry<'a> {
    vertices: &'a mut [Vertex],
    indices: &'a [u32],
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.indices[face * 3 + vert] as usize].position
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.indices[face * 3 + vert] as usize].normal
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.vertices[self.indices[face * 3 + vert] as usize].uv
    }
    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        if let Some(ts) = tangent_space {
            // Vertices are shared between faces; MikkTSpace gives a shared vertex the same
            // tangent from every face unless the faces differ in tangent space, which only
            // happens at vertices the file did not split (a mirrored UV seam). The last write
            // wins there, as it does in single-index glTF exports.
            self.vertices[self.indices[face * 3 + vert] as usize].tangent = ts.tangent_encoded();
        }
    }
}

/// MikkTSpace tangents, then a repair pass so that no vertex is left with a NaN, zero or
/// non-orthogonal tangent (degenerate triangles or UVs): the tangent is Gram-Schmidt
/// orthogonalised against the normal and falls back to any perpendicular direction.
fn compute_tangents(vertices: &mut [Vertex], indices: &[u32]) {
    let mut geometry = MikkGeometry { vertices, indices };
    // The error type has no variants: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut geometry);
    for v in vertices.iter_mut() {
        let n = Vec3::from(v.normal);
        let t = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
        let t = if t.is_finite() { t - n * n.dot(t) } else { Vec3::ZERO };
        let t = sane_unit(t, n.any_orthonormal_vector());
        let w = if v.tangent[3] < 0.0 { -1.0 } else { 1.0 };
        v.tangent = [t.x, t.y, t.z, w];
    }
}

/// Centres the mesh and scales it uniformly so its largest extent spans [-1, 1].
fn fit_unit_box(vertices: &mut [Vertex]) {
    let (lo, hi) = vertices.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), v| {
        let p = Vec3::from(v.position);
        (lo.min(p), hi.max(p))
    });
    let centre = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element();
    let scale = if extent > 0.0 && extent.is_finite() { 2.0 / extent } else { 1.0 };
    for v in vertices {
        v.position = ((Vec3::from(v.position) - centre) * scale).into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Mesh> {
        Mesh::from_obj_text(text, Path::new("test.obj"))
    }

    const QUAD_AND_PENTAGON: &str = "\
o first
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3 4/4
o second
v 2 0 0
v 3 0 0
v 3.5 0.5 0
v 3 1 0
v 2 1 0
vt 0 0
vt 1 0
vt 1 0.5
vt 1 1
vt 0 1
f 5/5 6/6 7/7 8/8 9/9
";

    #[test]
    fn quads_and_ngons_are_triangulated_into_parts() {
        let mesh = load(QUAD_AND_PENTAGON).unwrap();
        assert_eq!(mesh.triangle_count(), 2 + 3);
        assert_eq!(mesh.parts.len(), 2);
        assert_eq!(mesh.parts[0].indices, 0..6);
        assert_eq!(mesh.parts[1].indices, 6..15);
        assert!(mesh.has_uvs);
    }

    #[test]
    fn missing_normals_are_computed_smooth_and_unit() {
        let mesh = load(QUAD_AND_PENTAGON).unwrap();
        for v in &mesh.vertices {
            let n = Vec3::from(v.normal);
            assert!((n - Vec3::Z).length() < 1e-5, "{n}");
        }
        assert!(mesh.warnings.iter().any(|w| w.contains("normals")));
    }

    #[test]
    fn smooth_normals_weight_by_area_across_split_vertices() {
        // Two faces meeting at the shared edge (0,0,0)-(1,0,0): a large one in the xy plane and
        // a small one in the xz plane; the shared vertices are split by their UVs.
        let text = "v 0 0 0\nv 1 0 0\nv 0 4 0\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n\
                    f 1/1 2/2 3/3\nf 2/4 1/4 4/4\n";
        let mesh = load(text).unwrap();
        // Both copies of the shared vertex (1,0,0) get the same normal, leaning to +z (the
        // large face, area 2) far more than to -y (the small one, area 0.5).
        let shared: Vec<Vec3> = mesh
            .vertices
            .iter()
            .filter(|v| v.position[0] > 0.0 && v.position[1] < -0.9)
            .map(|v| Vec3::from(v.normal))
            .collect();
        assert!(shared.len() >= 2, "{shared:?}");
        for n in &shared {
            assert!((*n - shared[0]).length() < 1e-6);
            assert!(n.z > 0.9 && n.y < -0.1, "{n}");
            assert!((n.z / -n.y - 4.0).abs() < 1e-3, "area weighting: {n}");
        }
    }

    #[test]
    fn tangents_are_unit_and_orthogonal_to_normals() {
        let mesh = load(QUAD_AND_PENTAGON).unwrap();
        for v in &mesh.vertices {
            let t = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
            assert!((t.length() - 1.0).abs() < 1e-5);
            assert!(t.dot(Vec3::from(v.normal)).abs() < 1e-5);
            assert_eq!(v.tangent[3].abs(), 1.0);
            // u grows along +x in this file, so the tangent is +x.
            assert!((t - Vec3::X).length() < 1e-4, "{t}");
            // v grows along +y; the bitangent w * cross(N, T) must point there too.
            let b = v.tangent[3] * Vec3::from(v.normal).cross(t);
            assert!((b - Vec3::Y).length() < 1e-4, "{b}");
        }
    }

    #[test]
    fn v_is_flipped_once_for_the_gpu() {
        let mesh = load(QUAD_AND_PENTAGON).unwrap();
        // The file's vt (0,0) is the bottom-left corner of the image: row 0 is the top on the GPU.
        let v0 = mesh.vertices.iter().find(|v| v.position[0] < -0.99 && v.position[1] < -0.2).unwrap();
        assert_eq!(v0.uv, [0.0, 1.0]);
    }

    #[test]
    fn positions_fit_the_unit_box() {
        let mesh = load(QUAD_AND_PENTAGON).unwrap();
        let max = mesh.vertices.iter().map(|v| Vec3::from(v.position).abs().max_element()).fold(0.0, f32::max);
        assert!((max - 1.0).abs() < 1e-5, "{max}");
    }

    #[test]
    fn degenerate_triangles_and_uvs_give_no_nans() {
        let text = "v 0 0 0\nv 0 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 0 0\n\
                    f 1/1 2/1 3/1\nf 1/2 4/2 5/2\n";
        let mesh = load(text).unwrap();
        for v in &mesh.vertices {
            let all = v.position.iter().chain(&v.normal).chain(&v.uv).chain(&v.tangent);
            assert!(all.clone().all(|c| c.is_finite()), "{v:?}");
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn missing_uvs_are_reported() {
        let mesh = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert!(!mesh.has_uvs);
    }

    #[test]
    fn bad_obj_files_are_clear_errors() {
        for (text, needle) in [
            ("v 0 0 0\nv 1 0 0\nf 1 2 7\n", "test.obj"),
            ("v 0 zero 0\nf 1 1 1\n", "malformed"),
            ("# nothing here\n", "no faces"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
        ] {
            let err = format!("{:#}", load(text).unwrap_err());
            assert!(err.contains(needle), "{text:?} gave {err:?}");
            assert!(err.contains("test.obj"), "{err}");
        }
        let missing = format!("{:#}", Mesh::load(Path::new("/nonexistent/x.obj")).unwrap_err());
        assert!(missing.contains("/nonexistent/x.obj"), "{missing}");
    }

    #[test]
    fn a_missing_mtl_is_a_warning_not_an_error() {
        let mesh =
            load("mtllib nowhere.mtl\nusemtl stone\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n").unwrap();
        assert!(mesh.materials.is_empty());
        assert!(mesh.warnings.iter().any(|w| w.contains("nowhere.mtl")), "{:?}", mesh.warnings);
        assert_eq!(mesh.parts[0].material, None);
    }
}

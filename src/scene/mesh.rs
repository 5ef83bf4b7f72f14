//! Triangle meshes from OBJ files: triangulated, with smooth normals where the file has none,
//! MikkTSpace tangents, and positions scaled into the unit box the default camera frames.
//!
//! UV convention, handled here and nowhere else: OBJ (like OpenGL) puts v = 0 at the bottom of
//! an image, wgpu and `image` put row 0 at the top. Tangents are generated from the file's own
//! UVs, so the bitangent points towards +v (the image top), which is the OpenGL ("green up")
//! normal-map convention that common bakers write; then v is flipped once, `v' = 1 - v`, so the
//! GPU samples images exactly as they are stored, without flipping any texture.

use std::io::{BufRead, Read, Seek};
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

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
    /// `map_Pr`, the PBR extension's roughness map (Blender's OBJ export writes it).
    pub roughness: Option<PathBuf>,
}

/// A run of indices drawn with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPart {
    pub name: String,
    pub indices: Range<u32>,
    /// Index into [`Mesh::materials`], if the part names a material the MTL file defines; for a
    /// glTF model, into its materials (`gltf_model::GltfModel`).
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

/// The most bytes an OBJ file may have. Reading is streamed, but a file this large is already
/// beyond any mesh the caps below let through.
pub const MAX_OBJ_BYTES: u64 = 1 << 30;
/// The longest line an OBJ file may have (a polygon of about two million corners).
pub const MAX_OBJ_LINE_BYTES: u64 = 16 << 20;
/// The most triangles (after fan triangulation) an OBJ file may hold: 2²³ = 8 388 608, 1600
/// times the thesis' sphere, and 32 times fewer than the displacement's triangle budget
/// (`tess::TRIANGLE_BUDGET`), so even level 1 of the largest mesh fits it.
pub const MAX_OBJ_TRIANGLES: u64 = 1 << 23;
/// The most face statements (`f`, and `l`, which tobj parses alike): tobj keeps each one (about
/// 100 bytes) until its object ends, points and lines included.
pub const MAX_OBJ_FACES: u64 = 1 << 23;
/// The most `v`, `vt` and `vn` statements, each.
pub const MAX_OBJ_VERTICES: u64 = 1 << 24;
/// The most parts (objects, groups or material changes with faces): one draw call each.
pub const MAX_OBJ_PARTS: u64 = 1 << 16;
/// The most bytes of MTL text one OBJ file may load, over all its `mtllib` statements.
pub const MAX_MTL_BYTES: u64 = 4 << 20;

/// How many failed material libraries a mesh's warnings name; the rest are counted.
const MTL_PROBLEMS_NAMED: usize = 8;

/// What the pre-scan counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ObjCounts {
    pub bytes: u64,
    pub lines: u64,
    pub positions: u64,
    pub texcoords: u64,
    pub normals: u64,
    pub faces: u64,
    pub triangles: u64,
    pub parts: u64,
}

/// A streaming pass over OBJ text before tobj sees it: it counts what tobj would store and
/// refuses a file over the caps above while it holds only one line, and it refuses face
/// indices that tobj's arithmetic cannot take (a relative index before the first element,
/// which tobj wraps to a huge one, or an index past any count the caps allow). Lines and words
/// are split as tobj splits them (`BufRead::lines`, `str::split_whitespace`).
pub fn scan_obj(reader: &mut impl BufRead, path: &Path) -> Result<ObjCounts> {
    let name = path.display();
    let mut c = ObjCounts::default();
    let mut faces_in_part = 0u64;
    let mut line = Vec::new();
    while let Some(text) = c.next_line(reader, &mut line, path)? {
        let mut words = text.split_whitespace();
        let (counter, what) = match words.next() {
            Some("v") => (&mut c.positions, "vertex positions (v)"),
            Some("vt") => (&mut c.texcoords, "texture coordinates (vt)"),
            Some("vn") => (&mut c.normals, "normals (vn)"),
            Some("o" | "g" | "usemtl") => {
                if faces_in_part > 0 {
                    c.parts += 1;
                    faces_in_part = 0;
                }
                continue;
            }
            Some("f" | "l") => {
                c.count_face(words).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                faces_in_part += 1;
                continue;
            }
            _ => continue,
        };
        *counter += 1;
        if *counter > MAX_OBJ_VERTICES {
            bail!(
                "{name}: the OBJ file has more than {MAX_OBJ_VERTICES} {what} (at line {}), \
                 the most this tessera loads",
                c.lines
            );
        }
    }
    if faces_in_part > 0 {
        c.parts += 1;
    }
    if c.parts > MAX_OBJ_PARTS {
        bail!(
            "{name}: the OBJ file has {} parts (objects, groups or material changes), \
             more than the {MAX_OBJ_PARTS} this tessera draws",
            c.parts
        );
    }
    Ok(c)
}

impl ObjCounts {
    /// The next line as text, or `None` at the end; the file's and the line's length are
    /// checked while only this line is held.
    fn next_line<'l>(
        &mut self,
        reader: &mut impl BufRead,
        line: &'l mut Vec<u8>,
        path: &Path,
    ) -> Result<Option<&'l str>> {
        let name = path.display();
        line.clear();
        let n = reader
            .by_ref()
            .take(MAX_OBJ_LINE_BYTES + 1)
            .read_until(b'\n', line)
            .with_context(|| format!("{name}: cannot read OBJ file"))?;
        if n == 0 {
            return Ok(None);
        }
        self.bytes += n as u64;
        self.lines += 1;
        if self.bytes > MAX_OBJ_BYTES {
            bail!("{name}: the OBJ file is larger than {MAX_OBJ_BYTES} bytes, the most this tessera reads");
        }
        if line.len() as u64 > MAX_OBJ_LINE_BYTES {
            bail!("{name}: line {} is longer than {MAX_OBJ_LINE_BYTES} bytes, the most this tessera reads", self.lines);
        }
        let text = std::str::from_utf8(line)
            .map_err(|_| anyhow::anyhow!("{name}: cannot read OBJ file: stream did not contain valid UTF-8"))?;
        Ok(Some(text))
    }

    /// Counts a face (or line) statement's corners, checking each index and the caps.
    fn count_face<'w>(&mut self, words: impl Iterator<Item = &'w str>) -> std::result::Result<(), String> {
        let mut corners = 0u64;
        for word in words {
            corners += 1;
            check_face_word(word, self).map_err(|e| format!("line {}: {e}", self.lines))?;
        }
        self.faces += 1;
        self.triangles += corners.saturating_sub(2);
        if self.triangles > MAX_OBJ_TRIANGLES {
            return Err(format!(
                "the OBJ file has more than {MAX_OBJ_TRIANGLES} triangles (at line {}), the most this tessera loads",
                self.lines
            ));
        }
        if self.faces > MAX_OBJ_FACES {
            return Err(format!(
                "the OBJ file has more than {MAX_OBJ_FACES} faces (at line {}), the most this tessera loads",
                self.lines
            ));
        }
        Ok(())
    }
}

/// One corner of a face statement, `v`, `v/vt`, `v//vn` or `v/vt/vn`, against the counts so far.
/// Parts that are not numbers, or a fourth part, are left to tobj, which refuses them.
fn check_face_word(word: &str, c: &ObjCounts) -> std::result::Result<(), String> {
    let kinds = [("vertex", c.positions), ("texture coordinate", c.texcoords), ("normal", c.normals)];
    for (part, (kind, count)) in word.split('/').zip(kinds) {
        let Ok(i) = part.parse::<i64>() else { continue };
        if i < 0 && i.unsigned_abs() > count {
            return Err(format!("relative {kind} index {i} reaches before the first {kind} ({count} so far)"));
        }
        if i > 0 && i.unsigned_abs() > MAX_OBJ_VERTICES {
            return Err(format!("{kind} index {i} is out of range"));
        }
    }
    Ok(())
}

/// What tobj's MTL parser cannot take without panicking, refused before it sees the text: a
/// colour statement (`Ka`, `Kd`, `Ks`, `Ke`) with fewer than three words, which tobj unwraps
/// into an array of three (tobj 4.0.5, `parse_float3`). Lines and words are split as tobj splits
/// them; a line that is not UTF-8 is left to tobj, which refuses it.
fn check_mtl(text: &[u8]) -> std::result::Result<(), String> {
    for (n, line) in text.split(|&b| b == b'\n').enumerate() {
        let Ok(line) = std::str::from_utf8(line) else { return Ok(()) };
        let mut words = line.split_whitespace();
        if let Some(word @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            return Err(format!("line {}: {word} needs three numbers", n + 1));
        }
    }
    Ok(())
}

/// Reads the MTL files an OBJ names: given the MTL's full path and a byte limit, the file's
/// bytes, of which reading more than `limit` is pointless (the caller refuses them). Keeps the
/// MTL files of one OBJ within [`MAX_MTL_BYTES`] together.
pub type MtlReader<'a> = dyn Fn(&Path, u64) -> std::io::Result<Vec<u8>> + 'a;

/// Reads an MTL file from disk, at most `limit` bytes and one beyond (to tell that it is over).
pub fn read_mtl_file(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    Ok(bytes)
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Loads an OBJ file and the MTL files it names beside it. The file is scanned first
    /// ([`scan_obj`]) and parsed in a second pass, so a file over the caps is refused while
    /// one line of it is in memory.
    pub fn load(path: &Path) -> Result<Self> {
        let cannot = || format!("{}: cannot read OBJ file", path.display());
        let file = std::fs::File::open(path).with_context(cannot)?;
        let mut reader = std::io::BufReader::new(file);
        let counts = scan_obj(&mut reader, path)?;
        reader.rewind().with_context(cannot)?;
        // What was scanned is all that is parsed, even if the file grew in between.
        let mut reader = reader.take(counts.bytes);
        Self::parse_obj(&mut reader, path, &read_mtl_file)
    }

    /// Parses OBJ text; `path` names the file in messages and anchors relative MTL paths, which
    /// are read from disk.
    pub fn from_obj_text(text: &str, path: &Path) -> Result<Self> {
        Self::from_obj_with_mtl(text, path, &read_mtl_file)
    }

    /// Parses OBJ text whose MTL files come from `mtl` (given the MTL's full path: the OBJ's
    /// folder joined with the `mtllib` name). This is [`Mesh::load`] without the file.
    pub fn from_obj_with_mtl(text: &str, path: &Path, mtl: &MtlReader<'_>) -> Result<Self> {
        scan_obj(&mut text.as_bytes(), path)?;
        Self::parse_obj(&mut text.as_bytes(), path, mtl)
    }

    fn parse_obj(reader: &mut impl BufRead, path: &Path, mtl: &MtlReader<'_>) -> Result<Self> {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let (models, materials, mut warnings) = load_obj_and_mtls(reader, path, mtl)?;
        let materials = materials.iter().map(|m| mtl_material(m, &dir, &mut warnings)).collect();
        Self::from_models(path, &models, materials, warnings)
    }

    /// The mesh of tobj's models, with the materials their parts may name.
    fn from_models(
        path: &Path,
        models: &[tobj::Model],
        materials: Vec<MtlMaterial>,
        warnings: Vec<String>,
    ) -> Result<Self> {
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
        for model in models.iter().filter(|m| !m.mesh.indices.is_empty()) {
            any_missing_normals |= !mesh.append_model(model, path)?;
        }
        if mesh.indices.is_empty() {
            bail!("{}: the OBJ file has no faces", path.display());
        }
        mesh.finish(any_missing_normals);
        for w in &mesh.warnings {
            log::warn!("{}: {w}", path.display());
        }
        Ok(mesh)
    }

    /// Appends one tobj model as a part; returns whether it had normals.
    fn append_model(&mut self, model: &tobj::Model, path: &Path) -> Result<bool> {
        let m = &model.mesh;
        let count = m.positions.len() / 3;
        let base = self.vertices.len() as u32;
        let has_normals = m.normals.len() == m.positions.len();
        let has_uvs = m.texcoords.len() / 2 == count;
        self.has_uvs &= has_uvs;
        for i in 0..count {
            let p = [m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]];
            if p.iter().any(|c| !c.is_finite()) {
                bail!("{}: vertex {} has a non-finite position", path.display(), i + 1);
            }
            let n = if has_normals { [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]] } else { [0.0; 3] };
            // Still the file's convention (v up) until tangents exist; flipped in `finish`.
            let uv = if has_uvs { [m.texcoords[2 * i], m.texcoords[2 * i + 1]] } else { [0.0; 2] };
            let uv = if uv.iter().all(|c| c.is_finite()) { uv } else { [0.0; 2] };
            self.vertices.push(Vertex { position: p, normal: n, uv, tangent: [0.0; 4] });
        }
        let start = self.indices.len() as u32;
        for &i in &m.indices {
            if i as usize >= count {
                bail!("{}: face index {} is out of range", path.display(), i + 1);
            }
            self.indices.push(base + i);
        }
        let material = m.material_id.filter(|&id| id < self.materials.len());
        self.parts.push(MeshPart { name: model.name.clone(), indices: start..self.indices.len() as u32, material });
        Ok(has_normals)
    }

    /// Normals (computed where missing, made unit), tangents from the file's UVs, then the one
    /// v flip, and the fit into the unit box.
    pub(super) fn finish(&mut self, any_missing_normals: bool) {
        if any_missing_normals {
            self.warnings.push("some vertices have no normals; computed smooth, area-weighted normals".into());
            compute_smooth_normals(&mut self.vertices, &self.indices);
        }
        for v in &mut self.vertices {
            v.normal = sane_unit(Vec3::from(v.normal), Vec3::Y).into();
        }
        if !self.has_uvs {
            self.warnings.push("the model has no texture coordinates".into());
        }
        compute_tangents(&mut self.vertices, &self.indices);
        for v in &mut self.vertices {
            v.uv[1] = 1.0 - v.uv[1];
        }
        fit_unit_box(&mut self.vertices);
    }
}

/// tobj's models and materials, and the warnings of the material libraries that could not be
/// read. Their bytes are capped ([`MAX_MTL_BYTES`] in all), and the first few failures named.
fn load_obj_and_mtls(
    reader: &mut impl BufRead,
    path: &Path,
    mtl: &MtlReader<'_>,
) -> Result<(Vec<tobj::Model>, Vec<tobj::Material>, Vec<String>)> {
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    // Which material libraries failed, the first few by name (an OBJ may name thousands).
    let mtl_problems = std::cell::RefCell::new((Vec::new(), 0usize));
    let mtl_left = std::cell::Cell::new(MAX_MTL_BYTES);
    let (models, materials) = tobj::load_obj_buf(reader, &options, |name| {
        let full = dir.join(name);
        let parsed = read_capped_mtl(&full, mtl, &mtl_left)
            .and_then(|bytes| tobj::load_mtl_buf(&mut bytes.as_slice()).map_err(|e| e.to_string()));
        parsed.map_err(|e| {
            let mut problems = mtl_problems.borrow_mut();
            if problems.0.len() < MTL_PROBLEMS_NAMED {
                problems.0.push(format!("{}: {e}", full.display()));
            }
            problems.1 += 1;
            tobj::LoadError::OpenFileFailed
        })
    })
    .map_err(|e| anyhow::anyhow!("{}: malformed OBJ: {e}", path.display()))?;
    let (named, failed) = mtl_problems.into_inner();
    // tobj keeps the materials of the libraries that loaded; only when none did is the result
    // an error, and every part takes the default material.
    let (materials, consequence) = match materials {
        Ok(m) => (m, "its materials are missing"),
        Err(_) => (Vec::new(), "using the default material"),
    };
    let mut warnings: Vec<String> = named.iter().map(|p| format!("material library {p}; {consequence}")).collect();
    if failed > named.len() {
        warnings.push(format!("{} more material libraries could not be read", failed - named.len()));
    }
    Ok((models, materials, warnings))
}

/// One material library's bytes, read within what is `left` of the libraries' byte budget and
/// checked ([`check_mtl`]).
fn read_capped_mtl(full: &Path, mtl: &MtlReader<'_>, left: &std::cell::Cell<u64>) -> Result<Vec<u8>, String> {
    let over = || format!("more than {MAX_MTL_BYTES} bytes of material libraries; not read");
    let budget = left.get();
    if budget == 0 {
        return Err(over());
    }
    match mtl(full, budget) {
        Ok(bytes) if bytes.len() as u64 > budget => Err(over()),
        Ok(bytes) => {
            left.set(budget - bytes.len() as u64);
            check_mtl(&bytes).map(|()| bytes)
        }
        Err(e) => Err(e.to_string()),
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
        roughness: found("roughness", mtl_map(m.unknown_param.get("map_Pr"), dir)),
    }
}

/// A unit vector from `v`, or `fallback` where `v` is zero or not finite (degenerate input).
/// Scaled by its largest component first: squaring a tiny vector's components lands among
/// f32's subnormals, whose few bits leave the result visibly off unit length.
pub(super) fn sane_unit(v: Vec3, fallback: Vec3) -> Vec3 {
    let largest = v.abs().max_element();
    if !(largest.is_finite() && largest > 0.0) {
        return fallback;
    }
    let n = (v / largest).normalize_or_zero();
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

/// Centres the mesh and scales it uniformly so its largest extent spans [-1, 1]. Worked out in
/// f64: with coordinates near f32's largest, the f32 sum of the bounds (for the centre) or
/// their difference (the extent) would overflow and leave positions infinite.
fn fit_unit_box(vertices: &mut [Vertex]) {
    let (lo, hi) = vertices.iter().fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), v| {
        let p = Vec3::from(v.position).as_dvec3();
        (lo.min(p), hi.max(p))
    });
    let centre = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element();
    let scale = if extent > 0.0 && extent.is_finite() { 2.0 / extent } else { 1.0 };
    for v in vertices {
        v.position = ((Vec3::from(v.position).as_dvec3() - centre) * scale).as_vec3().into();
    }
}

#[cfg(test)]
mod tests;

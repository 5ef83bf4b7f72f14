//! glTF 2.0 models (`.gltf` with its buffers and images beside it, or one `.glb`): every
//! triangle primitive of every node of the file's scene, node transforms applied, becomes a part
//! of one [`Mesh`]; each primitive's metallic-roughness material becomes tessera's maps.
//!
//! Buffers and images are resolved here, not by the `gltf` crate's importer: a URI that leaves
//! the file's folder is refused before any file is read, and every accessor is checked against
//! its buffer before the crate's reader (which indexes without checking) sees it.
//!
//! UVs: glTF puts v = 0 at the top of an image, as the GPU does; they are turned to OBJ's
//! convention on read so that [`Mesh::finish`] treats both formats alike (MikkTSpace tangents
//! from v-up UVs, then the one flip back). A glTF normal map's green points up the image, which
//! is tessera's (OpenGL's) convention, and the file's own tangents use it too.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use glam::{Mat3, Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};

use super::material::{DecodedMaps, MapOverrides, Material, load_map, load_normal_map};
use super::mesh::{MAX_OBJ_TRIANGLES, MAX_OBJ_VERTICES, Mesh, MeshPart, Vertex, sane_unit};
use crate::texture::{MapKind, TextureData, linear_to_srgb, srgb_to_linear};

/// The most bytes a `.gltf`/`.glb` file, or one buffer file beside it, may have.
pub const MAX_GLTF_BYTES: u64 = 1 << 30;

/// Required extensions that change only how a surface looks: a file requiring one still
/// loads, drawn without it, with a warning. Any other required extension (compressed geometry,
/// other image formats) changes what the data means, and the file is refused.
const LOOK_ONLY_EXTENSIONS: &[&str] = &[
    "KHR_materials_clearcoat",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
    "KHR_texture_transform",
    "KHR_lights_punctual",
];

/// Whether `path` names a glTF file (`.gltf` or `.glb`, any case).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A glTF file's mesh, and the materials its parts name: `MeshPart::material` indexes
/// `materials` (`None`: the primitive has no material).
pub struct GltfModel {
    pub mesh: Mesh,
    pub materials: Vec<Material>,
}

/// Loads a glTF file. With `materials` (the single-map overrides to apply to each), the
/// materials the parts use are decoded; without, none are and every part's material is `None`.
pub fn load(path: &Path, materials: Option<&MapOverrides>) -> Result<GltfModel> {
    from_bytes(&read_capped(path, "glTF file")?, path, materials)
}

/// [`load`] of a file's bytes already in memory; `path` names the file in messages and anchors
/// its URIs, whose files are read from disk.
pub fn from_bytes(bytes: &[u8], path: &Path, materials: Option<&MapOverrides>) -> Result<GltfModel> {
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| anyhow!("{}: not a readable glTF file: {e}", path.display()))?;
    let mut warnings = Vec::new();
    let file = GltfFile::open(path, gltf, &mut warnings)?;
    warnings.extend(file.unsupported_parts());
    let (mut mesh, used) = file.mesh(warnings)?;
    let Some(overrides) = materials else {
        mesh.parts.iter_mut().for_each(|p| p.material = None);
        return Ok(GltfModel { mesh, materials: Vec::new() });
    };
    let mut images = HashMap::new();
    let materials = used
        .iter()
        .map(|&index| {
            file.material(file.document.materials().nth(index).expect("validated index"), overrides, &mut images)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(GltfModel { mesh, materials })
}

fn read_capped(path: &Path, what: &str) -> Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| anyhow!("{}: cannot read {what}: {e}", path.display()))?;
    let mut bytes = Vec::new();
    file.take(MAX_GLTF_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| anyhow!("{}: cannot read {what}: {e}", path.display()))?;
    if bytes.len() as u64 > MAX_GLTF_BYTES {
        bail!("{}: the {what} is larger than the {} MiB tessera reads", path.display(), MAX_GLTF_BYTES >> 20);
    }
    Ok(bytes)
}

/// What a buffer's or an image's URI holds: bytes decoded from a data URI, or a file inside the
/// glTF's folder, not yet read.
enum Resolved {
    Bytes(Vec<u8>),
    File(PathBuf),
}

/// Where an image's bytes are.
enum ImageSource {
    Uri(Resolved),
    /// A buffer view, by index.
    View(usize),
}

/// A validated document with every buffer in memory.
struct GltfFile<'p> {
    path: &'p Path,
    document: gltf::Document,
    buffers: Vec<Vec<u8>>,
    images: Vec<ImageSource>,
}

impl<'p> GltfFile<'p> {
    /// Validates the document, then resolves every URI (each must stay inside the file's folder)
    /// before it reads the buffer files.
    fn open(path: &'p Path, gltf: gltf::Gltf, warnings: &mut Vec<String>) -> Result<Self> {
        let gltf::Gltf { document, mut blob } = gltf;
        let mut json = document.into_json();
        // The crate's validation refuses every required extension; those that change only the
        // look are drawn without, and named among the used ones below.
        if let Some(ext) = json.extensions_required.iter().find(|e| !LOOK_ONLY_EXTENSIONS.contains(&e.as_str())) {
            bail!("{}: the file requires the extension {ext}, which tessera cannot read", path.display());
        }
        json.extensions_required.clear();
        if !json.extensions_used.is_empty() {
            warnings.push(format!("extensions not drawn with: {}", json.extensions_used.join(", ")));
        }
        check_before_validation(path, &json)?;
        let document = gltf::Document::from_json(json).map_err(|e| invalid(path, e))?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let buffer_sources = document
            .buffers()
            .map(|b| match b.source() {
                gltf::buffer::Source::Bin => Ok(None),
                gltf::buffer::Source::Uri(uri) => {
                    resolve_uri(path, &dir, uri, &format!("buffers[{}]", b.index())).map(Some)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let images = document
            .images()
            .map(|i| match i.source() {
                gltf::image::Source::View { view, .. } => Ok(ImageSource::View(view.index())),
                gltf::image::Source::Uri { uri, .. } => {
                    resolve_uri(path, &dir, uri, &format!("images[{}]", i.index())).map(ImageSource::Uri)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let mut buffers = Vec::with_capacity(buffer_sources.len());
        for (buffer, source) in document.buffers().zip(buffer_sources) {
            let part = format!("buffers[{}]", buffer.index());
            let data = match source {
                None => blob.take().ok_or_else(|| {
                    anyhow!("{}: {part} is the GLB's binary chunk, which the file does not have", path.display())
                })?,
                Some(Resolved::Bytes(b)) => b,
                Some(Resolved::File(p)) => read_capped(&p, "buffer file")?,
            };
            if data.len() < buffer.length() {
                bail!(
                    "{}: {part} holds {} bytes, fewer than its byteLength of {}",
                    path.display(),
                    data.len(),
                    buffer.length()
                );
            }
            buffers.push(data);
        }
        Ok(Self { path, document, buffers, images })
    }

    /// Warnings for what the file has that tessera does not draw: skins, morph targets,
    /// animations.
    fn unsupported_parts(&self) -> Vec<String> {
        let mut out = Vec::new();
        let skins = self.document.skins().count();
        if skins > 0 {
            out.push(format!("{skins} skin(s): drawn in the bind pose"));
        }
        let morphed: Vec<String> = self
            .document
            .meshes()
            .filter(|m| m.primitives().any(|p| p.morph_targets().next().is_some()))
            .map(|m| format!("meshes[{}]", m.index()))
            .collect();
        if !morphed.is_empty() {
            out.push(format!("morph targets on {}: drawn without them", morphed.join(", ")));
        }
        let animations = self.document.animations().count();
        if animations > 0 {
            out.push(format!("{animations} animation(s): not played"));
        }
        out
    }
}

/// What the `gltf` crate would panic on rather than report (both found by the fuzzer): its
/// validation reads each primitive's POSITION accessor by index before checking the index, and
/// an image's source unwraps a `mimeType` (beside a `bufferView`) or a `uri` (without one)
/// that validation does not require.
fn check_before_validation(path: &Path, json: &gltf::json::Root) -> Result<()> {
    for (i, image) in json.images.iter().enumerate() {
        match (&image.buffer_view, &image.mime_type, &image.uri) {
            (Some(_), None, _) => bail!("{}: images[{i}]: a bufferView image without a mimeType", path.display()),
            (None, _, None) => bail!("{}: images[{i}]: neither a uri nor a bufferView", path.display()),
            _ => {}
        }
    }
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) = primitive.attributes.get(&Checked::Valid(Semantic::Positions))
                && index.value() >= json.accessors.len()
            {
                bail!(
                    "{}: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: index {} out of bounds ({} accessors)",
                    path.display(),
                    index.value(),
                    json.accessors.len()
                );
            }
        }
    }
    Ok(())
}

/// One line for a document the `gltf` crate's validation refused: the first problem's JSON path.
fn invalid(path: &Path, e: gltf::Error) -> anyhow::Error {
    match e {
        gltf::Error::Validation(errors) if !errors.is_empty() => {
            let (at, what) = &errors[0];
            let more = match errors.len() {
                1 => String::new(),
                n => format!(" (and {} more problems)", n - 1),
            };
            anyhow!("{}: {at}: {}{more}", path.display(), what.to_string().to_lowercase())
        }
        e => anyhow!("{}: not a valid glTF file: {e}", path.display()),
    }
}

/// A buffer's or image's URI: a base64 data URI, decoded, or a relative path that must stay
/// inside `dir` (checked on the path's words, then on the real path, so a link out is refused
/// too); nothing is read here.
fn resolve_uri(path: &Path, dir: &Path, uri: &str, part: &str) -> Result<Resolved> {
    let at = || format!("{}: {part}", path.display());
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, data) = rest.split_once(',').ok_or_else(|| anyhow!("{}: a data URI without a comma", at()))?;
        if !header.ends_with(";base64") {
            bail!("{}: a data URI that is not base64 (data:{header}); tessera reads base64 data URIs only", at());
        }
        use base64::Engine as _;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| anyhow!("{}: the data URI is not valid base64: {e}", at()))?;
        return Ok(Resolved::Bytes(bytes));
    }
    let outside = || anyhow!("{}: the URI {uri} points outside the file's folder; refused, not read", at());
    if uri.split('/').next().is_some_and(|first| first.contains(':')) {
        bail!("{}: the URI {uri} is not a relative file path; tessera reads only files beside the glTF", at());
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| anyhow!("{}: the URI {uri} is not UTF-8 once its %-escapes are decoded", at()))?;
    let relative = Path::new(decoded.as_ref());
    let mut depth = 0usize;
    for c in relative.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => depth = depth.checked_sub(1).ok_or_else(outside)?,
            Component::RootDir | Component::Prefix(_) => return Err(outside()),
        }
    }
    let full = dir.join(relative);
    let real = full.canonicalize().map_err(|_| anyhow!("{}: {} does not exist", at(), full.display()))?;
    let real_dir = dir.canonicalize().map_err(|e| anyhow!("{}: cannot read its folder: {e}", at()))?;
    if !real.starts_with(&real_dir) {
        return Err(outside());
    }
    if !real.is_file() {
        bail!("{}: {} is not a file", at(), full.display());
    }
    Ok(Resolved::File(full))
}

/// What the mesh walk gathers, node by node.
#[derive(Default)]
struct MeshBuilder {
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    parts: Vec<MeshPart>,
    /// The file's own tangents, per vertex, kept through MikkTSpace.
    given_tangents: Vec<Option<[f32; 4]>>,
    /// The glTF materials the parts use, in order of first use.
    used_materials: Vec<usize>,
    has_uvs: bool,
    any_missing_normals: bool,
}

impl GltfFile<'_> {
    /// The scene's nodes, depth first, each with its world transform. The file's default scene,
    /// else its first, else every node that is no node's child.
    fn nodes(&self) -> Result<Vec<(gltf::Node<'_>, Mat4)>> {
        let doc = &self.document;
        let roots: Vec<gltf::Node<'_>> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => {
                let children: std::collections::HashSet<usize> =
                    doc.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
                doc.nodes().filter(|n| !children.contains(&n.index())).collect()
            }
        };
        let mut seen = vec![false; doc.nodes().count()];
        let mut stack: Vec<(gltf::Node<'_>, Mat4)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY)).collect();
        let mut out = Vec::new();
        while let Some((node, parent)) = stack.pop() {
            if std::mem::replace(&mut seen[node.index()], true) {
                bail!(
                    "{}: nodes[{}] is reached twice in the node tree (a cycle, or a node with two parents)",
                    self.path.display(),
                    node.index()
                );
            }
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            stack.extend(node.children().collect::<Vec<_>>().into_iter().rev().map(|c| (c, world)));
            out.push((node, world));
        }
        Ok(out)
    }

    /// The mesh of every triangle primitive the scene's nodes hold, and the glTF materials its
    /// parts use (each part's `material` indexes that list).
    fn mesh(&self, mut warnings: Vec<String>) -> Result<(Mesh, Vec<usize>)> {
        let mut b = MeshBuilder { has_uvs: true, ..Default::default() };
        for (node, world) in self.nodes()? {
            let Some(mesh) = node.mesh() else { continue };
            for primitive in mesh.primitives() {
                self.append_primitive(&mut b, &node, &mesh, &primitive, world, &mut warnings)?;
            }
        }
        if b.indices.is_empty() {
            bail!("{}: the glTF scene has no triangles", self.path.display());
        }
        let mut mesh = Mesh {
            source: self.path.to_path_buf(),
            vertices: b.vertices,
            indices: b.indices,
            parts: b.parts,
            materials: Vec::new(),
            has_uvs: b.has_uvs,
            warnings,
        };
        mesh.finish(b.any_missing_normals);
        for (v, given) in mesh.vertices.iter_mut().zip(&b.given_tangents) {
            if let Some(t) = given {
                // Made unit and orthogonal to the final normal; MikkTSpace's where the file's
                // is degenerate.
                let n = Vec3::from(v.normal);
                let t3 = sane_unit(Vec3::new(t[0], t[1], t[2]), Vec3::ZERO);
                let t3 = sane_unit(t3 - n * n.dot(t3), Vec3::ZERO);
                if t3 != Vec3::ZERO {
                    v.tangent = [t3.x, t3.y, t3.z, if t[3] < 0.0 { -1.0 } else { 1.0 }];
                }
            }
        }
        for w in &mesh.warnings {
            log::warn!("{}: {w}", self.path.display());
        }
        Ok((mesh, b.used_materials))
    }
}

/// A primitive's attributes, checked and read.
struct PrimitiveData {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    tangents: Option<Vec<[f32; 4]>>,
    uvs: Option<Vec<[f32; 2]>>,
    /// Triangle list indices into `positions`.
    triangles: Vec<u32>,
}

impl GltfFile<'_> {
    fn append_primitive(
        &self,
        b: &mut MeshBuilder,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
        primitive: &gltf::Primitive<'_>,
        world: Mat4,
        warnings: &mut Vec<String>,
    ) -> Result<()> {
        let part = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        use gltf::mesh::Mode;
        if !matches!(primitive.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            warnings.push(format!("{part}: {:?}, not triangles: not drawn", primitive.mode()));
            return Ok(());
        }
        let data = self.read_primitive(primitive, &part, b)?;
        let base = b.vertices.len() as u32;
        let linear = Mat3::from_mat4(world);
        let normal_matrix = linear.inverse().transpose();
        let mirrored = linear.determinant() < 0.0;
        for (i, p) in data.positions.iter().enumerate() {
            let position = world.transform_point3(Vec3::from(*p));
            if !position.is_finite() {
                bail!(
                    "{}: {part}: vertex {i} has a non-finite position (after its node's transform)",
                    self.path.display()
                );
            }
            let normal = data.normals.as_ref().map_or(Vec3::ZERO, |n| normal_matrix * Vec3::from(n[i]));
            let uv = data.uvs.as_ref().map_or([0.0; 2], |uv| [uv[i][0], 1.0 - uv[i][1]]);
            let uv = if uv.iter().all(|c| c.is_finite()) { uv } else { [0.0; 2] };
            b.vertices.push(Vertex { position: position.into(), normal: normal.into(), uv, tangent: [0.0; 4] });
            b.given_tangents.push(data.tangents.as_ref().map(|t| {
                let [x, y, z, w] = t[i];
                let t3 = linear * Vec3::new(x, y, z);
                [t3.x, t3.y, t3.z, if mirrored { -w } else { w }]
            }));
        }
        let start = b.indices.len() as u32;
        for t in data.triangles.chunks_exact(3) {
            let t = if mirrored { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] };
            b.indices.extend(t.map(|i| base + i));
        }
        b.any_missing_normals |= data.normals.is_none();
        b.has_uvs &= data.uvs.is_some();
        let material = primitive.material().index().map(|m| match b.used_materials.iter().position(|&u| u == m) {
            Some(i) => i,
            None => {
                b.used_materials.push(m);
                b.used_materials.len() - 1
            }
        });
        let name = [node.name(), mesh.name()].into_iter().flatten().next().map_or_else(|| part.clone(), str::to_string);
        b.parts.push(MeshPart { name, indices: start..b.indices.len() as u32, material });
        Ok(())
    }

    /// Checks each accessor's type and range, and the caps, then reads the attributes.
    fn read_primitive(&self, primitive: &gltf::Primitive<'_>, part: &str, b: &MeshBuilder) -> Result<PrimitiveData> {
        use gltf::Semantic;
        let fail = |what: String| anyhow!("{}: {part}: {what}", self.path.display());
        let positions = primitive.get(&Semantic::Positions).ok_or_else(|| fail("no POSITION attribute".into()))?;
        let count = positions.count();
        self.check_accessor(&positions, "POSITION", &[DataType::F32], Dimensions::Vec3)?;
        let optional = |semantic: Semantic, name: &str, types: &[DataType], dims: Dimensions| -> Result<Option<()>> {
            let Some(a) = primitive.get(&semantic) else { return Ok(None) };
            self.check_accessor(&a, name, types, dims)?;
            if a.count() != count {
                return Err(fail(format!("{name} has {} elements, POSITION {count}", a.count())));
            }
            Ok(Some(()))
        };
        let has_normals = optional(Semantic::Normals, "NORMAL", &[DataType::F32], Dimensions::Vec3)?.is_some();
        let has_tangents = optional(Semantic::Tangents, "TANGENT", &[DataType::F32], Dimensions::Vec4)?.is_some();
        let uv_types = [DataType::F32, DataType::U8, DataType::U16];
        let has_uvs = optional(Semantic::TexCoords(0), "TEXCOORD_0", &uv_types, Dimensions::Vec2)?.is_some();
        let index_count = match primitive.indices() {
            Some(a) => {
                self.check_accessor(&a, "indices", &[DataType::U8, DataType::U16, DataType::U32], Dimensions::Scalar)?;
                a.count()
            }
            None => count,
        };
        let triangles = match primitive.mode() {
            gltf::mesh::Mode::Triangles => index_count / 3,
            _ => index_count.saturating_sub(2),
        };
        if (b.vertices.len() + count) as u64 > MAX_OBJ_VERTICES
            || (b.indices.len() / 3 + triangles) as u64 > MAX_OBJ_TRIANGLES
        {
            return Err(fail(format!(
                "the scene passes {MAX_OBJ_VERTICES} vertices or {MAX_OBJ_TRIANGLES} triangles, the most tessera loads"
            )));
        }
        let reader = primitive.reader(|buffer| self.buffers.get(buffer.index()).map(Vec::as_slice));
        let read_fail = || fail("an attribute cannot be read from its buffer".into());
        let positions: Vec<[f32; 3]> = reader.read_positions().ok_or_else(read_fail)?.collect();
        let normals = has_normals.then(|| reader.read_normals().map(Iterator::collect)).flatten();
        let tangents = has_tangents.then(|| reader.read_tangents().map(Iterator::collect)).flatten();
        let uvs = has_uvs.then(|| reader.read_tex_coords(0).map(|t| t.into_f32().collect())).flatten();
        let order: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if let Some((i, bad)) = order.iter().enumerate().find(|(_, v)| **v as usize >= count) {
            return Err(fail(format!("index {i} is {bad}, out of range for {count} vertices")));
        }
        let triangles = triangle_list(primitive.mode(), &order).map_err(fail)?;
        Ok(PrimitiveData { positions, normals, tangents, uvs, triangles })
    }

    /// An accessor the reader may be given: a type tessera reads, dense, its elements inside
    /// its buffer view and the view inside its buffer.
    fn check_accessor(&self, a: &gltf::Accessor<'_>, what: &str, types: &[DataType], dims: Dimensions) -> Result<()> {
        let name = format!("{}: accessors[{}] ({what})", self.path.display(), a.index());
        if !types.contains(&a.data_type()) || a.dimensions() != dims {
            let wanted: Vec<String> = types.iter().map(|&t| type_name(t, dims)).collect();
            bail!("{name}: {}, where tessera reads {}", type_name(a.data_type(), a.dimensions()), wanted.join(" or "));
        }
        if a.sparse().is_some() {
            bail!("{name}: a sparse accessor, which tessera does not read");
        }
        let Some(view) = a.view() else { bail!("{name}: no bufferView") };
        if a.count() == 0 {
            bail!("{name}: no elements");
        }
        let element = a.size();
        let stride = view.stride().unwrap_or(element);
        if stride < element {
            bail!("{name}: a byteStride of {stride}, less than one element ({element} bytes)");
        }
        let end = stride
            .checked_mul(a.count() - 1)
            .and_then(|s| s.checked_add(a.offset()))
            .and_then(|s| s.checked_add(element));
        match end {
            Some(end) if end <= view.length() => {}
            _ => bail!(
                "{name}: out of range: {} elements from byte {} pass the end of bufferViews[{}] ({} bytes)",
                a.count(),
                a.offset(),
                view.index(),
                view.length()
            ),
        }
        let buffer = &self.buffers[view.buffer().index()];
        if view.offset().checked_add(view.length()).is_none_or(|end| end > buffer.len()) {
            bail!(
                "{name}: bufferViews[{}] (bytes {} to {}) is out of range of buffers[{}] ({} bytes)",
                view.index(),
                view.offset(),
                view.offset().saturating_add(view.length()),
                view.buffer().index(),
                buffer.len()
            );
        }
        Ok(())
    }
}

/// An accessor's type as the specification writes it: `5126 (float) VEC3`.
fn type_name(t: DataType, dims: Dimensions) -> String {
    let component = match t {
        DataType::I8 => "5120 (byte)",
        DataType::U8 => "5121 (unsigned byte)",
        DataType::I16 => "5122 (short)",
        DataType::U16 => "5123 (unsigned short)",
        DataType::U32 => "5125 (unsigned int)",
        DataType::F32 => "5126 (float)",
    };
    format!("{component} {}", format!("{dims:?}").to_uppercase())
}

/// A triangle list from a primitive's vertex order, strips and fans unrolled as the
/// specification's section 3.7.2.1 orders their corners.
fn triangle_list(mode: gltf::mesh::Mode, order: &[u32]) -> std::result::Result<Vec<u32>, String> {
    use gltf::mesh::Mode;
    Ok(match mode {
        Mode::Triangles => {
            if !order.len().is_multiple_of(3) {
                return Err(format!("{} indices, not a whole number of triangles", order.len()));
            }
            order.to_vec()
        }
        Mode::TriangleStrip => (0..order.len().saturating_sub(2))
            .flat_map(|i| [order[i], order[i + 1 + i % 2], order[i + 2 - i % 2]])
            .collect(),
        _ => (1..order.len().saturating_sub(1)).flat_map(|i| [order[i], order[i + 1], order[0]]).collect(),
    })
}

/// Every level of a colour map times a linear factor per channel (alpha stays): a glTF colour
/// factor multiplies linear colour.
fn scale_color(map: &mut TextureData, factor: [f32; 3]) {
    if factor == [1.0; 3] {
        return;
    }
    let table: Vec<[u8; 3]> = (0..=255u8).map(|c| factor.map(|f| linear_to_srgb(srgb_to_linear(c) * f))).collect();
    for level in &mut map.mips {
        for texel in level.chunks_exact_mut(4) {
            for (ch, c) in texel[..3].iter_mut().enumerate() {
                *c = table[usize::from(*c)][ch];
            }
        }
    }
}

/// A metallic-roughness texture as tessera's roughness map: its green (roughness) times the
/// factor, in every colour channel.
fn roughness_from_green(map: &mut TextureData, factor: f32) {
    for level in &mut map.mips {
        for texel in level.chunks_exact_mut(4) {
            let r = (f32::from(texel[1]) * factor).round().clamp(0.0, 255.0) as u8;
            texel.copy_from_slice(&[r, r, r, 255]);
        }
    }
}

impl GltfFile<'_> {
    /// One glTF material as tessera's maps: base colour (times its factor), the normal map, the
    /// roughness from the metallic-roughness texture's green (times its factor; the factor alone
    /// where there is no texture). The single-map overrides replace what they name. Metalness
    /// and occlusion are noted, not drawn with: the panel's metallic applies to every material.
    fn material(
        &self,
        m: gltf::Material<'_>,
        overrides: &MapOverrides,
        images: &mut HashMap<(usize, MapKind), TextureData>,
    ) -> Result<Material> {
        let name = m.name().map_or_else(|| format!("materials[{}]", m.index().unwrap_or(0)), str::to_string);
        let pbr = m.pbr_metallic_roughness();
        let (mut notes, mut warnings) = (Vec::new(), Vec::new());
        let mut texture = |info: gltf::Texture<'_>, set: u32, kind: MapKind, warnings: &mut Vec<String>| {
            if set != 0 {
                warnings.push(format!("the {} texture reads TEXCOORD_{set}: drawn with TEXCOORD_0", kind.label()));
            }
            self.image(info.source(), kind, images, warnings)
        };
        let [r, g, b, _] = pbr.base_color_factor();
        let color = match (&overrides.color, pbr.base_color_texture()) {
            (Some(p), _) => load_map(p, MapKind::Color, &mut warnings)?,
            (None, Some(info)) => {
                let mut map = texture(info.texture(), info.tex_coord(), MapKind::Color, &mut warnings)?;
                scale_color(&mut map, [r, g, b]);
                map
            }
            (None, None) => {
                let c = [r, g, b].map(linear_to_srgb);
                TextureData::constant_rgba(MapKind::Color, [c[0], c[1], c[2], 255])
            }
        };
        let normal = match (&overrides.normal, m.normal_texture()) {
            (Some(p), _) => {
                let convention = overrides.normal_convention.unwrap_or_default();
                Some(load_normal_map(p, convention, &mut notes, &mut warnings)?)
            }
            (None, Some(n)) => {
                if n.scale() != 1.0 {
                    notes.push(format!("normal scale {}: drawn at 1", n.scale()));
                }
                Some(texture(n.texture(), n.tex_coord(), MapKind::Normal, &mut warnings)?)
            }
            (None, None) => None,
        };
        let roughness = match pbr.metallic_roughness_texture() {
            Some(info) => {
                let mut map = texture(info.texture(), info.tex_coord(), MapKind::Specular, &mut warnings)?;
                roughness_from_green(&mut map, pbr.roughness_factor());
                ("the metallic-roughness texture's green".to_string(), map)
            }
            None => {
                let r = (pbr.roughness_factor().clamp(0.0, 1.0) * 255.0).round() as u8;
                (
                    format!("roughness factor {}", pbr.roughness_factor()),
                    TextureData::constant_rgba(MapKind::Specular, [r, r, r, 255]),
                )
            }
        };
        notes.push(format!("metallic factor {}: the panel's metallic is drawn with", pbr.metallic_factor()));
        if m.occlusion_texture().is_some() {
            notes.push("occlusion texture: not drawn with".into());
        }
        let mut optional =
            |p: &Option<PathBuf>, kind: MapKind| p.as_ref().map(|p| load_map(p, kind, &mut warnings)).transpose();
        let specular = optional(&overrides.specular, MapKind::Specular)?;
        let height = optional(&overrides.height, MapKind::Height)?;
        let maps = DecodedMaps { color, normal, specular, roughness: Some(roughness), height };
        Ok(maps.into_material(&name, notes, warnings))
    }

    /// An image decoded as `kind`'s map, once per image and kind.
    fn image(
        &self,
        image: gltf::Image<'_>,
        kind: MapKind,
        images: &mut HashMap<(usize, MapKind), TextureData>,
        warnings: &mut Vec<String>,
    ) -> Result<TextureData> {
        let key = (image.index(), kind);
        if let Some(map) = images.get(&key) {
            return Ok(map.clone());
        }
        // Names the image in messages; without an extension, the bytes tell the format.
        let label = PathBuf::from(format!("images[{}]", image.index()));
        let map = match &self.images[image.index()] {
            ImageSource::Uri(Resolved::File(p)) => load_map(p, kind, warnings),
            ImageSource::Uri(Resolved::Bytes(bytes)) => TextureData::from_bytes(bytes, kind, &label),
            &ImageSource::View(index) => {
                let view = self.document.views().nth(index).expect("validated index");
                match self.buffers[view.buffer().index()]
                    .get(view.offset()..view.offset().saturating_add(view.length()))
                {
                    Some(bytes) => TextureData::from_bytes(bytes, kind, &label),
                    None => Err(anyhow!("{}: bufferViews[{index}] is out of range of its buffer", label.display())),
                }
            }
        }
        .map_err(|e| anyhow!("{}: {e:#}", self.path.display()))?;
        images.insert(key, map.clone());
        Ok(map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gltf::mesh::Mode;

    #[test]
    fn strips_and_fans_unroll_with_their_winding_kept() {
        // A strip's odd triangles swap their last two corners so all face the same way.
        assert_eq!(triangle_list(Mode::TriangleStrip, &[0, 1, 2, 3, 4]).unwrap(), [0, 1, 2, 1, 3, 2, 2, 3, 4]);
        assert_eq!(triangle_list(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap(), [1, 2, 0, 2, 3, 0]);
        assert_eq!(triangle_list(Mode::Triangles, &[0, 1, 2]).unwrap(), [0, 1, 2]);
        assert!(triangle_list(Mode::Triangles, &[0, 1, 2, 3]).unwrap_err().contains("4 indices"));
        assert!(triangle_list(Mode::TriangleStrip, &[0, 1]).unwrap().is_empty());
    }

    #[test]
    fn a_colour_factor_scales_linear_light_and_keeps_white_at_one() {
        let mut map = TextureData::constant_rgba(MapKind::Color, [255, 188, 0, 7]);
        scale_color(&mut map, [0.5, 1.0, 0.25]);
        // Linear 0.5 is sRGB 188; alpha is not a colour.
        assert_eq!(map.mips[0], [188, 188, 0, 7]);
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
    }

    #[test]
    fn the_roughness_map_is_the_green_times_the_factor() {
        let mut map = TextureData::constant_rgba(MapKind::Specular, [9, 200, 77, 3]);
        roughness_from_green(&mut map, 0.5);
        assert_eq!(map.mips[0], [100, 100, 100, 255]);
    }
}

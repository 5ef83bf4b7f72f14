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

mod maps;
mod primitives;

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

#[cfg(test)]
mod tests {
    use super::maps::{roughness_from_green, scale_color};
    use super::primitives::triangle_list;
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

//! The bodies of tessera's fuzz targets, shared by cargo-fuzz (`fuzz/fuzz_targets/*.rs`) and the
//! stable replay of committed inputs (`tests/fuzz_regressions.rs` includes this file), so that a
//! regression input runs through exactly the code the fuzzer ran.
//!
//! Each body feeds one input to a loader's public in-memory entry point, the one its path-taking
//! twin also uses, asserts the invariants of what comes back (a failed assertion is a crash),
//! and returns the loader's own verdict: `Ok`, or the error as one line.
//!
//! | target | input | entry points |
//! |---|---|---|
//! | `obj_scene` | OBJ text, optionally followed by [`MTL_SEPARATOR`] and MTL text | `Mesh::from_obj_with_mtl`, `Scene::with_mesh` |
//! | `gltf_model` | `.gltf` or `.glb` bytes, in the folder of the scene maps (its URIs may name them) | `gltf_model::from_bytes`, with and without materials |
//! | `texture` | image file bytes (PNG, JPEG) | `TextureData::from_bytes`, each map kind |
//! | `page_file` | `.tvt` bytes, tried as given and with every checksum made right | `PageFile::from_bytes`, `PageSource::page` for every page, `assemble_maps` |
//! | `shaders` | files of a shader folder, each begun by a line `//@ NAME` | `ShaderSource::from_memory`, `load_variant` for every file and entry point |

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use tessera::render::pipelines::shaders::{Composition, ShaderSource, entry_shaders};
use tessera::scene::gltf_model;
use tessera::scene::mesh::Mesh;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::texture::{MapKind, TextureData};
use tessera::vt::layout::{VtLayout, Wrap};
use tessera::vt::page_file::PageFile;
use tessera::vt::source::{MAPS, PageSource, assemble_maps, page_bytes};

/// A target's body: the loader's verdict on one input.
pub type Target = fn(&[u8]) -> Result<(), String>;

/// Every target, by the name of its folder under `tests/fuzz_regressions/`.
pub const TARGETS: &[(&str, Target)] = &[
    ("obj_scene", obj_scene),
    ("gltf_model", gltf_model),
    ("texture", texture),
    ("page_file", page_file),
    ("shaders", shaders),
];

/// Between the OBJ text and the MTL text of an `obj_scene` input. Every `mtllib` of the OBJ
/// reads the MTL text; without the separator, every `mtllib` names a missing file.
pub const MTL_SEPARATOR: &str = "\n#--- mtl ---\n";

/// Begins a file of a `shaders` input: `//@ NAME`. Text before the first such line is
/// `main.wgsl`.
pub const FILE_MARKER: &str = "//@ ";

/// The error as `tessera` prints it: its chain on one line.
fn one_line(e: anyhow::Error) -> String {
    format!("{e:#}").replace('\n', " ")
}

/// Made once, before any target's first input: the folder of [`scene_dir`], and
/// `TESSERA_ASSETS` pointing into it. Every target calls it first, so that the environment is
/// written before any thread of a replay reads it.
fn setup() -> &'static Path {
    scene_dir()
}

/// A folder for the scene target, made once: `assets/materials/bricks/` with 4×4 maps (so the
/// default material resolves as it does for a user, without decoding 1024² maps on every
/// input), and `scene/` with small maps an MTL may name (`color.png`, `normal.png`,
/// `specular.png`, `height.png`, a 16-bit `height16.png`, and `broken.png`, which is not an
/// image).
fn scene_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("tessera-fuzz-{}", std::process::id()));
        let bricks = root.join("assets/materials/bricks");
        let scene = root.join("scene");
        std::fs::create_dir_all(&bricks).expect("fuzz folder");
        std::fs::create_dir_all(root.join("assets/models")).expect("fuzz folder");
        std::fs::create_dir_all(&scene).expect("fuzz folder");
        let rgba = image::RgbaImage::from_fn(4, 4, |x, y| image::Rgba([(x * 60) as u8, (y * 60) as u8, 128, 255]));
        let grey = image::GrayImage::from_fn(4, 4, |x, y| image::Luma([(x * 16 + y * 40) as u8]));
        let grey16 =
            image::ImageBuffer::<image::Luma<u16>, _>::from_fn(4, 4, |x, y| image::Luma([(x * 9000 + y) as u16]));
        for dir in [&bricks, &scene] {
            for (name, img) in [("color.png", &rgba), ("normal.png", &rgba)] {
                img.save(dir.join(name)).expect("fuzz map");
            }
            for name in ["specular.png", "height.png"] {
                grey.save(dir.join(name)).expect("fuzz map");
            }
        }
        grey16.save(scene.join("height16.png")).expect("fuzz map");
        std::fs::write(scene.join("broken.png"), b"\x89PNG\r\n\x1a\nnot an image").expect("fuzz map");
        // SAFETY: set once, inside the OnceLock's initialiser; every target calls `setup` first and
        // waits here, so no thread of the fuzzer or the replay reads the environment meanwhile.
        unsafe { std::env::set_var("TESSERA_ASSETS", root.join("assets")) };
        scene
    })
}

/// OBJ (+ MTL) text to a mesh and a scene, as `--model FILE.obj` loads them.
pub fn obj_scene(data: &[u8]) -> Result<(), String> {
    let dir = setup();
    let text = String::from_utf8_lossy(data);
    let (obj, mtl) = match text.split_once(MTL_SEPARATOR) {
        Some((obj, mtl)) => (obj, Some(mtl)),
        None => (&*text, None),
    };
    let path = dir.join("fuzz.obj");
    let read_mtl = |_: &Path, limit: u64| -> std::io::Result<Vec<u8>> {
        match mtl {
            Some(m) => Ok(m.as_bytes()[..m.len().min(usize::try_from(limit).unwrap_or(usize::MAX))].to_vec()),
            None => Err(std::io::ErrorKind::NotFound.into()),
        }
    };
    let mesh = Mesh::from_obj_with_mtl(obj, &path, &read_mtl).map_err(one_line)?;
    check_mesh(&mesh);
    let spec = SceneSpec { model: ModelChoice::File(path), material: None, overrides: Default::default() };
    let scene = Scene::with_mesh(&spec, mesh).map_err(one_line)?;
    assert_eq!(scene.part_materials.len(), scene.mesh.parts.len());
    assert!(scene.part_materials.iter().all(|&m| m < scene.materials.len()));
    for m in &scene.materials {
        for t in [&m.color, &m.normal, &m.specular, &m.height] {
            check_texture(t);
        }
    }
    Ok(())
}

/// glTF bytes to a mesh and its materials, as `--model FILE.gltf` loads them, placed in the
/// scene folder so that a URI may name its maps (or try to leave it).
pub fn gltf_model(data: &[u8]) -> Result<(), String> {
    let path = setup().join("fuzz.gltf");
    let bare = gltf_model::from_bytes(data, &path, None).map_err(one_line)?;
    assert!(bare.materials.is_empty() && bare.mesh.parts.iter().all(|p| p.material.is_none()));
    check_mesh(&bare.mesh);
    let model = gltf_model::from_bytes(data, &path, Some(&Default::default())).map_err(one_line)?;
    assert_eq!(model.mesh.indices, bare.mesh.indices, "decoding materials changed the mesh");
    assert!(model.mesh.parts.iter().all(|p| p.material.is_none_or(|m| m < model.materials.len())));
    for m in &model.materials {
        for t in [&m.color, &m.normal, &m.specular, &m.height] {
            check_texture(t);
        }
    }
    Ok(())
}

/// What `mesh.rs` promises of a loaded mesh: no NaN or infinity anywhere, unit normals and
/// tangents, indices in range, parts that tile the index list, positions in the unit box.
fn check_mesh(mesh: &Mesh) {
    assert!(!mesh.indices.is_empty() && mesh.indices.len().is_multiple_of(3), "{} indices", mesh.indices.len());
    assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.vertices.len()), "index out of range");
    let mut end = 0;
    for part in &mesh.parts {
        assert_eq!(part.indices.start, end, "parts must tile the indices");
        assert!(part.indices.end >= part.indices.start);
        // An OBJ part's material indexes the MTL materials; a glTF's is checked by its target.
        assert!(mesh.materials.is_empty() || part.material.is_none_or(|m| m < mesh.materials.len()));
        end = part.indices.end;
    }
    assert_eq!(end as usize, mesh.indices.len());
    for v in &mesh.vertices {
        let all = v.position.iter().chain(&v.normal).chain(&v.uv).chain(&v.tangent);
        assert!(all.clone().all(|c| c.is_finite()), "non-finite vertex {v:?}");
        assert!(v.position.iter().all(|c| c.abs() <= 1.0 + 1e-5), "outside the unit box: {v:?}");
        let n = glam::Vec3::from(v.normal);
        let t = glam::Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
        assert!((n.length() - 1.0).abs() < 1e-3, "normal not unit: {v:?}");
        assert!((t.length() - 1.0).abs() < 1e-3, "tangent not unit: {v:?}");
        assert!(v.tangent[3] == 1.0 || v.tangent[3] == -1.0, "bitangent sign: {v:?}");
    }
}

/// Every level of the mip chain is there, at its size, with its bytes.
fn check_texture(t: &TextureData) {
    let levels = 32 - t.width.max(t.height).leading_zeros() as usize;
    assert_eq!(t.mips.len(), levels, "{}×{}", t.width, t.height);
    for (l, m) in t.mips.iter().enumerate() {
        let (w, h) = t.mip_size(l);
        assert_eq!(m.len() as u64, u64::from(w) * u64::from(h) * u64::from(t.bytes_per_texel()), "level {l}");
    }
}

/// Image bytes to a map of each kind, as `--color-map` and the other map options load them.
/// Images of more than 2²⁰ texels are decoded as a colour map only, to keep each input fast.
pub fn texture(data: &[u8]) -> Result<(), String> {
    setup();
    let name = Path::new("fuzz-input");
    let colour = TextureData::from_bytes(data, MapKind::Color, name).map_err(one_line)?;
    check_texture(&colour);
    if u64::from(colour.width) * u64::from(colour.height) <= 1 << 20 {
        for kind in [MapKind::Normal, MapKind::Specular, MapKind::Height] {
            let t = TextureData::from_bytes(data, kind, name).map_err(one_line)?;
            assert_eq!((t.width, t.height), (colour.width, colour.height));
            check_texture(&t);
        }
    }
    Ok(())
}

/// `.tvt` bytes opened and read page by page, as `--material FILE.tvt` reads them: first as
/// given (the checksums catch most damage), then with the header's levels, page count and
/// checksum, every page checksum and the index checksum made right, so that the fuzzer reaches
/// the code behind them. The verdict is the one on the bytes as given.
pub fn page_file(data: &[u8]) -> Result<(), String> {
    setup();
    let verdict = open_and_read(data.to_vec());
    let fixed = with_checksums_fixed(data);
    if fixed != data {
        let _ = open_and_read(fixed);
    }
    verdict
}

fn open_and_read(bytes: Vec<u8>) -> Result<(), String> {
    let file = PageFile::from_bytes(bytes, Path::new("fuzz.tvt")).map_err(one_line)?;
    let layout = file.layout().clone();
    let constants = file.constants();
    let mut verdict = Ok(());
    for page in layout.pages() {
        match file.page(page) {
            Ok(data) => {
                for (m, map) in data.maps.iter().enumerate() {
                    assert_eq!(map.is_none(), constants[m].is_some(), "map {m} of {page:?}");
                    if let Some(bytes) = map {
                        assert_eq!(bytes.len(), page_bytes(MAPS[m]));
                    }
                }
            }
            Err(e) => {
                if verdict.is_ok() {
                    verdict = Err(one_line(e));
                }
            }
        }
    }
    // What `--material FILE.tvt` does next; small layouts only, to keep each input fast.
    if layout.width <= 1024 && layout.height <= 1024 {
        match assemble_maps(&file) {
            Ok(maps) => {
                for t in &maps {
                    check_texture(t);
                }
            }
            Err(e) => assert!(verdict.is_err(), "assembling failed where every page read: {e:#}"),
        }
    }
    verdict
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// The bytes with every field that a checksum or the size guards made right (see
/// `src/vt/page_file.rs` for the format): levels and page count from the header's size, the
/// CRC-32 of each index entry's page, of the index, and of the header.
pub fn with_checksums_fixed(data: &[u8]) -> Vec<u8> {
    const HEADER: usize = 64;
    const ENTRY: usize = 16;
    let mut b = data.to_vec();
    if b.len() < HEADER {
        return b;
    }
    if let Ok(layout) = VtLayout::new(u32_at(&b, 12), u32_at(&b, 16), Wrap::Repeat) {
        b[20..24].copy_from_slice(&layout.levels.to_le_bytes());
        b[32..40].copy_from_slice(&layout.page_count().to_le_bytes());
        let paged = (0..4).filter(|i| b[40 + 5 * i] == 0).count() as u64;
        let entries = layout.page_count() * paged;
        let index_end = HEADER as u64 + entries * ENTRY as u64;
        if index_end + 4 <= b.len() as u64 {
            let index_end = index_end as usize;
            for at in (HEADER..index_end).step_by(ENTRY) {
                let (offset, length) = (u64_at(&b, at), u64::from(u32_at(&b, at + 12)));
                if offset.checked_add(length).is_some_and(|end| end <= b.len() as u64) {
                    let crc = crc32fast::hash(&b[offset as usize..(offset + length) as usize]);
                    b[at + 8..at + 12].copy_from_slice(&crc.to_le_bytes());
                }
            }
            let crc = crc32fast::hash(&b[HEADER..index_end]);
            b[index_end..index_end + 4].copy_from_slice(&crc.to_le_bytes());
        }
    }
    let crc = crc32fast::hash(&b[..60]);
    b[60..64].copy_from_slice(&crc.to_le_bytes());
    b
}

/// A shader folder's files composed and validated, as `--shader-dir` loads them: every file
/// given and every entry point, in every composition (both material modules, every lighting
/// model). The verdict is the first file's, in the default composition.
pub fn shaders(data: &[u8]) -> Result<(), String> {
    setup();
    let text = String::from_utf8_lossy(data);
    let mut files: Vec<(String, String)> = Vec::new();
    let mut current = ("main.wgsl".to_string(), String::new());
    for line in text.split_inclusive('\n') {
        match line.strip_prefix(FILE_MARKER) {
            Some(name) => {
                let next = (name.trim().to_string(), String::new());
                let done = std::mem::replace(&mut current, next);
                if !(done.0 == "main.wgsl" && done.1.is_empty() && files.is_empty()) {
                    files.push(done);
                }
            }
            None => current.1.push_str(line),
        }
    }
    files.push(current);
    let source = ShaderSource::from_memory(files.clone());
    let mut names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    for entry in entry_shaders() {
        if !names.contains(&entry) {
            names.push(entry);
        }
    }
    let mut verdict = None;
    for name in names {
        for composition in Composition::all() {
            let r = source.load_composed(name, composition);
            if let Ok(composed) = &r {
                assert!(!composed.lines().any(|l| l.trim().starts_with("#include")), "{name}: an #include is left");
            }
            if verdict.is_none() {
                verdict = Some(r.map(|_| ()).map_err(one_line));
            }
        }
    }
    verdict.expect("at least one file")
}

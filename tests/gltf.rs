//! glTF 2.0 models against the same geometry and maps written as OBJ and MTL: small files
//! built here (a textured quad; three nodes in a hierarchy, one mirrored; the quad as one
//! `.glb` and with data URIs), each rendered beside its OBJ twin. The metric: the share of the
//! model's pixels (those off the clear colour in either frame) where a channel differs by more
//! than `TOLERANCE` levels; equal renders stay at `SAME` or under, and each check has a
//! negative beside it, a twin that is wrong in one respect, which must pass `DIFFERENT`.

mod common;

use std::path::{Path, PathBuf};

use base64::Engine as _;
use common::bracket::Bracket;
use common::{H, Harness, W};
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use tessera::gpu::ReadbackImage;
use tessera::render::materials::virtual_texture::VtConfig;
use tessera::render::pipelines::{lighting, techniques};
use tessera::scene::camera::Camera;
use tessera::scene::{ModelChoice, Scene, SceneSpec};
use tessera::settings::RenderSettings;

const TOLERANCE: u8 = 2;
const TWINS: Bracket = Bracket {
    name: "a glTF renders as its OBJ twin",
    metric: "share of the model's pixels where a channel differs by more than 2 levels",
    pass: 0.002,
    fail: 0.05,
    breakage: "a wrong twin: v not turned, the bitangent sign flipped, the root's rotation left out, the base colour halved",
};
const MAP_SIZE: u32 = 32;

/// One primitive's vertices, UVs in glTF's convention (v = 0 at the image's top).
#[derive(Clone)]
struct Geometry {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    tangents: Option<Vec<[f32; 4]>>,
    indices: Vec<u32>,
}

/// A quad in z = 0 facing +z, spanning ±1, its UVs the image upright.
fn quad() -> Geometry {
    Geometry {
        positions: vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        tangents: None,
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// How the file holds its buffer and images.
#[derive(Clone, Copy, PartialEq)]
enum Layout {
    /// `.gltf`, a `.bin` and PNGs beside it.
    Files,
    /// `.gltf` alone: the buffer and the images as base64 data URIs.
    DataUris,
    /// `.glb`: the images in buffer views of the binary chunk.
    Glb,
}

/// The maps of the test material, written as PNGs into `dir`: a colour pattern, a normal map
/// with slopes in u and v, a roughness ramp, and the glTF metallic-roughness texture holding
/// that ramp in its green.
fn write_maps(dir: &Path) {
    let n = MAP_SIZE;
    let color = image::RgbImage::from_fn(n, n, |x, y| {
        image::Rgb([(x * 8) as u8, (y * 8) as u8, if (x / 4 + y / 4) % 2 == 0 { 200 } else { 40 }])
    });
    let normal = image::RgbImage::from_fn(n, n, |x, y| {
        let (du, dv) = (((x as f32) * 0.6).sin() * 0.5, ((y as f32) * 0.45).cos() * 0.5);
        let v = Vec3::new(du, dv, 1.0).normalize() * 0.5 + 0.5;
        image::Rgb([(v.x * 255.0) as u8, (v.y * 255.0) as u8, (v.z * 255.0) as u8])
    });
    let rough = |x: u32, y: u32| (40 + x * 5 + y) as u8;
    let roughness = image::GrayImage::from_fn(n, n, |x, y| image::Luma([rough(x, y)]));
    let mr = image::RgbImage::from_fn(n, n, |x, y| image::Rgb([0, rough(x, y), 255]));
    color.save(dir.join("color.png")).unwrap();
    normal.save(dir.join("normal.png")).unwrap();
    roughness.save(dir.join("roughness.png")).unwrap();
    mr.save(dir.join("mr.png")).unwrap();
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    write_maps(&dir);
    dir
}

fn bytes_of<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
    bytemuck::cast_slice(v).to_vec()
}

/// Writes `NAME.gltf` (or `.glb`) holding `geometry` as mesh 0 with the test material, and
/// the given nodes and scenes; returns its path.
fn write_gltf(dir: &Path, name: &str, g: &Geometry, nodes: Value, layout: Layout) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bin: &mut Vec<u8>, data: &[u8]| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": data.len()}));
        bin.extend_from_slice(data);
        views.len() - 1
    };
    let count = g.positions.len();
    let lo = (0..3).map(|i| g.positions.iter().map(|p| p[i]).fold(f32::MAX, f32::min)).collect::<Vec<_>>();
    let hi = (0..3).map(|i| g.positions.iter().map(|p| p[i]).fold(f32::MIN, f32::max)).collect::<Vec<_>>();
    let mut accessors = vec![
        json!({"bufferView": push(&mut bin, &bytes_of(&g.positions)), "componentType": 5126, "count": count, "type": "VEC3", "min": lo, "max": hi}),
        json!({"bufferView": push(&mut bin, &bytes_of(&g.normals)), "componentType": 5126, "count": count, "type": "VEC3"}),
        json!({"bufferView": push(&mut bin, &bytes_of(&g.uvs)), "componentType": 5126, "count": count, "type": "VEC2"}),
        json!({"bufferView": push(&mut bin, &bytes_of(&g.indices)), "componentType": 5125, "count": g.indices.len(), "type": "SCALAR"}),
    ];
    let mut attributes = json!({"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2});
    if let Some(t) = &g.tangents {
        accessors.push(
            json!({"bufferView": push(&mut bin, &bytes_of(t)), "componentType": 5126, "count": count, "type": "VEC4"}),
        );
        attributes["TANGENT"] = json!(4);
    }
    let images: Vec<Value> = ["color.png", "normal.png", "mr.png"]
        .iter()
        .map(|file| match layout {
            Layout::Files => json!({"uri": file}),
            Layout::DataUris => json!({"uri": data_uri("image/png", &std::fs::read(dir.join(file)).unwrap())}),
            Layout::Glb => {
                json!({"bufferView": push(&mut bin, &std::fs::read(dir.join(file)).unwrap()), "mimeType": "image/png"})
            }
        })
        .collect();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let buffer = match layout {
        Layout::Files => {
            std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
            json!({"byteLength": bin.len(), "uri": format!("{name}.bin")})
        }
        Layout::DataUris => json!({"byteLength": bin.len(), "uri": data_uri("application/octet-stream", &bin)}),
        Layout::Glb => json!({"byteLength": bin.len()}),
    };
    let doc = json!({
        "asset": {"version": "2.0", "generator": "tessera tests"},
        "scene": 0,
        "scenes": [{"nodes": nodes["roots"]}],
        "nodes": nodes["nodes"],
        "meshes": [{"name": "quad", "primitives": [{"attributes": attributes, "indices": 3, "material": 0}]}],
        "materials": [{
            "name": "test",
            "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 0},
                "metallicRoughnessTexture": {"index": 2},
                "metallicFactor": 0.0
            },
            "normalTexture": {"index": 1}
        }],
        "textures": [{"source": 0}, {"source": 1}, {"source": 2}],
        "images": images,
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    });
    let text = serde_json::to_vec(&doc).unwrap();
    if layout == Layout::Glb {
        let path = dir.join(format!("{name}.glb"));
        std::fs::write(&path, glb(&text, &bin)).unwrap();
        path
    } else {
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, text).unwrap();
        path
    }
}

fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// A binary glTF: header, the JSON chunk (space-padded), the BIN chunk.
fn glb(json_text: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json_chunk = json_text.to_vec();
    while !json_chunk.len().is_multiple_of(4) {
        json_chunk.push(b' ');
    }
    let total = 12 + 8 + json_chunk.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_chunk);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// One node holding mesh 0, untransformed.
fn single_node() -> Value {
    json!({"roots": [0], "nodes": [{"mesh": 0}]})
}

/// The OBJ twin: `instances` (each a world transform of `g`) as one OBJ, its UVs turned to
/// OBJ's convention unless `keep_v`, with an MTL naming the same maps (roughness as
/// `map_Pr`). A mirroring transform reverses the faces' winding, as glTF asks.
fn write_obj(dir: &Path, name: &str, g: &Geometry, instances: &[Mat4], keep_v: bool) -> PathBuf {
    let mut obj = format!("mtllib {name}.mtl\nusemtl test\n");
    for (k, m) in instances.iter().enumerate() {
        let normal_matrix = glam::Mat3::from_mat4(*m).inverse().transpose();
        for p in &g.positions {
            let p = m.transform_point3(Vec3::from(*p));
            obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
        for n in &g.normals {
            let n = (normal_matrix * Vec3::from(*n)).normalize();
            obj += &format!("vn {} {} {}\n", n.x, n.y, n.z);
        }
        for uv in &g.uvs {
            obj += &format!("vt {} {}\n", uv[0], if keep_v { uv[1] } else { 1.0 - uv[1] });
        }
        let base = k * g.positions.len() + 1;
        let mirrored = m.determinant() < 0.0;
        for t in g.indices.chunks_exact(3) {
            let t = if mirrored { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] };
            let corner = |i: u32| format!("{0}/{0}/{0}", base + i as usize);
            obj += &format!("f {} {} {}\n", corner(t[0]), corner(t[1]), corner(t[2]));
        }
    }
    std::fs::write(
        dir.join(format!("{name}.mtl")),
        "newmtl test\nmap_Kd color.png\nnorm normal.png\nmap_Pr roughness.png\n",
    )
    .unwrap();
    let path = dir.join(format!("{name}.obj"));
    std::fs::write(&path, obj).unwrap();
    path
}

fn settings() -> RenderSettings {
    RenderSettings {
        detail: techniques::by_name("normal-map").unwrap(),
        lighting: lighting::by_name("gltf").unwrap(),
        cull_back_faces: true,
        ..Default::default()
    }
}

fn camera() -> Camera {
    Camera::looking_at(Vec3::new(0.4, 0.3, 3.2), Vec3::ZERO, 45f32.to_radians())
}

fn render(h: &mut Harness, model: &Path, vt: bool) -> ReadbackImage {
    let scene = Scene::load(&SceneSpec { model: ModelChoice::File(model.to_path_buf()), ..Default::default() })
        .unwrap_or_else(|e| panic!("{}: {e:#}", model.display()));
    if vt {
        h.render_virtual(&scene, &camera(), &settings(), (W, H), VtConfig::default()).0
    } else {
        h.render(&scene, &camera(), &settings(), W, H)
    }
}

/// The share of the model's pixels where a channel differs by more than `TOLERANCE`.
fn differing(h: &mut Harness, a: &ReadbackImage, b: &ReadbackImage) -> f64 {
    let background = common::background(h, &settings());
    let (ma, mb) = (a.covered(background), b.covered(background));
    let model: Vec<usize> = (0..ma.len()).filter(|&i| ma[i] || mb[i]).collect();
    assert!(model.len() > (W * H / 40) as usize, "the model covers {} pixels only", model.len());
    let off =
        model.iter().filter(|&&i| (0..3).any(|c| a.rgba[4 * i + c].abs_diff(b.rgba[4 * i + c]) > TOLERANCE)).count();
    off as f64 / model.len() as f64
}

fn assert_same(what: &str, share: f64) {
    TWINS.good(what, share);
}

fn assert_different(what: &str, share: f64) {
    TWINS.broken(what, share);
}

#[test]
fn a_textured_quad_renders_as_its_obj_twin_directly_and_through_the_virtual_texture() {
    let dir = fresh_dir("quad");
    let mut h = Harness::new();
    let gltf = write_gltf(&dir, "quad", &quad(), single_node(), Layout::Files);
    let obj = write_obj(&dir, "quad", &quad(), &[Mat4::IDENTITY], false);
    let upside_down = write_obj(&dir, "upside-down", &quad(), &[Mat4::IDENTITY], true);
    for vt in [false, true] {
        let (a, b) = (render(&mut h, &gltf, vt), render(&mut h, &obj, vt));
        let path = if vt { "virtual" } else { "direct" };
        assert_same(&format!("quad, {path}"), differing(&mut h, &a, &b));
        if !vt {
            common::save(&a, &common::output_dir().join("gltf-quad.png"));
            let wrong = render(&mut h, &upside_down, vt);
            assert_different("quad against its OBJ with v not turned", differing(&mut h, &a, &wrong));
        }
    }
}

#[test]
fn the_files_own_tangents_are_used_and_their_sign_matters() {
    let dir = fresh_dir("tangents");
    let mut h = Harness::new();
    let with = |w: f32| Geometry { tangents: Some(vec![[1.0, 0.0, 0.0, w]; 4]), ..quad() };
    let given = write_gltf(&dir, "given", &with(1.0), single_node(), Layout::Files);
    let flipped = write_gltf(&dir, "flipped", &with(-1.0), single_node(), Layout::Files);
    let obj = write_obj(&dir, "quad", &quad(), &[Mat4::IDENTITY], false);
    let reference = render(&mut h, &obj, false);
    let a = render(&mut h, &given, false);
    assert_same("quad with its tangents (MikkTSpace's for the OBJ)", differing(&mut h, &a, &reference));
    let b = render(&mut h, &flipped, false);
    assert_different("quad with its bitangent sign flipped", differing(&mut h, &b, &reference));
}

/// A root rotated about z, with two children: one moved and turned about y, one moved and
/// mirrored in x (so its faces must turn their winding, or culling hides them).
fn hierarchy(root_degrees: f32) -> (Value, Vec<Mat4>) {
    let root = Quat::from_rotation_z(root_degrees.to_radians());
    let a = (Vec3::new(-1.2, 0.0, 0.0), Quat::from_rotation_y(25f32.to_radians()), Vec3::splat(0.5));
    let b = (Vec3::new(1.2, 0.3, 0.0), Quat::IDENTITY, Vec3::new(-0.5, 0.5, 0.5));
    let node = |(t, r, s): (Vec3, Quat, Vec3)| json!({"mesh": 0, "translation": t.to_array(), "rotation": r.to_array(), "scale": s.to_array()});
    let nodes = json!({
        "roots": [0],
        "nodes": [{"rotation": root.to_array(), "children": [1, 2]}, node(a), node(b)],
    });
    let world = |(t, r, s): (Vec3, Quat, Vec3)| Mat4::from_quat(root) * Mat4::from_scale_rotation_translation(s, r, t);
    (nodes, vec![world(a), world(b)])
}

#[test]
fn node_transforms_place_every_instance_as_the_pre_transformed_obj_does() {
    let dir = fresh_dir("nodes");
    let mut h = Harness::new();
    let (nodes, instances) = hierarchy(20.0);
    let gltf = write_gltf(&dir, "nodes", &quad(), nodes, Layout::Files);
    let scene = Scene::load(&SceneSpec { model: ModelChoice::File(gltf.clone()), ..Default::default() }).unwrap();
    assert_eq!(scene.mesh.parts.len(), 2, "one part per mesh instance");
    let obj = write_obj(&dir, "nodes", &quad(), &instances, false);
    let a = render(&mut h, &gltf, false);
    common::save(&a, &common::output_dir().join("gltf-nodes.png"));
    let b = render(&mut h, &obj, false);
    assert_same("three nodes, one mirrored", differing(&mut h, &a, &b));
    let (_, unrotated) = hierarchy(0.0);
    let wrong = write_obj(&dir, "unrotated", &quad(), &unrotated, false);
    let wrong = render(&mut h, &wrong, false);
    assert_different("nodes against the OBJ without the root's rotation", differing(&mut h, &a, &wrong));
}

#[test]
fn a_glb_and_data_uris_render_as_the_files_beside_a_gltf_and_as_the_obj() {
    let dir = fresh_dir("layouts");
    let mut h = Harness::new();
    let files = render(&mut h, &write_gltf(&dir, "files", &quad(), single_node(), Layout::Files), false);
    let obj = render(&mut h, &write_obj(&dir, "quad", &quad(), &[Mat4::IDENTITY], false), false);
    for (layout, what) in [(Layout::Glb, "a .glb"), (Layout::DataUris, "data URIs")] {
        let other = render(&mut h, &write_gltf(&dir, "packed", &quad(), single_node(), layout), false);
        assert_same(&format!("{what} against files"), differing(&mut h, &other, &files));
        assert_same(&format!("{what} against the OBJ"), differing(&mut h, &other, &obj));
    }
    // The negative: the .glb with its base colour halved.
    let glb = write_gltf(&dir, "dim", &quad(), single_node(), Layout::Glb);
    let dim = patch_glb_json(&std::fs::read(&glb).unwrap(), |doc| {
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = json!([0.5, 0.5, 0.5, 1.0]);
    });
    std::fs::write(&glb, dim).unwrap();
    let dim = render(&mut h, &glb, false);
    assert_different("a .glb with its base colour factor 0.5", differing(&mut h, &dim, &files));
}

/// A `.glb` with its JSON chunk edited.
fn patch_glb_json(glb_bytes: &[u8], edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let json_len = u32::from_le_bytes(glb_bytes[12..16].try_into().unwrap()) as usize;
    let mut doc: Value = serde_json::from_slice(&glb_bytes[20..20 + json_len]).unwrap();
    edit(&mut doc);
    let bin = &glb_bytes[20 + json_len + 8..];
    glb(&serde_json::to_vec(&doc).unwrap(), bin)
}

#[test]
fn what_tessera_does_not_draw_is_a_warning_naming_it() {
    let dir = fresh_dir("unsupported");
    let path = write_gltf(&dir, "morph", &quad(), single_node(), Layout::Files);
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    doc["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 1}]);
    doc["extensionsUsed"] = json!(["KHR_materials_clearcoat", "KHR_texture_transform"]);
    doc["extensionsRequired"] = json!(["KHR_texture_transform"]);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let scene = Scene::load(&SceneSpec { model: ModelChoice::File(path.clone()), ..Default::default() }).unwrap();
    let notes = scene.notes().join("\n");
    for words in ["morph targets on meshes[0]", "KHR_materials_clearcoat", "KHR_texture_transform", "metallic factor 0"]
    {
        assert!(notes.contains(words), "no note says {words:?}:\n{notes}");
    }
    // A required extension that changes what the data means is refused, naming it.
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let e = format!(
        "{:#}",
        Scene::load(&SceneSpec { model: ModelChoice::File(path), ..Default::default() }).err().unwrap()
    );
    assert!(e.contains("morph.gltf") && e.contains("KHR_draco_mesh_compression"), "{e}");
}

#[test]
fn a_named_material_or_a_height_map_goes_onto_the_gltf() {
    let dir = fresh_dir("overrides");
    let gltf = write_gltf(&dir, "quad", &quad(), single_node(), Layout::Files);
    let model = ModelChoice::File(gltf);
    let bricks =
        Scene::load(&SceneSpec { model: model.clone(), material: Some("bricks".into()), ..Default::default() })
            .unwrap();
    assert_eq!(bricks.materials[0].name, "bricks");
    let height = dir.join("height.png");
    image::GrayImage::from_fn(8, 8, |x, _| image::Luma([(x * 30) as u8])).save(&height).unwrap();
    let overrides = tessera::scene::material::MapOverrides { height: Some(height), ..Default::default() };
    let scene = Scene::load(&SceneSpec { model, overrides, ..Default::default() }).unwrap();
    assert_eq!(scene.materials[0].name, "test");
    assert!(scene.materials[0].has_height, "--height gives the glTF's material a height map");
}

#[test]
fn a_uri_leaving_the_folder_is_refused_without_being_read() {
    // A FIFO outside the model's folder: opening it to read would block until a writer comes,
    // so a load that returns at all has not read it. Reached by `..`, and through a link
    // inside the folder.
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf").join("escape");
    let _ = std::fs::remove_dir_all(&root);
    let dir = root.join("model");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = root.join("outside.bin");
    let c_path = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0, "mkfifo");
    std::os::unix::fs::symlink(&fifo, dir.join("link.bin")).unwrap();
    for uri in ["../outside.bin", "link.bin", "sub/../../outside.bin"] {
        let path = dir.join("escape.gltf");
        let doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 36, "uri": uri}],
            "meshes": [], "nodes": [], "scenes": [],
        });
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        let (send, receive) = std::sync::mpsc::channel();
        let spec = SceneSpec { model: ModelChoice::File(path), ..Default::default() };
        std::thread::spawn(move || send.send(Scene::load(&spec).err().map(|e| format!("{e:#}"))).unwrap());
        let e = receive.recv_timeout(std::time::Duration::from_secs(20)).expect("the load blocked: it opened the FIFO");
        let e = e.expect("a URI outside the folder loads");
        assert!(e.contains("escape.gltf") && e.contains("buffers[0]") && e.contains("outside"), "{uri}: {e}");
    }
}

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
fn indices_tobj_cannot_take_are_refused_by_the_pre_scan() {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    for (face, needle) in [
        ("f 1/-2 2/1 3/1", "relative texture coordinate index -2"),
        ("f 1/-9223372036854775808 2/1 3/1", "reaches before the first"),
        ("f 1//-5 2//1 3//1", "relative normal index -5"),
        ("f -4 -3 -2", "relative vertex index -4"),
        ("f 1//6148914691236517206 2//1 3//1", "normal index 6148914691236517206 is out of range"),
        ("f 1/9223372036854775807 2/1 3/1", "out of range"),
    ] {
        let err = format!("{:#}", load(&format!("{tri}{face}\n")).unwrap_err());
        assert!(err.contains(needle) && err.contains("test.obj") && err.contains("line 6"), "{face}: {err}");
    }
    // Relative indices that stay in range, and forward references tobj resolves, still load.
    assert!(load(&format!("{tri}f -3/-1/-1 -2/-1/-1 -1/-1/-1\n")).is_ok());
    assert!(load("f 1/1 2/1 3/1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n").is_ok());
}

#[test]
fn the_pre_scan_counts_what_tobj_would_store() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\no a\nf 1 2 3 4\nl 1 2\nusemtl m\n\
                g b\nf 1 2 3\nf\u{3000}1 2 3\r\n";
    let c = scan_obj(&mut text.as_bytes(), Path::new("t.obj")).unwrap();
    assert_eq!((c.positions, c.texcoords, c.normals), (4, 1, 1));
    assert_eq!((c.faces, c.triangles, c.parts, c.lines), (4, 4, 2, 13));
    assert_eq!(c.bytes, text.len() as u64);
}

#[test]
fn coordinates_near_f32_max_still_fit_the_unit_box() {
    let mesh =
        load("v 3.4e38 3.4e38 3.4e38\nv -3.4e38 3.4e38 -3.4e38\nv 3.4e38 -3.4e38 0\nvt 0 0\nf 1/1 2/1 3/1\n").unwrap();
    for v in &mesh.vertices {
        assert!(v.position.iter().all(|c| c.is_finite() && c.abs() <= 1.0), "{v:?}");
    }
}

#[test]
fn material_libraries_are_read_within_their_byte_cap() {
    let obj = "mtllib a.mtl\nmtllib b.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n";
    let asked = std::cell::RefCell::new(Vec::new());
    let big = |p: &Path, limit: u64| -> std::io::Result<Vec<u8>> {
        asked.borrow_mut().push((p.file_name().unwrap().to_owned(), limit));
        let mut text = b"newmtl m\nKd 1 1 1\n".to_vec();
        text.resize(3 << 20, b'\n');
        Ok(text)
    };
    let mesh = Mesh::from_obj_with_mtl(obj, Path::new("dir/test.obj"), &big).unwrap();
    // The first 3 MiB fit the 4 MiB cap, the second do not: a warning, and only the first
    // library's materials.
    assert_eq!(asked.borrow()[0].1, MAX_MTL_BYTES);
    assert_eq!(asked.borrow()[1].1, MAX_MTL_BYTES - (3 << 20));
    assert!(
        mesh.warnings.iter().any(|w| w.contains("b.mtl") && w.contains("bytes of material libraries")),
        "{:?}",
        mesh.warnings
    );
    assert_eq!(mesh.materials.len(), 1);
    assert_eq!(mesh.parts[0].material, Some(0));
}

#[test]
fn a_colour_of_two_numbers_in_an_mtl_is_a_warning_not_a_panic() {
    // Found by fuzzing (tests/fuzz_regressions/obj_scene/crash-mtl-kd-of-two-numbers.obj):
    // tobj 4.0.5 panics on it.
    let obj = "mtllib a.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n";
    for mtl in ["newmtl m\nKd 1 1\n", "newmtl m\nKa\n", "newmtl m\r\nKs 1\u{3000}1\r\n"] {
        let read = |_: &Path, _: u64| Ok(mtl.as_bytes().to_vec());
        let mesh = Mesh::from_obj_with_mtl(obj, Path::new("test.obj"), &read).unwrap();
        assert!(mesh.warnings.iter().any(|w| w.contains("a.mtl") && w.contains("needs three numbers")), "{mtl:?}");
        assert_eq!(mesh.parts[0].material, None);
    }
}

#[test]
fn a_missing_mtl_is_a_warning_not_an_error() {
    let mesh = load("mtllib nowhere.mtl\nusemtl stone\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n").unwrap();
    assert!(mesh.materials.is_empty());
    assert!(mesh.warnings.iter().any(|w| w.contains("nowhere.mtl")), "{:?}", mesh.warnings);
    assert_eq!(mesh.parts[0].material, None);
}

use super::*;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-material-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_folder_without_colour_is_an_error_naming_it() {
    let dir = temp_dir("nocolour");
    image::GrayImage::new(2, 2).save(dir.join("height.png")).unwrap();
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap_err());
    assert!(err.contains("no colour map") && err.contains(&dir.display().to_string()), "{err}");
}

#[test]
fn missing_maps_get_stand_ins() {
    let dir = temp_dir("colouronly");
    image::RgbImage::from_pixel(4, 4, image::Rgb([9, 9, 9])).save(dir.join("Color.JPG")).unwrap();
    let m = MaterialSpec::from_dir(&dir).unwrap().load().unwrap();
    assert_eq!(m.normal.mips[0], FLAT_NORMAL);
    assert_eq!(m.height.height_at(0, 0), 0.0);
    assert_eq!(m.notes.len(), 3, "{:?}", m.notes);
}

#[test]
fn a_normal_map_is_derived_from_height_when_missing() {
    let dir = temp_dir("derived");
    image::RgbImage::new(8, 8).save(dir.join("color.png")).unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(8, 8, |x, _| image::Luma([(x * 8000) as u16]))
        .save(dir.join("height.png"))
        .unwrap();
    let m = MaterialSpec::from_dir(&dir).unwrap().load().unwrap();
    // Height rising to the right tilts the normal towards -x: red below the flat 128.
    assert!(m.normal.mips[0][4 * 3] < 120, "{:?}", &m.normal.mips[0][..16]);
    assert!(m.notes.iter().any(|n| n.contains("derived")));
}

/// Writes `names` into a fresh folder as small images: RGB `rgb` each.
fn texture_set(name: &str, names: &[&str], rgb: [u8; 3]) -> PathBuf {
    let dir = temp_dir(name);
    for n in names {
        image::RgbImage::from_pixel(4, 4, image::Rgb(rgb)).save(dir.join(n)).unwrap();
    }
    dir
}

#[test]
fn an_ambientcg_set_loads_by_its_names() {
    let dir = texture_set(
        "ambientcg",
        &[
            "Bricks076_1K-JPG_Color.jpg",
            "Bricks076_1K-JPG_NormalGL.jpg",
            "Bricks076_1K-JPG_NormalDX.jpg",
            "Bricks076_1K-JPG_Displacement.jpg",
            "Bricks076_1K-JPG_Roughness.jpg",
            "Bricks076_1K-JPG_AmbientOcclusion.jpg",
            "Bricks076.png",
        ],
        [200, 60, 40],
    );
    let spec = MaterialSpec::from_dir(&dir).unwrap();
    let name = |p: &Option<PathBuf>| p.as_ref().unwrap().file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(name(&spec.color), "Bricks076_1K-JPG_Color.jpg");
    // Both conventions there: OpenGL's is taken, DirectX's noted.
    assert_eq!(
        (name(&spec.normal), spec.normal_convention),
        ("Bricks076_1K-JPG_NormalGL.jpg".into(), NormalConvention::OpenGl)
    );
    assert_eq!(name(&spec.height), "Bricks076_1K-JPG_Displacement.jpg");
    assert_eq!(spec.specular, None);
    let m = spec.load().unwrap();
    assert!(m.has_height);
    // No specular map: made from the roughness, 1 − roughness (the JPEG's grey, about 200),
    // and the roughness itself in the alpha, for the physically based models.
    let texel = &m.specular.mips[0][..4];
    assert!((50..=60).contains(&texel[0]), "specular {texel:?} from roughness 200");
    assert!((195..=205).contains(&texel[3]), "roughness {texel:?} in the alpha");
    for needle in [
        "1 − roughness",
        "Roughness.jpg: roughness, scaling the panel's",
        "NormalDX.jpg: normal (DirectX), not drawn with",
        "AmbientOcclusion.jpg: ambient occlusion",
    ] {
        assert!(m.notes.iter().any(|n| n.contains(needle)), "{needle}: {:?}", m.notes);
    }
}

#[test]
fn a_directx_normal_map_is_turned_to_opengl() {
    // Poly Haven's naming, the DirectX map alone: its green is flipped on load.
    let dir = texture_set("polyhaven", &["wall_diff_1k.png"], [90, 90, 90]);
    image::RgbImage::from_pixel(4, 4, image::Rgb([128, 40, 220])).save(dir.join("wall_nor_dx_1k.png")).unwrap();
    let spec = MaterialSpec::from_dir(&dir).unwrap();
    assert_eq!(spec.normal_convention, NormalConvention::DirectX);
    let m = spec.clone().load().unwrap();
    let texel = &m.normal.mips[0][..3];
    assert!(texel[1] > 200, "green {texel:?} not flipped");
    // --normal-convention gl keeps it as it is.
    let keep = MapOverrides { normal_convention: Some(NormalConvention::OpenGl), ..Default::default() };
    let as_gl = spec.with_overrides(&keep).load().unwrap();
    assert!(as_gl.normal.mips[0][1] < 60, "{:?}", &as_gl.normal.mips[0][..3]);
}

#[test]
fn two_resolutions_of_one_map_are_an_error_naming_both() {
    let dir = texture_set("resolutions", &["Rock_1K_Color.png", "Rock_2K_Color.png"], [1, 2, 3]);
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap_err());
    assert!(
        err.contains("2 colour maps") && err.contains("Rock_1K_Color.png") && err.contains("Rock_2K_Color.png"),
        "{err}"
    );
}

#[test]
fn unknown_names_list_the_bundled_materials() {
    let err = format!("{:#}", MaterialSpec::resolve("no-such-material").unwrap_err());
    assert!(err.contains("no-such-material") && err.contains("bricks"), "{err}");
}

#[test]
fn two_images_for_one_map_or_a_folder_named_like_one_are_errors() {
    let dir = temp_dir("twocolour");
    image::RgbImage::new(2, 2).save(dir.join("color.png")).unwrap();
    image::RgbImage::new(2, 2).save(dir.join("Colour.jpg")).unwrap();
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap_err());
    assert!(err.contains("2 colour maps") && err.contains("color.png") && err.contains("Colour.jpg"), "{err}");
    let dir = temp_dir("twonormal");
    image::RgbImage::new(2, 2).save(dir.join("color.png")).unwrap();
    image::RgbImage::new(2, 2).save(dir.join("normal.png")).unwrap();
    image::RgbImage::new(2, 2).save(dir.join("NORMAL.jpeg")).unwrap();
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap_err());
    assert!(err.contains("2 normal (OpenGL) maps"), "{err}");
    let dir = temp_dir("folder");
    std::fs::create_dir_all(dir.join("color.png")).unwrap();
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap_err());
    assert!(err.contains("a folder, not an image") && err.contains("color.png"), "{err}");
}

fn jpeg_bytes() -> Vec<u8> {
    let mut bytes = Vec::new();
    image::RgbImage::from_fn(16, 16, |x, y| image::Rgb([(x * 16) as u8, (y * 16) as u8, 7]))
        .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Jpeg)
        .unwrap();
    bytes
}

#[test]
fn a_jpeg_cut_in_its_image_data_is_an_error() {
    let bytes = jpeg_bytes();
    assert_eq!(sniff_jpeg(&bytes), Sniffed::Other);
    let dir = temp_dir("truncjpeg");
    let path = dir.join("color.jpg");
    std::fs::write(&path, &bytes[..bytes.len() - 8]).unwrap();
    // (The decoder alone, in its lenient mode, would fill the missing part with grey.)
    let err = format!("{:#}", MaterialSpec::from_dir(&dir).unwrap().load().err().expect("a truncated JPEG loaded"));
    assert!(err.contains("color.jpg") && err.contains("truncated"), "{err}");
}

#[test]
fn cmyk_jpegs_and_16_bit_grey_colour_maps_load_with_a_warning() {
    // The frame header of a 4-component JPEG, then a scan and the end marker.
    let mut cmyk = vec![0xFF, 0xD8, 0xFF, 0xC0, 0, 20, 8, 0, 8, 0, 8, 4];
    cmyk.extend_from_slice(&[1, 0x11, 0, 2, 0x11, 0, 3, 0x11, 0, 4, 0x11, 0]);
    cmyk.extend_from_slice(&[0xFF, 0xDA, 0, 2, 0x12, 0xFF, 0x00, 0x34, 0xFF, 0xD9]);
    assert_eq!(sniff_jpeg(&cmyk), Sniffed::JpegCmyk);
    assert_eq!(sniff_jpeg(&cmyk[..cmyk.len() - 2]), Sniffed::JpegTruncated);

    let dir = temp_dir("grey16");
    image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(4, 4, image::Luma([40000u16]))
        .save(dir.join("color.png"))
        .unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(4, 4, image::Luma([40000u16]))
        .save(dir.join("height.png"))
        .unwrap();
    let m = MaterialSpec::from_dir(&dir).unwrap().load().unwrap();
    let warnings: Vec<&String> = m.notes.iter().filter(|n| n.contains("16-bit greyscale")).collect();
    assert_eq!(warnings.len(), 1, "{:?}", m.notes);
    assert!(warnings[0].contains("color.png") && warnings[0].contains("colour map"), "{warnings:?}");
}

#[test]
fn overrides_replace_single_maps() {
    let spec = MaterialSpec { name: "x".into(), color: Some("a.png".into()), ..Default::default() };
    let o = MapOverrides { specular: Some("s.png".into()), ..Default::default() };
    let s = spec.with_overrides(&o);
    assert_eq!(s.color, Some("a.png".into()));
    assert_eq!(s.specular, Some("s.png".into()));
}

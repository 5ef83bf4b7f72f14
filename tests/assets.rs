//! The bundled assets are what their generators write, have the thesis' sizes and counts, and
//! tile seamlessly as committed.

use tessera::assets::assets_dir;
use tessera::assets::materials::BuiltinMaterial;
use tessera::assets::models::BuiltinModel;
use tessera::scene::mesh::Mesh;

#[test]
fn bundled_models_are_the_generators_output_with_the_thesis_triangle_counts() {
    for (model, triangles) in BuiltinModel::ALL.iter().zip([12, 1508, 5120, 8192]) {
        let path = assets_dir().join("models").join(format!("{}.obj", model.name()));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, model.obj_text(), "{} differs from `tessera gen-assets`", path.display());
        let mesh = Mesh::load(&path).unwrap();
        assert_eq!(mesh.triangle_count(), triangles, "{}", model.name());
        assert!(mesh.has_uvs && mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    }
}

/// Mean absolute difference between columns `a` and `b` (or rows, with `rows`) of a map.
fn line_step(img: &image::DynamicImage, a: u32, b: u32, rows: bool) -> f64 {
    let img = img.to_rgb16();
    let n = if rows { img.width() } else { img.height() };
    let mut sum = 0.0;
    for i in 0..n {
        let (pa, pb) =
            if rows { (img.get_pixel(i, a), img.get_pixel(i, b)) } else { (img.get_pixel(a, i), img.get_pixel(b, i)) };
        sum += pa.0.iter().zip(pb.0).map(|(x, y)| f64::from(x.abs_diff(y))).sum::<f64>();
    }
    sum / f64::from(n)
}

#[test]
fn bundled_materials_are_1024_square_and_tile_seamlessly() {
    for m in BuiltinMaterial::ALL {
        for map in ["color", "normal", "specular", "height"] {
            let path = assets_dir().join("materials").join(m.name()).join(format!("{map}.png"));
            let img = image::open(&path).unwrap();
            assert_eq!((img.width(), img.height()), (1024, 1024), "{}", path.display());
            for rows in [false, true] {
                let last = if rows { img.height() } else { img.width() } - 1;
                // The wrap-around step (last line to first) must look like any step inside the
                // image: no larger than the largest interior step, and near the mean one.
                let seam = line_step(&img, last, 0, rows);
                let interior: Vec<f64> = (0..last).step_by(7).map(|i| line_step(&img, i, i + 1, rows)).collect();
                let max = interior.iter().copied().fold(0.0, f64::max);
                let mean = interior.iter().sum::<f64>() / interior.len() as f64;
                assert!(
                    seam <= max && seam <= 3.0 * mean,
                    "{} {}: seam step {seam:.1}, interior mean {mean:.1}, max {max:.1}",
                    path.display(),
                    if rows { "rows" } else { "columns" }
                );
            }
        }
    }
}

#[test]
fn the_height_maps_keep_sixteen_bits() {
    for m in BuiltinMaterial::ALL {
        let path = assets_dir().join("materials").join(m.name()).join("height.png");
        let img = image::open(&path).unwrap();
        assert_eq!(img.color(), image::ColorType::L16, "{}", path.display());
        let distinct: std::collections::HashSet<u16> = img.to_luma16().into_raw().into_iter().collect();
        assert!(distinct.len() > 256, "{}: only {} height levels", path.display(), distinct.len());
    }
}

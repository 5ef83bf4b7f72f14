use super::*;

/// Every map of a material flattened to per-texel channel vectors in
/// [0, 1], so one routine can inspect them all.
fn channels(maps: &MaterialMaps) -> Vec<(&'static str, u32, Vec<Vec<f32>>)> {
    let size = maps.color.width();
    let collect =
        |f: &dyn Fn(u32, u32) -> Vec<f32>| (0..size * size).map(|i| f(i % size, i / size)).collect::<Vec<_>>();
    let rgb = |img: &RgbImage, x, y| img.get_pixel(x, y).0.iter().map(|&c| f32::from(c) / 255.0).collect();
    vec![
        ("color", size, collect(&|x, y| rgb(&maps.color, x, y))),
        ("normal", size, collect(&|x, y| rgb(&maps.normal, x, y))),
        ("specular", size, collect(&|x, y| vec![f32::from(maps.specular.get_pixel(x, y).0[0]) / 255.0])),
        ("height", size, collect(&|x, y| vec![f32::from(maps.height.get_pixel(x, y).0[0]) / 65535.0])),
    ]
}

fn mean_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(p, q)| (p - q).abs()).sum::<f32>() / a.len() as f32
}

#[test]
fn names_round_trip() {
    for material in BuiltinMaterial::ALL {
        assert_eq!(BuiltinMaterial::from_name(material.name()), Some(material));
    }
    assert_eq!(BuiltinMaterial::from_name("marble"), None);
}

/// A map that does not tile shows a jump at the border that is much larger
/// than the typical step between neighbouring columns or rows.
#[test]
fn maps_tile_seamlessly() {
    const SIZE: u32 = 64;
    for material in BuiltinMaterial::ALL {
        let maps = generate(material, SIZE);
        for (map, size, texels) in channels(&maps) {
            let at = |x: u32, y: u32| &texels[(y * size + x) as usize];
            let column_step = |x: u32| {
                let diffs: Vec<f32> = (0..size).map(|y| mean_abs_diff(at(x, y), at((x + 1) % size, y))).collect();
                diffs.iter().sum::<f32>() / size as f32
            };
            let row_step = |y: u32| {
                let diffs: Vec<f32> = (0..size).map(|x| mean_abs_diff(at(x, y), at(x, (y + 1) % size))).collect();
                diffs.iter().sum::<f32>() / size as f32
            };
            for (direction, step) in [("column", &column_step as &dyn Fn(u32) -> f32), ("row", &row_step)] {
                let interior: Vec<f32> = (0..size - 1).map(step).collect();
                let mean = interior.iter().sum::<f32>() / interior.len() as f32;
                let max = interior.iter().copied().fold(0.0, f32::max);
                let seam = step(size - 1);
                assert!(
                    seam <= max + 1e-6 && seam <= 3.0 * mean + 1e-6,
                    "{material:?} {map}: {direction} seam step {seam} vs interior \
                     mean {mean}, max {max}"
                );
            }
        }
    }
}

/// The sampled functions themselves have period 1, up to float rounding.
#[test]
fn samplers_are_periodic() {
    for material in BuiltinMaterial::ALL {
        let sampler = Sampler::new(material, 256);
        for i in 0..40 {
            for j in 0..40 {
                let (s, t) = ((i as f32 + 0.37) / 40.0, (j as f32 + 0.61) / 40.0);
                let base = sampler.sample(s, t);
                for (ds, dt) in [(1.0, 0.0), (0.0, 1.0), (-1.0, -1.0), (2.0, 1.0)] {
                    let shifted = sampler.sample(s + ds, t + dt);
                    let close = |a: f32, b: f32| (a - b).abs() < 2e-3;
                    assert!(
                        close(base.height, shifted.height)
                            && close(base.specular, shifted.specular)
                            && (0..3).all(|c| close(base.color[c], shifted.color[c])),
                        "{material:?} at ({s}, {t}) shifted by ({ds}, {dt}): \
                         {base:?} vs {shifted:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn generation_is_deterministic() {
    for material in BuiltinMaterial::ALL {
        let a = generate(material, 64);
        let b = generate(material, 64);
        assert_eq!(a.color, b.color);
        assert_eq!(a.normal, b.normal);
        assert_eq!(a.specular, b.specular);
        assert_eq!(a.height, b.height);
    }
}

#[test]
fn maps_have_requested_size_and_use_their_range() {
    for material in BuiltinMaterial::ALL {
        for size in [1, 2, 7, 64] {
            let maps = generate(material, size);
            assert_eq!(maps.color.dimensions(), (size, size));
            assert_eq!(maps.normal.dimensions(), (size, size));
            assert_eq!(maps.specular.dimensions(), (size, size));
            assert_eq!(maps.height.dimensions(), (size, size));
        }
        let maps = generate(material, 64);
        let heights: Vec<u16> = maps.height.pixels().map(|p| p.0[0]).collect();
        let (lo, hi) = (heights.iter().min().unwrap(), heights.iter().max().unwrap());
        assert!(*lo < 16384 && *hi > 45000, "{material:?}: heights {lo}..{hi}");
    }
}

fn height_image(size: u32, f: impl Fn(u32, u32) -> u16) -> ImageBuffer<Luma<u16>, Vec<u16>> {
    ImageBuffer::from_fn(size, size, |x, y| Luma([f(x, y)]))
}

#[test]
fn flat_height_gives_straight_up_normals() {
    let normal = normal_from_height(&height_image(8, |_, _| 40000), NORMAL_STRENGTH);
    assert!(normal.pixels().all(|p| p.0 == [128, 128, 255]));
}

#[test]
fn ramp_rising_to_the_right_tilts_towards_minus_x() {
    let step = 4000u16;
    let normal = normal_from_height(&height_image(16, |x, _| x as u16 * step), 4.0);
    let slope = 4.0 * f32::from(step) / 65535.0;
    let expected = ((-slope / (slope * slope + 1.0).sqrt() * 0.5 + 0.5) * 255.0).round() as u8;
    // Columns 0 and 15 see the wrap-around cliff of the ramp.
    for x in 1..15 {
        for y in 0..16 {
            let [r, g, b] = normal.get_pixel(x, y).0;
            assert_eq!((r, g), (expected, 128), "at ({x}, {y})");
            assert!(r < 128 && b < 255);
        }
    }
}

#[test]
fn ramp_rising_to_the_top_tilts_towards_minus_v() {
    let normal = normal_from_height(&height_image(16, |_, y| (15 - y) as u16 * 1000), 4.0);
    for x in 0..16 {
        for y in 1..15 {
            let [r, g, _] = normal.get_pixel(x, y).0;
            assert_eq!(r, 128, "at ({x}, {y})");
            assert!(g < 128, "green {g} at ({x}, {y})");
        }
    }
}

#[test]
fn written_files_read_back() {
    let dir = std::env::temp_dir().join(format!("tessera-materials-{}", std::process::id()));
    let maps = generate(BuiltinMaterial::Cobblestone, 16);
    write_material_dir(&dir, &maps).unwrap();
    let color = image::open(dir.join("color.png")).unwrap().to_rgb8();
    let normal = image::open(dir.join("normal.png")).unwrap().to_rgb8();
    let specular = image::open(dir.join("specular.png")).unwrap();
    let height = image::open(dir.join("height.png")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(color, maps.color);
    assert_eq!(normal, maps.normal);
    assert_eq!(specular.as_luma8(), Some(&maps.specular));
    assert_eq!(height.as_luma16(), Some(&maps.height));
}

//! The binary's contract: outputs, stats, and bad input as one error line with exit code 2.

#[path = "common/bracket.rs"]
mod bracket;

use bracket::Bracket;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tessera(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera")).args(args).env("RUST_LOG", "warn").output().expect("run tessera")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The lines tessera itself wrote: drivers may print their own noise (Mesa's WSI complains
/// when XDG_RUNTIME_DIR is unset), which is not ours to count.
fn own_error_lines(o: &Output) -> Vec<String> {
    stderr(o)
        .lines()
        .filter(|l| l.starts_with("error: ") && !l.contains("XDG_RUNTIME_DIR"))
        .map(str::to_string)
        .collect()
}

/// Exit code 2 and exactly one error line, which contains every `needles` string.
fn assert_bad_input(args: &[&str], needles: &[&str]) {
    let o = tessera(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let lines = own_error_lines(&o);
    assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: {:?} lacks {n:?}", lines[0]);
    }
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn out_of_range_values_are_rejected() {
    let out = temp("never.png");
    let out = out.to_str().unwrap();
    assert_bad_input(&["render", "--out", out, "--width", "0"], &["--width", "0"]);
    assert_bad_input(&["render", "--out", out, "--height", "99999"], &["--height"]);
    assert_bad_input(&["render", "--out", out, "--technique", "raytracing"], &["raytracing"]);
    assert_bad_input(&["render", "--out", out, "--specular-power", "NaN"], &["specular-power"]);
    assert_bad_input(&["render", "--out", out, "--model", ""], &["--model", "empty"]);
    assert_bad_input(&["render", "--out", out, "--lod-bias", "-4.5"], &["--lod-bias", "-4.5"]);
    assert_bad_input(
        &["render", "--out", out, "--lighting", "toon"],
        &["--lighting", "toon", "blinn-phong", "cook-torrance"],
    );
    assert_bad_input(&["render", "--out", out, "--roughness", "0"], &["--roughness", "0"]);
    assert_bad_input(&["render", "--out", out, "--metallic", "1.5"], &["--metallic", "1.5"]);
    assert!(!Path::new(out).exists());
}

#[test]
fn bad_models_are_one_clear_line() {
    let out = temp("m.png");
    let out = out.to_str().unwrap();
    assert_bad_input(&["render", "--out", out, "--model", "/no/such/model.obj"], &["/no/such/model.obj"]);
    let bad = temp("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 zero 0\nf 1 2 3\n").unwrap();
    assert_bad_input(&["render", "--out", out, "--model", bad.to_str().unwrap()], &["bad.obj", "malformed"]);
    let no_uv = temp("nouv.obj");
    std::fs::write(&no_uv, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_bad_input(
        &["render", "--out", out, "--model", no_uv.to_str().unwrap()],
        &["nouv.obj", "texture coordinates"],
    );
}

#[test]
fn bad_materials_are_one_clear_line() {
    let out = temp("t.png");
    let out = out.to_str().unwrap();
    let empty = temp("empty-material");
    std::fs::create_dir_all(&empty).unwrap();
    assert_bad_input(
        &["render", "--out", out, "--material", empty.to_str().unwrap()],
        &["empty-material", "no colour map"],
    );
    assert_bad_input(&["render", "--out", out, "--material", "marble"], &["marble"]);
    let broken = temp("broken.png");
    std::fs::write(&broken, b"\x89PNG\r\n\x1a\n not really").unwrap();
    assert_bad_input(&["render", "--out", out, "--color-map", broken.to_str().unwrap()], &["broken.png", "decode"]);
    assert_bad_input(&["render", "--out", out, "--height-map", "/no/height.png"], &["/no/height.png"]);
}

#[test]
fn no_gpu_adapter_is_one_clear_line() {
    let out = temp("nogpu.png");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["render", "--out", out.to_str().unwrap()])
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let lines = own_error_lines(&o);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].contains("no usable GPU adapter"), "{lines:?}");
}

#[test]
fn render_writes_a_png_and_stats_and_never_overwrites() {
    let out = temp("frame.png");
    let stats = temp("frame.json");
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_file(&stats);
    let args = [
        "render",
        "--model",
        "cylinder",
        "--technique",
        "blinn-phong",
        "--width",
        "96",
        "--height",
        "64",
        "--out",
        out.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ];
    let o = tessera(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (96, 64));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["triangles"], 1508);
    assert_eq!(json["technique"], "blinn-phong");
    assert_eq!(json["width"], 96);
    assert_eq!(json["height"], 64);
    assert!(json["adapter"].as_str().is_some_and(|a| !a.is_empty()));

    // Again without --force: refused, and the file is untouched.
    let before = std::fs::read(&out).unwrap();
    let o = tessera(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(own_error_lines(&o)[0].contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), before);
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(tessera(&forced).status.success());
}

#[test]
fn obj_materials_from_the_mtl_are_used_and_missing_ones_fall_back() {
    // Two groups: one names an MTL material whose maps exist, one a material the MTL lacks.
    let dir = temp("mtl-scene");
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([20, 200, 20])).save(dir.join("green.png")).unwrap();
    std::fs::write(dir.join("scene.mtl"), "newmtl green\nmap_Kd green.png\nnewmtl ghost\nmap_Kd missing.png\n")
        .unwrap();
    std::fs::write(
        dir.join("scene.obj"),
        "mtllib scene.mtl\nv -1 0 0\nv 0 0 0\nv 0 1 0\nv 1 0 0\nvt 0 0\nvt 1 0\nvt 1 1\n\
         g a\nusemtl green\nf 1/1 2/2 3/3\ng b\nusemtl ghost\nf 2/1 4/2 3/3\n",
    )
    .unwrap();
    let scene = tessera::scene::Scene::load(&tessera::scene::SceneSpec {
        model: tessera::scene::ModelChoice::File(dir.join("scene.obj")),
        ..Default::default()
    })
    .unwrap();
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["green", "bricks"]);
    assert_eq!(scene.part_materials, [0, 1]);
}

#[test]
fn gen_assets_writes_and_refuses_to_overwrite() {
    let dir = temp("generated");
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let o = tessera(&["gen-assets", "--out", d, "--size", "32"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "models/cube.obj",
        "models/cylinder.obj",
        "models/sphere.obj",
        "materials/bricks/height.png",
        "materials/cobblestone/normal.png",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert_bad_input(&["gen-assets", "--out", d, "--size", "32"], &["--force"]);
    assert!(tessera(&["gen-assets", "--out", d, "--size", "32", "--force"]).status.success());
}

#[test]
fn help_documents_every_subcommand() {
    let o = tessera(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for word in ["view", "render", "gen-assets"] {
        assert!(text.contains(word), "{text}");
    }
    let o = tessera(&["render", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for word in [
        "--model",
        "--material",
        "--color-map",
        "--normal-map",
        "--specular-map",
        "--height-map",
        "--technique",
        "--width",
        "--height",
        "--stats",
        "--force",
    ] {
        assert!(text.contains(word), "render --help lacks {word}");
    }
}

#[test]
fn virtual_texture_settings_are_checked() {
    let out = temp("vt.png");
    let out = out.to_str().unwrap();
    assert_bad_input(&["render", "--out", out, "--vt-slots", "1"], &["--vt-slots"]);
    assert_bad_input(&["render", "--out", out, "--vt", "maybe"], &["maybe"]);
    assert_bad_input(&["bench", "--vt", "maybe"], &["maybe"]);
    assert_bad_input(&["bench", "--anisotropy", "0"], &["--anisotropy"]);
    // 65536 slots need a 34816-texel cache, more than any GPU texture.
    assert_bad_input(&["render", "--out", out, "--vt-slots", "65536"], &["65536 slots"]);
    assert_bad_input(&["render", "--out", out, "--vt", "off", "--material", "procedural"], &["procedural", "--vt on"]);
    assert_bad_input(&["render", "--out", out, "--material", "procedural:1000"], &["power of two"]);
    assert!(!Path::new(out).exists());
}

/// `tessera render ARGS --out NAME.png --stats NAME.json --force`, which must succeed; returns
/// the stats.
fn render_stats(name: &str, args: &[&str]) -> serde_json::Value {
    let (out, stats) = (temp(&format!("{name}.png")), temp(&format!("{name}.json")));
    let mut all = vec!["render", "--out", out.to_str().unwrap(), "--stats", stats.to_str().unwrap(), "--force"];
    all.extend_from_slice(args);
    let o = tessera(&all);
    assert!(o.status.success(), "render {args:?}: {}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap()
}

/// `--backend` picks the adapter's backend, which the stats name; with `--backend vulkan` and
/// no Vulkan driver, GL is not tried instead.
#[test]
fn backend_picks_gl_or_vulkan() {
    for (backend, named) in [("gl", "(Gl)"), ("vulkan", "(Vulkan)")] {
        let json = render_stats(
            &format!("backend-{backend}"),
            &["--backend", backend, "--model", "cube", "--width", "64", "--height", "48"],
        );
        assert!(json["adapter"].as_str().unwrap().ends_with(named), "--backend {backend}: {json}");
    }
    let out = temp("backend-no-vulkan.png");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["render", "--backend", "vulkan", "--out", out.to_str().unwrap()])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(own_error_lines(&o).len(), 1, "{}", stderr(&o));
}

#[test]
fn render_stats_report_the_settled_virtual_texture() {
    let json = render_stats(
        "vt-stats",
        &["--material", "procedural:4096", "--vt-slots", "8", "--width", "200", "--height", "150"],
    );
    let vt = &json["vt"];
    assert_eq!(vt["settled"], true, "{json}");
    let m = &vt["materials"][0];
    // 8 slots pin only the two coarsest levels, so the view has to stream.
    assert_eq!(m["capacity"], 8);
    assert!(m["resident_pages"].as_u64().unwrap() <= 8);
    assert!(m["uploads_total"].as_u64().unwrap() > 0, "{m}");
    assert!(vt["frames_to_settle"].as_u64().unwrap() >= 2, "{vt}");
    assert_eq!(json["texture_bytes"], m["gpu_bytes"]);
}

#[test]
fn render_stats_report_adaptive_tessellation_and_tess_level_keeps_the_uniform_pattern() {
    let small =
        ["--model", "sphere", "--vt", "off", "--technique", "displacement", "--width", "160", "--height", "120"];
    let auto = render_stats("tess-auto", &small);
    let t = &auto["tessellation"];
    let by_level: Vec<u64> = t["patches_by_level"].as_array().unwrap().iter().map(|n| n.as_u64().unwrap()).collect();
    assert_eq!(by_level.len(), 7, "{auto}");
    // The default camera sees some of the sphere's 5120 patches; most others face away.
    let (drawn, culled) = (by_level.iter().sum::<u64>(), t["patches_culled"].as_u64().unwrap());
    assert_eq!(drawn + culled, 5120, "{auto}");
    assert!(culled > 0 && drawn > 0, "{auto}");
    assert_eq!(t["budget_scaled"], false);
    assert_eq!(auto["triangles"], t["triangles_wanted"], "{auto}");
    // `--tess 8`: the uniform pattern on every patch, and no adaptive report.
    let uniform = render_stats("tess-8", &[&small[..], &["--tess", "8"]].concat());
    assert!(uniform["tessellation"].is_null(), "{uniform}");
    assert_eq!(uniform["triangles"].as_u64(), Some(5120 * u64::from(tessera::tess::triangle_count(8))));
}

fn assert_ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: {}", stderr(o));
}

// `tessera bake` and `.tvt` page files: a baked material renders exactly like the material it
// came from, and damaged files or bad input are one clear error line.

fn bake(input: &str, out: &Path) {
    let o = tessera(&["bake", input, "--out", out.to_str().unwrap(), "--force"]);
    assert_ok(&o, &format!("bake {input}"));
}

fn render(material: &str, out: &Path) -> image::RgbaImage {
    let o = tessera(&[
        "render",
        "--material",
        material,
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert_ok(&o, &format!("render --material {material}"));
    image::open(out).unwrap().to_rgba8()
}

#[test]
fn a_baked_material_renders_exactly_like_its_source() {
    let tvt = temp("bricks.tvt");
    bake("bricks", &tvt);
    let direct = render("bricks", &temp("direct.png"));
    let paged = render(tvt.to_str().unwrap(), &temp("paged.png"));
    // Per-pixel tolerance 0: the page file holds the same texels, and the mips are made again
    // by the same code.
    BAKED.good("the bricks baked", largest_difference(&direct, &paged));
    let other = temp("cobblestone.tvt");
    bake("cobblestone", &other);
    let cobblestone = render(other.to_str().unwrap(), &temp("other.png"));
    BAKED.broken("the cobblestone baked", largest_difference(&direct, &cobblestone));
}

/// The largest difference of one channel of one pixel, in 8-bit levels.
fn largest_difference(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len(), "image sizes differ");
    f64::from(a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap())
}

const BAKED: Bracket = Bracket {
    name: "a baked material renders exactly like its source",
    metric: "largest channel difference in 8-bit levels",
    pass: 0.0,
    fail: 20.0,
    breakage: "another material's page file",
};

#[test]
fn bake_never_overwrites_without_force() {
    let tvt = temp("keep.tvt");
    std::fs::write(&tvt, b"mine").unwrap();
    assert_bad_input(&["bake", "bricks", "--out", tvt.to_str().unwrap()], &["keep.tvt", "--force"]);
    assert_eq!(std::fs::read(&tvt).unwrap(), b"mine");
}

#[test]
fn the_procedural_rock_bakes_and_renders() {
    let tvt = temp("rock.tvt");
    bake("procedural:512", &tvt);
    let img = render(tvt.to_str().unwrap(), &temp("rock.png"));
    let colours: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(colours.len() > 200, "{} colours", colours.len());
}

#[test]
fn damaged_page_files_are_one_clear_line() {
    let tvt = temp("damaged-source.tvt");
    bake("cobblestone", &tvt);
    let good = std::fs::read(&tvt).unwrap();
    let out = temp("never.png");
    let out = out.to_str().unwrap();

    let short = temp("short.tvt");
    std::fs::write(&short, &good[..good.len() / 2]).unwrap();
    assert_bad_input(&["render", "--out", out, "--material", short.to_str().unwrap()], &["short.tvt", "truncated"]);

    let flipped = temp("flipped.tvt");
    let mut b = good.clone();
    // One byte in a level-0 page (most of the data) and one in the coarsest page.
    let at = b.len() / 2;
    b[at] ^= 0x55;
    std::fs::write(&flipped, &b).unwrap();
    assert_bad_input(&["render", "--out", out, "--material", flipped.to_str().unwrap()], &["flipped.tvt", "checksum"]);
    let mut b = good.clone();
    let at = b.len() - 100;
    b[at] ^= 0x55;
    std::fs::write(&flipped, &b).unwrap();
    assert_bad_input(
        &["render", "--out", out, "--material", flipped.to_str().unwrap()],
        &["flipped.tvt", "checksum", "level 10"],
    );

    let foreign = temp("foreign.tvt");
    std::fs::write(&foreign, vec![7u8; 4096]).unwrap();
    assert_bad_input(&["render", "--out", out, "--material", foreign.to_str().unwrap()], &["foreign.tvt", "magic"]);

    let mut b = good;
    b[8] = 2;
    let newer = temp("newer.tvt");
    std::fs::write(&newer, &b).unwrap();
    assert_bad_input(&["render", "--out", out, "--material", newer.to_str().unwrap()], &["newer.tvt", "version 2"]);

    assert_bad_input(&["render", "--out", out, "--material", "/no/such.tvt"], &["/no/such.tvt"]);
    assert!(!std::path::Path::new(out).exists());
}

#[test]
fn bad_bake_input_is_one_clear_line() {
    let out = temp("never.tvt");
    let out = out.to_str().unwrap();
    assert_bad_input(&["bake", "/no/such/image.png", "--out", out], &["/no/such/image.png"]);
    assert_bad_input(&["bake", "procedural:1000", "--out", out], &["power of two"]);
    assert_bad_input(&["bake", "procedural:512", "--wrap", "clamp", "--out", out], &["repeat"]);
    assert_bad_input(&["bake", "bricks", "--max-memory", "0.001", "--out", out], &["needs about", "--max-memory"]);
    assert_bad_input(&["bake", "bricks", "--max-memory", "0", "--out", out], &["max-memory"]);
    let text = temp("not-an-image.png");
    std::fs::write(&text, "hello").unwrap();
    assert_bad_input(&["bake", text.to_str().unwrap(), "--out", out], &["not-an-image.png"]);
    assert!(!std::path::Path::new(out).exists());
}

#[test]
fn gen_image_writes_a_test_image_that_bakes_in_strips() {
    let png = temp("generated.png");
    let _ = std::fs::remove_file(&png);
    let o = tessera(&["gen-image", "300x200", "--out", png.to_str().unwrap()]);
    assert_ok(&o, "gen-image");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (300, 200));
    assert_eq!(img.get_pixel(7, 9).0, tessera::assets::big_image::texel(7, 9, 300, 200));
    let o = tessera(&["bake", png.to_str().unwrap(), "--out", temp("generated.tvt").to_str().unwrap(), "--force"]);
    assert_ok(&o, "bake of the generated image");
    assert!(stderr(&o).contains("in strips"), "a PNG bakes in strips: {}", stderr(&o));
    // Never over what the user has, and no size that is not one.
    assert_bad_input(&["gen-image", "300x200", "--out", png.to_str().unwrap()], &["generated.png", "--force"]);
    assert_bad_input(&["gen-image", "0x200", "--out", temp("never.png").to_str().unwrap()], &["'0'"]);
    assert_bad_input(&["gen-image", "300", "--out", temp("never.png").to_str().unwrap()], &["WxH"]);
}

#[test]
fn a_bake_that_fails_midway_leaves_the_target_as_it_was_and_no_partial_file() {
    // A PNG whose rows end early, baked with --force over an existing page file.
    let png = temp("cut-short.png");
    let full = temp("cut-short-full.png");
    image::RgbImage::from_fn(300, 300, |x, y| image::Rgb([(x * 7) as u8, (y * 3) as u8, (x ^ y) as u8]))
        .save(&full)
        .unwrap();
    let bytes = std::fs::read(&full).unwrap();
    std::fs::write(&png, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let target = temp("kept.tvt");
    std::fs::write(&target, b"the user's page file").unwrap();
    let o = tessera(&["bake", png.to_str().unwrap(), "--out", target.to_str().unwrap(), "--force"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("cut-short.png") && e.contains("row"), "{e}");
    assert_eq!(std::fs::read(&target).unwrap(), b"the user's page file");
    assert!(!target.with_extension("tvt.partial").exists(), "the partial page file was left behind");
}

#[test]
fn a_model_of_three_materials_pages_them_all() {
    let dir = temp("three-materials");
    std::fs::create_dir_all(&dir).unwrap();
    let mut mtl = String::new();
    for (i, rgb) in [[200u8, 30, 30], [30, 200, 30], [30, 30, 200]].iter().enumerate() {
        image::RgbImage::from_pixel(256, 256, image::Rgb(*rgb)).save(dir.join(format!("c{i}.png"))).unwrap();
        mtl += &format!("newmtl m{i}\nmap_Kd c{i}.png\n");
    }
    std::fs::write(dir.join("three.mtl"), mtl).unwrap();
    let mut obj = String::from("mtllib three.mtl\nvt 0 0\nvt 1 0\nvt 0 1\n");
    for i in 0..3 {
        let x = i as f32 * 2.0;
        obj += &format!(
            "v {x} 0 0\nv {} 0 0\nv {x} 1 0\nusemtl m{i}\nf {}/1 {}/2 {}/3\n",
            x + 1.0,
            3 * i + 1,
            3 * i + 2,
            3 * i + 3
        );
    }
    let model = dir.join("three.obj");
    std::fs::write(&model, obj).unwrap();
    // 48 slots, 16 a material: they pin only the levels of 16² texels and less, so every
    // material must stream the pages its triangle shows, found through its own id in the
    // feedback.
    let json = render_stats(
        "three",
        &["--model", model.to_str().unwrap(), "--width", "160", "--height", "120", "--vt-slots", "48"],
    );
    assert_eq!(json["materials"].as_array().unwrap().len(), 3, "{json}");
    assert_eq!(json["vt"]["materials"].as_array().unwrap().len(), 3, "{json}");
    assert_eq!(json["vt"]["settled"], true, "{json}");
    for m in json["vt"]["materials"].as_array().unwrap() {
        assert_eq!(m["capacity"], 16, "{m}");
        assert!(m["uploads_total"].as_u64().unwrap() > 0, "{m}");
    }
    // Red, green and blue triangles from left to right: each id found its own pages.
    let img = image::open(temp("three.png")).unwrap().to_rgb8();
    let mean_x = |c: usize| {
        let xs: Vec<u32> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| (0..3).all(|o| o == c || u32::from(p.0[c]) > 2 * u32::from(p.0[o]) + 20))
            .map(|(x, _, _)| x)
            .collect();
        assert!(xs.len() > 10, "only {} pixels of material {c}", xs.len());
        xs.iter().sum::<u32>() / xs.len() as u32
    };
    let (r, g, b) = (mean_x(0), mean_x(1), mean_x(2));
    assert!(r < g && g < b, "materials at x {r}, {g}, {b}");
}

/// The default scene (no `--model`, no `--material`) is the terrain in the procedural terrain,
/// displaced adaptively through the virtual texture, with its lakes drawn flat; without virtual
/// textures it wears the bundled bricks. The sphere wears the procedural rock.
#[test]
fn the_default_scene_is_the_displaced_terrain() {
    let small = ["--width", "160", "--height", "120"];
    let paged = render_stats("default-vt", &small);
    assert_eq!(paged["model"], "terrain");
    assert_eq!(paged["technique"], "displacement", "{paged}");
    assert_eq!(paged["materials"][0], "procedural terrain 131072²", "{paged}");
    assert_eq!(paged["vt"]["settled"], true, "{paged}");
    assert!(paged["tessellation"]["patches_flat"].as_u64().unwrap() > 0, "{paged}");
    let direct = render_stats("default-direct", &[&small[..], &["--vt", "off"]].concat());
    assert_eq!(direct["materials"][0], "bricks", "{direct}");
    let sphere = render_stats("default-sphere", &[&small[..], &["--model", "sphere"]].concat());
    assert_eq!(sphere["materials"][0], "procedural rock 131072²", "{sphere}");
    assert_eq!(sphere["technique"], "normal-map", "{sphere}");
    let cube = render_stats("default-cube", &[&small[..], &["--model", "cube"]].concat());
    assert_eq!(cube["materials"][0], "bricks", "{cube}");
}

#[test]
fn bench_techniques_reports_every_technique_against_the_truth() {
    let (json, plot) = (temp("bench-techniques.json"), temp("bench-techniques.png"));
    let _ = std::fs::remove_file(&json);
    let _ = std::fs::remove_file(&plot);
    let args = ["bench", "--techniques", "--quick", "--models", "cube", "--width", "64", "--height", "48", "--json"];
    let outputs = [json.to_str().unwrap(), "--plot", plot.to_str().unwrap()];
    let o = tessera(&[&args[..], &outputs[..]].concat());
    assert_ok(&o, "bench --techniques");
    // The scatter plot: a white chart with a mark in the series' colour for each technique.
    let chart = image::open(&plot).unwrap().to_rgb8();
    assert_eq!(chart.dimensions(), (960, 600));
    let marked = chart.pixels().filter(|p| p.0 != [255, 255, 255] && p.0[0] > 150 && p.0[1] < 80).count();
    assert!(marked > 9 * 30, "{marked} pixels of the cube's marks");
    // Neither output is overwritten without --force.
    let again = tessera(&[&args[..], &outputs[..]].concat());
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert_bad_input(&["bench", "--plot", plot.to_str().unwrap()], &["--techniques"]);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["technique"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "blinn-phong",
            "normal-map",
            "displacement, adaptive",
            "bump",
            "parallax",
            "steep-parallax",
            "pom",
            "pom-shadow",
            "displacement, level 64"
        ],
        "{report}"
    );
    let flip = |name: &str| rows.iter().find(|r| r["technique"] == name).unwrap()["flip"].as_f64().unwrap();
    // The truth at 1× is nearer the truth at 2× than a flat cube is.
    assert!(flip("displacement, level 64") < flip("blinn-phong"), "{report}");
    for r in rows {
        assert!(r["ms_per_frame"].as_f64().unwrap() > 0.0 && r["flip"].as_f64().unwrap() >= 0.0, "{r}");
    }
    let normal = rows.iter().find(|r| r["technique"] == "normal-map").unwrap();
    assert_eq!(normal["ratio_to_normal_mapping"].as_f64(), Some(1.0), "{normal}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().filter(|l| l.starts_with("| cube |")).count(), 9, "{stdout}");
}

#[test]
fn bench_vt_quick_reports_both_ways_of_asking_and_cpu_time() {
    let json = temp("bench-vt.json");
    let _ = std::fs::remove_file(&json);
    let args = ["bench", "--vt", "--quick", "--models", "cube", "--width", "64", "--height", "36", "--json"];
    let o = tessera(&[&args[..], &[json.to_str().unwrap()]].concat());
    assert_ok(&o, "bench --vt");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("| cube |")).collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    // model, test, then eight measured columns.
    assert!(rows.iter().all(|r| r.split('|').count() == 12), "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("Fly-through over the procedural rock")).count(), 2, "{stdout}");

    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cases = report["cases"].as_array().unwrap();
    let techniques: Vec<&str> = cases.iter().map(|c| c["technique"].as_str().unwrap()).collect();
    assert_eq!(techniques, ["normal mapping", "displacement, level 16"], "{report}");
    let positive = |v: &serde_json::Value| v.as_f64().is_some_and(|x| x > 0.0 && x.is_finite());
    for c in cases {
        for key in ["direct_ms", "virtual_ms", "separate_ms", "fps_ratio"] {
            assert!(positive(&c[key]), "{key}: {c}");
        }
        // Every thread's CPU time a frame, each way (Linux says it).
        for key in ["direct_ms", "virtual_ms", "separate_ms"] {
            assert!(positive(&c["cpu"][key]), "cpu {key}: {c}");
        }
        // Each pass's GPU time (lavapipe has timestamp queries), the separate feedback pass's too.
        for key in ["direct_draw_ms", "virtual_draw_ms", "separate_draw_ms", "separate_feedback_ms"] {
            assert!(positive(&c["gpu"][key]), "gpu {key}: {c}");
        }
    }
    for fly in [&report["fly_through"], &report["fly_through_separate"]] {
        assert_eq!(fly["frames"].as_u64(), Some(40), "{fly}");
        let p = ["latency_p50", "latency_p95", "latency_p99"].map(|k| fly[k].as_u64().unwrap());
        assert!(p[0] <= p[1] && p[1] <= p[2], "{fly}");
        assert!(fly["frames_to_settle"].as_u64().is_some_and(|f| (1..300).contains(&f)), "{fly}");
    }
}

#[test]
fn bench_report_writes_every_mode_beside_the_adapter_and_keeps_an_existing_folder() {
    let dir = temp("bench-report");
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.to_str().unwrap();
    let args = ["bench", "--quick", "--models", "cube", "--width", "64", "--height", "36", "--report", path];
    let o = tessera(&args);
    assert_ok(&o, "bench --report");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let report: serde_json::Value = serde_json::from_str(&read("report.json")).unwrap();
    let adapter = &report["adapter"];
    assert!(adapter["name"].as_str().is_some_and(|n| !n.is_empty()), "{adapter}");
    let limit = |name: &str| {
        let limits = adapter["limits"].as_array().unwrap();
        limits.iter().find(|l| l[0] == name).and_then(|l| l[1].as_u64())
    };
    assert!(limit("max_storage_buffer_binding_size").is_some_and(|v| v >= 128 << 20), "{adapter}");
    assert!(limit("max_bind_groups").is_some_and(|v| v >= 4), "{adapter}");
    // Each mode as it runs alone: Table 7.1's four tests and the adaptive row, the adaptive
    // table and its fly-through, virtual against direct, every technique.
    let cube_rows = |part: &serde_json::Value, key: &str| {
        part[key].as_array().map_or(0, |rows| rows.iter().filter(|r| r["model"] == "cube").count())
    };
    assert_eq!(cube_rows(&report["table-7.1"], "cases"), 5, "{}", report["table-7.1"]);
    assert!(cube_rows(&report["adaptive"], "rows") >= 4, "{}", report["adaptive"]);
    assert!(report["adaptive"]["fly_through"].is_object());
    assert_eq!(cube_rows(&report["vt"], "cases"), 2, "{}", report["vt"]);
    assert!(cube_rows(&report["techniques"], "rows") >= 8, "{}", report["techniques"]);
    let whole = read("report.md");
    for stem in ["table-7.1", "adaptive", "vt", "techniques"] {
        let own: serde_json::Value = serde_json::from_str(&read(&format!("{stem}.json"))).unwrap();
        assert_eq!(own, report[stem], "{stem}.json");
        let md = read(&format!("{stem}.md"));
        assert!(md.contains("| cube |") && whole.contains(md.trim()), "{stem}.md");
    }
    assert!(whole.contains("| max_bind_groups |"), "{whole}");
    // The folder now exists: kept, untouched, without --force.
    let before = read("report.json");
    assert_bad_input(&args, &[path, "--force"]);
    assert_eq!(read("report.json"), before);
}

#[test]
fn a_render_asking_for_adaptive_tessellation_it_cannot_have_says_so_in_one_line() {
    let gpu = tessera::gpu::GpuContext::headless().expect("an adapter");
    let limits = gpu.device.limits();
    // 2²⁴ triangles' emitted indices: 201 MB, over lavapipe's 128 MiB binding.
    if (1u64 << 24) * 12 <= limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) {
        eprintln!("this adapter binds every budget: nothing to refuse");
        return;
    }
    drop(gpu);
    let out = temp("adaptive-unavailable.png");
    let _ = std::fs::remove_file(&out);
    let args =
        ["render", "--model", "cube", "--technique", "displacement", "--tess", "auto", "--tess-budget", "16777216"];
    let out_arg = ["--out", out.to_str().unwrap()];
    assert_bad_input(&[&args[..], &out_arg].concat(), &["adaptive tessellation is unavailable", "--tess-budget"]);
    assert!(!out.exists(), "a uniform frame was written as the adaptive one");
}

#[test]
fn bench_quick_reports_every_case_of_its_models() {
    let json = temp("bench.json");
    let _ = std::fs::remove_file(&json);
    let args = ["bench", "--quick", "--models", "cube", "--width", "64", "--height", "36", "--json"];
    let o = tessera(&[&args[..], &[json.to_str().unwrap()]].concat());
    assert_ok(&o, "bench");
    // The Markdown table: one row per test of the cube, as Table 7.1 has.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("| cube |")).collect();
    // Table 7.1's four tests, then the adaptive row.
    assert_eq!(rows.len(), 5, "{stdout}");
    assert!(!stdout.lines().any(|l| l.starts_with("| sphere |") || l.starts_with("| cylinder |")), "{stdout}");

    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!((report["width"].as_u64(), report["height"].as_u64()), (Some(64), Some(36)), "{report}");
    assert_eq!((report["frames"].as_u64(), report["runs"].as_u64()), (Some(1), Some(1)), "{report}");
    assert_eq!(report["virtual_textures"], true);
    let cases = report["cases"].as_array().unwrap();
    let levels: Vec<u64> = cases.iter().map(|c| c["level"].as_u64().unwrap()).collect();
    assert_eq!(levels, [0, 1, 32, 64, 0]);
    let modes: Vec<&str> = cases.iter().map(|c| c["tessellation"].as_str().unwrap()).collect();
    assert_eq!(modes, ["none", "uniform", "uniform", "uniform", "adaptive"]);
    // Displacement is shaded as the viewer shades it: through the visibility buffer where its
    // triangles are small (`--shading auto`), at level 1 forward.
    let shading: Vec<&str> = cases.iter().map(|c| c["shading"].as_str().unwrap()).collect();
    assert_eq!(shading, ["forward", "forward", "visibility", "visibility", "visibility"]);
    for c in cases {
        let level = c["level"].as_u64().unwrap() as u32;
        let triangles = c["triangles_per_frame"].as_u64().unwrap();
        if c["tessellation"] == "adaptive" {
            // Culled patches draw nothing; the rest at least their one triangle.
            assert!((1..12 * u64::from(tessera::tess::triangle_count(64))).contains(&triangles), "{c}");
            assert!(c["thesis_fps_gtx970"].is_null(), "{c}");
        } else {
            let per_patch = if level == 0 { 1 } else { u64::from(tessera::tess::triangle_count(level)) };
            assert_eq!(triangles, 12 * per_patch, "{c}");
        }
        let (ms, fps) = (c["ms_per_frame"].as_f64().unwrap(), c["fps"].as_f64().unwrap());
        assert!(ms > 0.0 && ms.is_finite() && (fps * ms - 1000.0).abs() < 1e-6, "{c}");
        // The raw-triangle yardstick is drawn beside every displaced case, and the rates
        // follow from the times.
        let displaced = c["tessellation"] != "none";
        assert_eq!(c["raw_ms_per_frame"].as_f64().is_some_and(|r| r > 0.0), displaced, "{c}");
        let rate = c["mtri_per_s"].as_f64().unwrap();
        assert!((rate * ms * 1000.0 - triangles as f64).abs() < 1e-3 * triangles as f64, "{c}");
        if let Some(raw) = c["raw_ms_per_frame"].as_f64() {
            assert!((c["share_of_raw_rate"].as_f64().unwrap() - raw / ms).abs() < 1e-9, "{c}");
        }
    }
    assert_eq!(cases[0]["ratio_to_normal_mapping"].as_f64(), Some(1.0));

    // The report is the user's: a second run does not overwrite it.
    let before = std::fs::read(&json).unwrap();
    assert_bad_input(&[&args[..], &[json.to_str().unwrap()]].concat(), &["bench.json", "--force"]);
    assert_eq!(std::fs::read(&json).unwrap(), before);
}

#[test]
fn pattern_prints_the_counts_draws_the_svg_and_refuses_bad_levels() {
    use tessera::tess::general::{Spacing, TessLevels, tessellate};
    let svg = temp("pattern.svg");
    let _ = std::fs::remove_file(&svg);
    let path = svg.to_str().unwrap();
    let args = ["pattern", "--inner", "3", "--outer", "2,5,8", "--spacing", "fractional-odd", "--svg", path];
    let o = tessera(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let p = tessellate(TessLevels { outer: [2.0, 5.0, 8.0], inner: 3.0 }, Spacing::FractionalOdd);
    let printed = String::from_utf8_lossy(&o.stdout);
    let counts = format!("{} points, {} triangles", p.points.len(), p.triangles.len());
    assert!(printed.contains(&counts), "{printed} lacks {counts}");
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(drawn.matches("<polygon").count(), p.triangles.len());
    // Nothing a user made is overwritten without --force.
    assert_bad_input(&args, &[path, "--force"]);
    assert_bad_input(&["pattern", "--inner", "65", "--outer", "2,5,8"], &["--inner", "65"]);
    assert_bad_input(&["pattern", "--inner", "0", "--outer", "2,5,8"], &["--inner", "0"]);
    assert_bad_input(&["pattern", "--inner", "3", "--outer", "2,5"], &["--outer", "2,5"]);
    assert_bad_input(&["pattern", "--inner", "3", "--outer", "2,NaN,8"], &["--outer", "NaN"]);
    assert_bad_input(&["pattern", "--inner", "3", "--outer", "2,5,8", "--spacing", "odd"], &["--spacing", "odd"]);
}

#[test]
fn render_takes_a_background_a_camera_and_culling_of_its_own() {
    let out = temp("own-camera.png");
    let path = out.to_str().unwrap();
    let args = ["render", "--out", path, "--force", "--width", "96", "--height", "72", "--background", "255,0,255"];
    let camera = ["--camera", "0,3,0.5", "--look-at", "0,0,0", "--fov", "40", "--cull", "none"];
    let o = tessera(&[&args[..], &camera[..]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    // The background is the colour asked for, exactly (sRGB in, sRGB out).
    assert_eq!(img.get_pixel(0, 0).0, [255, 0, 255]);
    // The model, seen from above, fills the centre.
    assert_ne!(img.get_pixel(48, 36).0, [255, 0, 255]);
    // Straight down the Y axis: a view, not NaN (a blank frame).
    let o = tessera(&[&args[..], &["--camera", "0,4,0"][..]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_ne!(img.get_pixel(48, 36).0, [255, 0, 255], "looking straight down shows the model");
    // Bad values: one line, exit 2.
    assert_bad_input(&["render", "--out", path, "--background", "256,0,0"], &["--background", "256"]);
    assert_bad_input(&["render", "--out", path, "--background", "1,2"], &["--background", "1,2"]);
    assert_bad_input(&["render", "--out", path, "--camera", "1,NaN,2"], &["--camera", "NaN"]);
    assert_bad_input(&["render", "--out", path, "--fov", "180"], &["--fov", "180"]);
    assert_bad_input(&["render", "--out", path, "--camera", "0,0,0", "--look-at", "0,0,0"], &["--camera", "--look-at"]);
    assert_bad_input(&["render", "--out", path, "--cull", "front"], &["--cull", "front"]);
    assert_bad_input(&["render", "--out", path, "--shading", "deferred"], &["--shading", "deferred"]);
    assert_bad_input(&["render", "--out", path, "--backend", "metal"], &["--backend", "metal"]);
}

#[test]
fn render_takes_several_lights_and_an_ambient_term() {
    let render = |name: &str, extra: &[&str]| {
        let out = temp(name);
        let base = ["render", "--out", out.to_str().unwrap(), "--force", "--width", "96", "--height", "72"];
        let o = tessera(&[&base[..], &["--model", "cube", "--material", "bricks"][..], extra].concat());
        assert_eq!(o.status.code(), Some(0), "{extra:?}: {}", stderr(&o));
        image::open(&out).unwrap().to_rgb8()
    };
    let default = render("lights-default.png", &[]);
    // The default light spelt out, as angles and as a vector, is the default picture.
    let spelt = render("lights-sun.png", &["--light", "sun:35,40", "--ambient", "0.15"]);
    LIGHT_SPELLINGS.good("sun:35,40", largest_difference(&default, &spelt));
    let vector = render("lights-dir.png", &["--light", "dir:0.4393850,0.6427876,0.6275069@1#ffffff"]);
    LIGHT_SPELLINGS.good("dir: with the default's vector", largest_difference(&default, &vector));
    // A second light, a dimmer first one, no ambient: each changes the picture.
    let two = render("lights-two.png", &["--light", "sun:35,40", "--light", "point:1.2,0.8,1.4@3#ffb060"]);
    let dim = render("lights-dim.png", &["--light", "sun:35,40@0.5"]);
    let dark = render("lights-dark.png", &["--ambient", "0"]);
    for (name, img) in [("a point light added", &two), ("intensity 0.5", &dim), ("ambient 0", &dark)] {
        LIGHT_SPELLINGS.broken(name, largest_difference(&default, img));
    }
}

const LIGHT_SPELLINGS: Bracket = Bracket {
    name: "the default light spelt out is the default picture",
    metric: "largest channel difference in 8-bit levels",
    pass: 1.0,
    fail: 16.0,
    breakage: "a point light added; the light at half intensity; no ambient",
};

#[test]
fn a_height_technique_on_a_material_without_height_says_so_once() {
    let dir = temp("no-height-material");
    std::fs::create_dir_all(&dir).unwrap();
    let bricks = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/materials/bricks");
    std::fs::copy(bricks.join("color.png"), dir.join("color.png")).unwrap();
    let out = temp("no-height.png");
    let args = ["render", "--out", out.to_str().unwrap(), "--force", "--width", "64", "--height", "48"];
    let material = ["--model", "cube", "--material", dir.to_str().unwrap()];
    let warnings = |technique: &str| {
        let o = tessera(&[&args[..], &material[..], &["--technique", technique][..]].concat());
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stderr(&o)
            .lines()
            .filter(|l| l.contains("WARN") && l.contains("no height map"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let pom = warnings("pom");
    assert_eq!(pom.len(), 1, "{pom:?}");
    assert!(pom[0].contains("pom") && pom[0].contains("drawn as normal mapping"), "{pom:?}");
    assert!(warnings("normal-map").is_empty());
}

#[test]
fn gallery_draws_every_lighting_model_and_technique_labelled() {
    let out = temp("gallery.png");
    let _ = std::fs::remove_file(&out);
    let args = ["gallery", "--out", out.to_str().unwrap(), "--cell-width", "112", "--cell-height", "84"];
    let o = tessera(&args);
    assert_ok(&o, "gallery");
    let sheet = image::open(&out).unwrap().to_rgb8();
    // gallery.rs: a 26-pixel title, then per lighting model (5) a 50-pixel label over a row of
    // cells, one per technique (8).
    let (title, label, (w, h)) = (26, 50, (112, 84));
    assert_eq!(sheet.dimensions(), (8 * w, title + 5 * (label + h)));
    let background = [28, 31, 36];
    let differs = |x0: u32, y0: u32, w: u32, h: u32| {
        (y0..y0 + h)
            .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
            .filter(|&(x, y)| sheet.get_pixel(x, y).0 != background)
            .count()
    };
    let mut cells = Vec::new();
    for row in 0..5 {
        for column in 0..8 {
            let (x, y) = (column * w, title + row * (label + h));
            assert!(differs(x, y, w, label) > 40, "cell {row},{column}: no label");
            assert!(differs(x, y + label, w, h) > (w * h / 4) as usize, "cell {row},{column}: no model");
            let pixels: Vec<[u8; 3]> = (y + label..y + label + h)
                .flat_map(|py| (x..x + w).map(move |px| (px, py)))
                .map(|(px, py)| sheet.get_pixel(px, py).0)
                .collect();
            cells.push(pixels);
        }
    }
    // Each technique draws its own picture under a lighting model (below about 100 pixels a
    // cell, pom-shadow's shadows fall under one 8-bit step and it draws as pom), and each
    // lighting model its own row (a flat cube's faces may miss Phong's highlight, so single
    // cells of two models may agree).
    for row in cells.chunks(8) {
        for i in 0..8 {
            for j in i + 1..8 {
                assert!(row[i] != row[j], "techniques {i} and {j} drew the same picture");
            }
        }
    }
    let rows: Vec<Vec<[u8; 3]>> = cells.chunks(8).map(|r| r.concat()).collect();
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            assert!(rows[i] != rows[j], "lighting models {i} and {j} drew the same row");
        }
    }
    let stderr_text = stderr(&o);
    let labels: Vec<&str> = stderr_text.lines().filter(|l| l.contains(" · ") && l.contains("ms")).collect();
    assert_eq!(labels.len(), 40, "{stderr_text}");
    // Each cell's FLIP against the truth: under every lighting model, adaptive displacement
    // is nearer it than normal mapping, from the gallery's grazing view.
    let flip = |l: &str| l.rsplit("FLIP ").next().unwrap().trim().parse::<f64>().unwrap();
    for row in labels.chunks(8) {
        let of = |technique: &str| flip(row.iter().find(|l| l.contains(&format!(" · {technique} · "))).unwrap());
        assert!(of("displacement") < 0.8 * of("normal-map"), "{row:?}");
    }
    // Not overwritten without --force.
    assert_bad_input(&args, &[out.to_str().unwrap()]);
}

#[test]
fn vector_options_take_a_negative_first_value() {
    // Before, clap took `-1.5,...` for an unknown flag: "unexpected argument '-1' found".
    let (below, default) = (temp("camera-below.png"), temp("camera-default.png"));
    let base = ["render", "--model", "cube", "--material", "bricks", "--width", "64", "--height", "48", "--force"];
    let (below_path, default_path) = (below.to_str().unwrap(), default.to_str().unwrap());
    let o =
        tessera(&[&base[..], &["--camera", "-1.5,-0.8,1.2", "--look-at", "-0.1,0,0", "--out", below_path]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tessera(&[&base[..], &["--out", default_path]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    // The camera was taken: the view from below differs from the default one.
    let (a, b) = (image::open(&below).unwrap().to_rgb8(), image::open(&default).unwrap().to_rgb8());
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing > 64 * 48 / 10, "only {differing} pixels differ");
    // A malformed one is still one error line naming the option.
    assert_bad_input(&[&base[..], &["--camera", "-1.5,x,1", "--out", below_path]].concat(), &["--camera"]);
}

#[test]
fn the_viewer_without_a_display_says_so_in_one_plain_line() {
    for display in [None, Some(":97")] {
        let mut c = Command::new(env!("CARGO_BIN_EXE_tessera"));
        c.args(["view", "--model", "cube", "--frames", "1"]).env("RUST_LOG", "warn").env_remove("WAYLAND_DISPLAY");
        match display {
            Some(d) => c.env("DISPLAY", d),
            None => c.env_remove("DISPLAY"),
        };
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{display:?}: {}", stderr(&o));
        let lines = own_error_lines(&o);
        assert_eq!(lines.len(), 1, "{display:?}: {lines:?}");
        let needles: &[&str] = match display {
            None => &["no display", "DISPLAY", "WAYLAND_DISPLAY", "tessera render"],
            Some(_) => &["cannot open a window"],
        };
        for n in needles {
            assert!(lines[0].contains(n), "{display:?}: {:?} lacks {n:?}", lines[0]);
        }
        // No source file of ours or of a dependency.
        assert!(!lines[0].contains(".rs") && !lines[0].contains("registry"), "{:?}", lines[0]);
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

/// Writes a path of the cube seen from `eyes`, half a second apart, looking at its centre.
fn write_path(file: &Path, eyes: &[[f32; 3]]) {
    use tessera::scene::camera::Camera;
    use tessera::scene::path::{CameraPath, PathFrame};
    let frame = |(i, eye): (usize, &[f32; 3])| {
        let camera = Camera::looking_at((*eye).into(), glam::Vec3::ZERO, 50f32.to_radians());
        PathFrame::of(i as f32 * 0.5, &camera)
    };
    std::fs::write(file, CameraPath { frames: eyes.iter().enumerate().map(frame).collect() }.to_json()).unwrap();
}

const REPLAYED: Bracket = Bracket {
    name: "a replayed path's frame is the view from its camera",
    metric: "largest channel difference in 8-bit levels",
    pass: 2.0,
    fail: 20.0,
    breakage: "the next frame's camera",
};

#[test]
fn render_path_draws_each_camera_and_resamples_by_frame_rate() {
    let eyes = [[2.5, 1.5, 2.5], [3.0, 1.2, 1.5], [3.2, 1.0, 0.5]];
    let file = temp("cube-path.json");
    write_path(&file, &eyes);
    let (file, dir) = (file.to_str().unwrap(), temp("replay"));
    let _ = std::fs::remove_dir_all(&dir);
    let size = ["--model", "cube", "--width", "96", "--height", "64"];
    let o = tessera(&[&["render", "--path", file, "--out", dir.to_str().unwrap()][..], &size].concat());
    assert_ok(&o, "render --path");
    let frame = |i: usize| image::open(dir.join(format!("frame-{i:04}.png"))).unwrap().to_rgba8().into_raw();
    assert!(!dir.join("frame-0003.png").exists(), "a path of three frames drew more");
    let single = temp("replay-single.png");
    let eye = eyes[1].map(|v| v.to_string()).join(",");
    let args = ["render", "--camera", &eye, "--look-at", "0,0,0", "--fov", "50", "--out", single.to_str().unwrap()];
    assert_ok(&tessera(&[&args[..], &size, &["--force"]].concat()), "render --camera");
    let single = image::open(&single).unwrap().to_rgba8().into_raw();
    REPLAYED.good("frame 1 against its camera's render", largest_difference(&frame(1), &single));
    REPLAYED.broken("frame 2 against frame 1's camera", largest_difference(&frame(2), &single));

    // One second at 4 frames a second: 5 frames, the first and last the path's own.
    let resampled = temp("replay-4fps");
    let _ = std::fs::remove_dir_all(&resampled);
    let args = ["render", "--model", "cube", "--width", "32", "--height", "24", "--path", file, "--fps", "4", "--out"];
    let o = tessera(&[&args[..], &[resampled.to_str().unwrap()]].concat());
    assert_ok(&o, "render --path --fps 4");
    assert!(resampled.join("frame-0004.png").exists() && !resampled.join("frame-0005.png").exists());

    // Nothing drawn is overwritten, and a path that is no path is one error line.
    assert_bad_input(&["render", "--path", file, "--out", dir.to_str().unwrap()], &["frame-0000.png", "--force"]);
    let out = temp("never-replayed").to_str().unwrap().to_string();
    for (text, says) in [
        ("{\"frames\": [", "EOF"),
        ("{\"frames\": []}", "no frames"),
        ("{\"frames\": [{\"time\": NaN}]}", "expected value"),
    ] {
        let bad = temp("bad-path.json");
        std::fs::write(&bad, text).unwrap();
        assert_bad_input(&["render", "--path", bad.to_str().unwrap(), "--out", &out], &["not a camera path", says]);
        assert_bad_input(&["bench", "--path", bad.to_str().unwrap()], &["not a camera path", says]);
    }
    assert_bad_input(&["render", "--path", "nowhere.json", "--out", &out], &["nowhere.json", "cannot read"]);
    assert!(!Path::new(&out).exists(), "a bad path made its output folder");
}

#[test]
fn bench_path_times_a_technique_along_the_path() {
    let file = temp("bench-path.json");
    write_path(&file, &[[0.0, 0.6, 1.2], [0.2, 0.4, 0.8], [0.3, 0.3, 0.4]]);
    let json = temp("bench-path-out.json");
    let _ = std::fs::remove_file(&json);
    let args = ["bench", "--quick", "--width", "64", "--height", "36", "--technique", "normal-map", "--json"];
    let o = tessera(&[&args[..], &[json.to_str().unwrap(), "--path", file.to_str().unwrap()]].concat());
    assert_ok(&o, "bench --path");
    let flight: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(flight["technique"], "normal-map", "{flight}");
    let frames = flight["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3, "{flight}");
    assert!(frames.iter().all(|f| f["ms"].as_f64().unwrap() > 0.0 && f["triangles"].as_u64().unwrap() > 0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("normal-map, 3 frames"));
}

const AGAINST_TRUTH: Bracket = Bracket {
    name: "render --flip-against truth finds uniform level 64 near the truth",
    metric: "mean FLIP over the model against the truth at 320×180",
    pass: 0.15,
    fail: 0.2,
    breakage: "normal mapping instead",
};

#[test]
fn render_measures_flip_against_the_truth_as_bench_techniques_does() {
    let json = temp("techniques-truth.json");
    let bench = ["bench", "--techniques", "--quick", "--models", "sphere", "--force", "--json"];
    assert_ok(&tessera(&[&bench[..], &[json.to_str().unwrap()]].concat()), "bench --techniques");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let bench_flip = |technique: &str| {
        let rows = report["rows"].as_array().unwrap();
        rows.iter().find(|r| r["technique"] == technique).unwrap()["flip"].as_f64().unwrap()
    };
    let measure = |technique: &[&str], name: &str| {
        let (out, map, stats) =
            (temp(&format!("{name}.png")), temp(&format!("{name}-flip.png")), temp(&format!("{name}.json")));
        let paths = [out.to_str().unwrap(), map.to_str().unwrap(), stats.to_str().unwrap()];
        let args = ["render", "--model", "sphere", "--vt", "off", "--width", "320", "--height", "180", "--force"];
        let against = ["--out", paths[0], "--flip-against", "truth", "--flip-map", paths[1], "--stats", paths[2]];
        let o = tessera(&[&args[..], technique, &against].concat());
        assert_ok(&o, &format!("render --flip-against truth, {name}"));
        let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        let flip = stats["flip"].as_f64().unwrap();
        let printed = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(printed.contains(&format!("{flip:.4} mean over the model")), "{printed}");
        let map = image::open(&map).unwrap().to_rgb8();
        assert_eq!(map.dimensions(), (320, 180));
        assert!(map.pixels().any(|p| p.0.iter().any(|&c| c > 40)), "{name}: the FLIP map is black");
        flip
    };
    let level_64 = measure(&["--technique", "displacement", "--tess", "64", "--shading", "forward"], "truth-64");
    let normal_map = measure(&["--technique", "normal-map"], "truth-nm");
    // The same figure as the benchmark's, for the same case.
    assert!((level_64 - bench_flip("displacement, level 64")).abs() < 1e-4, "{level_64} against {report}");
    assert!((normal_map - bench_flip("normal-map")).abs() < 1e-4, "{normal_map} against {report}");
    AGAINST_TRUTH.good("uniform level 64", level_64);
    AGAINST_TRUTH.broken("normal mapping", normal_map);

    let out = temp("never-flipped.png");
    let out = out.to_str().unwrap();
    assert_bad_input(&["render", "--out", out, "--flip-against", "nowhere.png"], &["nowhere.png", "cannot read"]);
    let small = temp("truth-nm.png");
    let args = ["render", "--model", "sphere", "--out", out, "--width", "64", "--height", "36", "--flip-against"];
    assert_bad_input(&[&args[..], &[small.to_str().unwrap()]].concat(), &["320×180, not the frame's 64×36"]);
    assert_bad_input(&["render", "--out", out, "--flip-map", "m.png"], &["--flip-against"]);
    assert!(!Path::new(out).exists());
}

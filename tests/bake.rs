//! `tessera bake` and `.tvt` page files through the binary: a baked material renders exactly
//! like the material it came from, and damaged files or bad input are one clear error line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tessera(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera")).args(args).env("RUST_LOG", "warn").output().expect("run tessera")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-bake-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: {}", stderr(o));
}

/// Exit code 2 and exactly one `error:` line of ours, containing every needle.
fn assert_bad(args: &[&str], needles: &[&str]) {
    let o = tessera(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let text = stderr(&o);
    let lines: Vec<&str> =
        text.lines().filter(|l| l.starts_with("error: ") && !l.contains("XDG_RUNTIME_DIR")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: {text}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: {:?} lacks {n:?}", lines[0]);
    }
    assert!(!text.contains("panicked"), "{text}");
}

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
    let worst = direct.as_raw().iter().zip(paged.as_raw()).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    eprintln!("bricks direct vs baked page file: largest channel difference {worst}");
    assert_eq!(worst, 0);
}

#[test]
fn bake_never_overwrites_without_force() {
    let tvt = temp("keep.tvt");
    std::fs::write(&tvt, b"mine").unwrap();
    assert_bad(&["bake", "bricks", "--out", tvt.to_str().unwrap()], &["keep.tvt", "--force"]);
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
    assert_bad(&["render", "--out", out, "--material", short.to_str().unwrap()], &["short.tvt", "truncated"]);

    let flipped = temp("flipped.tvt");
    let mut b = good.clone();
    // One byte in a level-0 page (most of the data) and one in the coarsest page.
    let at = b.len() / 2;
    b[at] ^= 0x55;
    std::fs::write(&flipped, &b).unwrap();
    assert_bad(&["render", "--out", out, "--material", flipped.to_str().unwrap()], &["flipped.tvt", "checksum"]);
    let mut b = good.clone();
    let at = b.len() - 100;
    b[at] ^= 0x55;
    std::fs::write(&flipped, &b).unwrap();
    assert_bad(
        &["render", "--out", out, "--material", flipped.to_str().unwrap()],
        &["flipped.tvt", "checksum", "level 10"],
    );

    let foreign = temp("foreign.tvt");
    std::fs::write(&foreign, vec![7u8; 4096]).unwrap();
    assert_bad(&["render", "--out", out, "--material", foreign.to_str().unwrap()], &["foreign.tvt", "magic"]);

    let mut b = good;
    b[8] = 2;
    let newer = temp("newer.tvt");
    std::fs::write(&newer, &b).unwrap();
    assert_bad(&["render", "--out", out, "--material", newer.to_str().unwrap()], &["newer.tvt", "version 2"]);

    assert_bad(&["render", "--out", out, "--material", "/no/such.tvt"], &["/no/such.tvt"]);
    assert!(!std::path::Path::new(out).exists());
}

#[test]
fn bad_bake_input_is_one_clear_line() {
    let out = temp("never.tvt");
    let out = out.to_str().unwrap();
    assert_bad(&["bake", "/no/such/image.png", "--out", out], &["/no/such/image.png"]);
    assert_bad(&["bake", "procedural:1000", "--out", out], &["power of two"]);
    assert_bad(&["bake", "procedural:512", "--wrap", "clamp", "--out", out], &["repeat"]);
    assert_bad(&["bake", "bricks", "--max-memory", "0.001", "--out", out], &["needs about", "--max-memory"]);
    assert_bad(&["bake", "bricks", "--max-memory", "0", "--out", out], &["max-memory"]);
    let text = temp("not-an-image.png");
    std::fs::write(&text, "hello").unwrap();
    assert_bad(&["bake", text.to_str().unwrap(), "--out", out], &["not-an-image.png"]);
    assert!(!std::path::Path::new(out).exists());
}

//! Inputs that claim huge sizes are refused before anything that size is allocated: one
//! `error:` line naming the size, exit code 2, no panic, and the process's peak resident set
//! (measured by `wait4` on the child) under [`RSS_CAP_KIB`] ([`RSS_CAP_WITH_GPU_KIB`] for the
//! frame size, refused once the GPU is open).
//!
//! | case | refused by | at |
//! |---|---|---|
//! | a PNG header of 100 000 × 100 000 | `TextureData::from_reader`: more than `MAX_TEXELS` (16384²) | the IHDR, before decoding |
//! | an OBJ of 10⁸ faces (800 MB, made here, deleted after) | `scan_obj`: more than `MAX_OBJ_TRIANGLES` (2²³) | line 2²³ + 4 of the pre-scan, before tobj |
//! | a `.tvt` header of 1048576² texels (26 TB of pages, a 5.7 GB index) | `PageFile::open`: index over `MAX_INDEX_BYTES` | the header |
//! | `--width 16384 --height 16384 --msaa 8` | `check_frame_size`: targets over `MAX_TARGET_BYTES` (4 GiB) | before the renderer and any target |
//! | a mesh of 2²⁸ + 1 triangles at `--tess 64` (over the triangle budget even at level 1), streamed through a FIFO | `scan_obj`, as above | before tobj |

use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use tessera::scene::mesh::MAX_OBJ_TRIANGLES;
use tessera::tess::{TRIANGLE_BUDGET, budgeted_level, triangle_count};

/// The most a refusal before the GPU is opened (image, OBJ, page file) may take, in KiB of
/// peak resident set: 64 MiB. Measured here: 7 to 12 MiB.
const RSS_CAP_KIB: i64 = 64 * 1024;
/// The most the frame-size refusal may take, which comes after the GPU device exists (its
/// driver's memory included): 512 MiB. Measured here, on lavapipe: 79 MiB. Either cap is far
/// below the gigabytes any of these inputs would take if they were allocated.
const RSS_CAP_WITH_GPU_KIB: i64 = 512 * 1024;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// What one run of tessera did.
struct Run {
    code: Option<i32>,
    stderr: String,
    /// Peak resident set of the child, KiB (`ru_maxrss` from `wait4`).
    max_rss_kib: i64,
}

/// Runs tessera and waits for it with `wait4`, which gives this child's own resource usage
/// (`getrusage(RUSAGE_CHILDREN)` would mix in the children of the other tests).
// The child is reaped by `wait4`, which `Child::wait` cannot replace (it gives no rusage).
#[allow(clippy::zombie_processes)]
fn tessera(args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run tessera");
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: plain FFI calls on a zeroed rusage and our own child's pid.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4: {}", std::io::Error::last_os_error());
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Run { code, stderr, max_rss_kib: usage.ru_maxrss }
}

/// The lines tessera itself wrote (drivers may add their own noise).
fn own_error_lines(run: &Run) -> Vec<String> {
    run.stderr
        .lines()
        .filter(|l| l.starts_with("error: ") && !l.contains("XDG_RUNTIME_DIR"))
        .map(str::to_string)
        .collect()
}

/// Exit code 2, exactly one error line containing every `needles` string, no panic, and a peak
/// resident set under `cap_kib`. Returns the error line.
fn assert_refused(case: &str, args: &[&str], needles: &[&str], cap_kib: i64) -> String {
    let run = tessera(args);
    let lines = own_error_lines(&run);
    println!("{case}: peak RSS {} KiB ({:.1} MiB); {lines:?}", run.max_rss_kib, run.max_rss_kib as f64 / 1024.0);
    assert_eq!(run.code, Some(2), "{case}: {}", run.stderr);
    assert_eq!(lines.len(), 1, "{case}: {lines:?}");
    for n in needles {
        assert!(lines[0].contains(n), "{case}: {:?} lacks {n:?}", lines[0]);
    }
    assert!(!run.stderr.contains("panicked"), "{case}: {}", run.stderr);
    assert!(run.max_rss_kib < cap_kib, "{case}: peak RSS {} KiB, over the cap of {cap_kib} KiB", run.max_rss_kib);
    lines[0].clone()
}

fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32fast::hash(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

#[test]
fn a_png_header_of_100000_squared_is_refused_before_decoding() {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    // 8-bit RGBA, deflate, adaptive filters, not interlaced.
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    png_chunk(&mut png, b"IHDR", &ihdr);
    // A zlib stream of nothing: header, one empty final fixed-Huffman block, Adler-32 of "".
    png_chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    png_chunk(&mut png, b"IEND", &[]);
    let path = temp("huge.png");
    std::fs::write(&path, &png).unwrap();
    let out = temp("never-png.png");
    assert_refused(
        "PNG 100000×100000",
        &["render", "--out", out.to_str().unwrap(), "--color-map", path.to_str().unwrap()],
        &["huge.png", "100000×100000", "colour map"],
        RSS_CAP_KIB,
    );
    assert!(!out.exists());
}

/// Deletes a file when dropped, so a failed assertion leaves no 800 MB file behind.
struct Remove(PathBuf);

impl Drop for Remove {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn an_obj_of_a_hundred_million_faces_is_refused_by_the_pre_scan() {
    const FACES: u64 = 100_000_000;
    const HEAD: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n";
    let path = temp("hundred-million.obj");
    let _remove = Remove(path.clone());
    let started = std::time::Instant::now();
    {
        let mut f = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(&path).unwrap());
        f.write_all(HEAD).unwrap();
        let chunk = b"f 1 2 3\n".repeat(1 << 20);
        let mut left = FACES;
        while left > 0 {
            let n = left.min(1 << 20);
            f.write_all(&chunk[..(n * 8) as usize]).unwrap();
            left -= n;
        }
        f.flush().unwrap();
    }
    assert_eq!(std::fs::metadata(&path).unwrap().len(), HEAD.len() as u64 + FACES * 8);
    let written = started.elapsed().as_secs_f64();
    let out = temp("never-obj.png");
    let line = assert_refused(
        "OBJ of 10^8 faces",
        &["render", "--out", out.to_str().unwrap(), "--model", path.to_str().unwrap()],
        &["hundred-million.obj", "more than 8388608 triangles"],
        RSS_CAP_KIB,
    );
    println!("written in {written:.2} s, refused in {:.2} s: {line}", started.elapsed().as_secs_f64() - written);
    assert!(!out.exists());
}

/// The header of a page file (see `src/vt/page_file.rs`) of `size`² texels, every map paged,
/// with a right checksum, followed by nothing.
fn tvt_header(size: u32) -> Vec<u8> {
    let layout = tessera::vt::layout::VtLayout::new(size, size, tessera::vt::layout::Wrap::Repeat).unwrap();
    let mut h = vec![0u8; 64];
    h[0..8].copy_from_slice(b"TSVTPAGE");
    h[8..12].copy_from_slice(&tessera::vt::page_file::VERSION.to_le_bytes());
    h[12..16].copy_from_slice(&size.to_le_bytes());
    h[16..20].copy_from_slice(&size.to_le_bytes());
    h[20..24].copy_from_slice(&layout.levels.to_le_bytes());
    h[24..26].copy_from_slice(&(tessera::vt::layout::PAGE_PAYLOAD as u16).to_le_bytes());
    h[26..28].copy_from_slice(&(tessera::vt::layout::PAGE_BORDER as u16).to_le_bytes());
    h[32..40].copy_from_slice(&layout.page_count().to_le_bytes());
    let crc = crc32fast::hash(&h[..60]);
    h[60..64].copy_from_slice(&crc.to_le_bytes());
    h
}

#[test]
fn a_page_file_claiming_terabytes_is_refused_by_its_header() {
    let path = temp("huge.tvt");
    std::fs::write(&path, tvt_header(1 << 20)).unwrap();
    let out = temp("never-tvt.png");
    assert_refused(
        ".tvt of 1048576² texels",
        &["render", "--out", out.to_str().unwrap(), "--material", path.to_str().unwrap()],
        &["huge.tvt", "1048576×1048576", "page index", "TB of page data"],
        RSS_CAP_KIB,
    );
    assert!(!out.exists());
}

#[test]
fn a_frame_of_16384_squared_with_8x_msaa_is_refused_before_any_target() {
    let out = temp("never-msaa.png");
    assert_refused(
        "16384×16384 with --msaa 8",
        &["render", "--out", out.to_str().unwrap(), "--width", "16384", "--height", "16384", "--msaa", "8"],
        &["16384×16384", "MSAA", "GiB"],
        RSS_CAP_WITH_GPU_KIB,
    );
    assert!(!out.exists());
}

/// The largest mesh the loader lets through fits the triangle budget at level 1, so the
/// budgeted level always exists; a mesh over the budget even at level 1 (2²⁸ + 1 triangles) is
/// refused by the loader while it is still streaming in.
#[test]
fn a_mesh_over_every_tessellation_budget_never_reaches_the_renderer() {
    assert!(MAX_OBJ_TRIANGLES * u64::from(triangle_count(1)) <= TRIANGLE_BUDGET);
    let level = budgeted_level(64, MAX_OBJ_TRIANGLES);
    assert!(level >= 1 && MAX_OBJ_TRIANGLES * u64::from(triangle_count(level)) <= TRIANGLE_BUDGET, "{level}");
    assert!(MAX_OBJ_TRIANGLES * u64::from(triangle_count(level + 1)) > TRIANGLE_BUDGET, "{level}");

    // 2²⁸ + 1 triangles streamed through a FIFO, so nothing that size exists on disk.
    let fifo = temp("over-budget.obj");
    let _ = std::fs::remove_file(&fifo);
    let _remove = Remove(fifo.clone());
    let c_path = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a plain FFI call with a valid C string.
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0, "{}", std::io::Error::last_os_error());
    let writer_path = fifo.clone();
    let writer = std::thread::spawn(move || -> u64 {
        // Blocks until tessera opens the FIFO; the writes fail (EPIPE) once it stops reading.
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&writer_path) else { return 0 };
        if f.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n").is_err() {
            return 0;
        }
        let chunk = b"f 1 2 3\n".repeat(1 << 16);
        let faces = TRIANGLE_BUDGET + 1;
        let mut sent = 0u64;
        while sent < faces {
            let n = (faces - sent).min(1 << 16);
            if f.write_all(&chunk[..(n * 8) as usize]).is_err() {
                break;
            }
            sent += n;
        }
        sent
    });
    let out = temp("never-tess.png");
    assert_refused(
        "mesh of 2^28+1 triangles at --tess 64",
        &[
            "render",
            "--out",
            out.to_str().unwrap(),
            "--model",
            fifo.to_str().unwrap(),
            "--technique",
            "displacement",
            "--tess",
            "64",
        ],
        &["over-budget.obj", "more than 8388608 triangles"],
        RSS_CAP_KIB,
    );
    // Should tessera have failed before opening the FIFO, unblock the writer's open.
    let _ = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(&fifo);
    let sent = writer.join().unwrap();
    assert!(sent < TRIANGLE_BUDGET, "the loader read all {sent} faces");
    assert!(!out.exists());
}

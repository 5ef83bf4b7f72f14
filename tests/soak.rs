//! `tessera soak`: a short run follows its seeded path with no validation error, does every
//! kind of change it promises (reloads, resizes, the refused broken shader edit), and two runs
//! with one seed follow one path while another seed follows another.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

/// A folder of this test's own (tests run in parallel), removed by the test when it passes.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-soak-test-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn soak(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .arg("soak")
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run tessera")
}

/// A short soak (smaller targets and displaced meshes than the default, to keep the test
/// quick) that must pass; returns its JSON report.
fn run(dir: &std::path::Path, seed: u64) -> Value {
    let json = dir.join(format!("seed{seed}.json"));
    let _ = std::fs::remove_file(&json);
    let seed = seed.to_string();
    let o = soak(&[
        "--frames",
        "40",
        "--seed",
        &seed,
        "--max-size",
        "160",
        "--max-triangles",
        "150000",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "seed {seed}:\n{}\n{stderr}", String::from_utf8_lossy(&o.stdout));
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("result      ok"));
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

fn u(v: &Value, path: &str) -> u64 {
    v.pointer(path).and_then(Value::as_u64).unwrap_or_else(|| panic!("{path} missing in {v:#}"))
}

#[test]
fn a_short_soak_passes_does_everything_and_follows_its_seed() {
    let dir = temp_dir("short");
    let a = run(&dir, 1);
    assert_eq!(u(&a, "/frames"), 40);
    assert_eq!(u(&a, "/validation_errors"), 0, "{:#}", a["error_samples"]);
    assert_eq!(a["blank_frames"], serde_json::json!([]));
    assert!(a["fps"].as_f64().unwrap() > 0.0);
    assert!(a["adapter"].as_str().unwrap().len() > 3);
    // Reloads and resizes happened; every scene reads a 16-slot virtual texture.
    assert!(u(&a, "/counts/resizes") >= 3, "{:#}", a["counts"]);
    assert!(u(&a, "/counts/model_reloads") + u(&a, "/counts/material_reloads") >= 1, "{:#}", a["counts"]);
    assert!(u(&a, "/counts/scene_loads") >= 2);
    assert!(u(&a, "/counts/technique_switches") >= 2);
    assert_eq!(u(&a, "/vt/slots"), 16);
    assert!(u(&a, "/vt/page_faults") > 0 && u(&a, "/vt/uploads") > 0, "{:#}", a["vt"]);
    // The broken shader edit: refused by naga and by the reload, frames went on with the old
    // shaders, and the restored file reloaded.
    let e = &a["shader_edit"];
    assert_eq!(e["edit_invalid"], true, "{e:#}");
    assert_eq!(e["reload_refused"], true, "{e:#}");
    assert_eq!(u(&a, "/shader_edit/frames_on_old_shaders"), 4);
    assert_eq!(u(&a, "/shader_edit/blank_frames_on_old_shaders"), 0);
    assert_eq!(e["restored_reload_ok"], true, "{e:#}");
    assert_eq!(u(&a, "/counts/shader_reloads"), 1);
    // Memory: read at the end (frame 100 is past this run, so no growth is judged).
    assert_eq!(u(&a, "/memory_end/frame"), 40);
    assert!(a["memory_at_rss_frame"].is_null());
    assert_eq!(a["memory_growth"]["checked"], false);
    if cfg!(target_os = "linux") {
        assert!(u(&a, "/memory_end/rss_bytes") > 1 << 20);
        assert!(u(&a, "/memory_end/rss_trimmed_bytes") > 1 << 20);
    }
    if cfg!(all(target_os = "linux", target_env = "gnu")) {
        assert!(u(&a, "/memory_end/heap_bytes") > 1 << 20);
    }
    // The program counts its Rust heap, and that with the device memory is what is judged.
    assert!(u(&a, "/memory_end/rust_heap_bytes") > 1 << 20);
    assert_eq!(a["memory_growth"]["judged"], "held");
    assert!(u(&a, "/memory_end/gpu_objects/render_pipelines") > 0);
    assert!(u(&a, "/memory_end/scene_texture_bytes") > 0 && u(&a, "/memory_end/scene_buffer_bytes") > 0);
    assert!(a["path"].as_array().unwrap().len() >= 10);

    // One seed, one path; another seed, another.
    let b = run(&dir, 1);
    assert_eq!(a["path_checksum"], b["path_checksum"]);
    assert_eq!(a["path"], b["path"]);
    assert_eq!(a["counts"], b["counts"]);
    let c = run(&dir, 2);
    assert_ne!(a["path_checksum"], c["path_checksum"]);
    assert_ne!(a["path"], c["path"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_json_report_is_not_overwritten_without_force() {
    let dir = temp_dir("kept");
    let json = dir.join("kept.json");
    std::fs::write(&json, "mine").unwrap();
    let o = soak(&["--frames", "1", "--json", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("already exists") && stderr.contains("--force"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&json).unwrap(), "mine");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_states_when_the_soak_fails() {
    let o = soak(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout).replace('\n', " ");
    for words in ["validation error", "200 frames or more", "5 %", "frame 100", "--json", "--shader-dir"] {
        assert!(text.contains(words), "soak --help lacks {words:?}");
    }
}

/// The memory check's negative controls: a run that leaks 64 KiB of heap a frame, and one that
/// leaks one sampler a frame (a few hundred bytes, so only the count of live objects shows it),
/// must each fail on what it leaked, and the same run without a leak passes.
#[test]
fn a_leak_of_bytes_or_of_device_objects_fails_the_soak() {
    let small = ["--frames", "200", "--seed", "1", "--max-size", "128", "--max-triangles", "150000"];
    let o = soak(&small);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    for (leak, words) in [("bytes", "memory (held) grew"), ("objects", "the device's live objects grew")] {
        let o = soak(&[&small[..], &["--leak", leak]].concat());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--leak {leak}: {stderr}");
        // Mesa's WSI says "error:" too where XDG_RUNTIME_DIR is unset; those lines are not ours.
        let error: Vec<&str> =
            stderr.lines().filter(|l| l.starts_with("error:") && !l.contains("XDG_RUNTIME_DIR")).collect();
        assert_eq!(error.len(), 1, "{stderr}");
        assert!(error[0].contains(words), "--leak {leak}: {}", error[0]);
    }
}

//! Replays every committed fuzz input on stable, without the fuzzer: each file under
//! `tests/fuzz_regressions/<target>/` goes through the same target body the fuzzer runs
//! (`fuzz/src/harness.rs`, included here), which must not panic and must return Ok or Err.
//! The folders hold the crashes the fuzzer found (each fixed in the library) and hand-made
//! inputs at the edges (include cycles, missing files, damaged page files, hostile counts).
//!
//! A file named `ok-*` must load and one named `err-*` must be refused (with a one-line error);
//! any other name (the fuzzer's `crash-*`, `oom-*`, `timeout-*`) may do either.

#[path = "../fuzz/src/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Every input of `target` replays without a panic, and as its name says; the folder holds
/// both inputs that load and inputs that are refused, so both paths are exercised.
fn replay(target: &str) {
    let (_, run) = harness::TARGETS.iter().find(|(name, _)| *name == target).expect("a target of that name");
    let files = inputs(target);
    let (mut ok, mut refused) = (0, 0);
    for file in &files {
        let data = std::fs::read(file).unwrap();
        let name = file.file_name().unwrap().to_string_lossy();
        match std::panic::catch_unwind(|| run(&data)) {
            Ok(Ok(())) => {
                ok += 1;
                println!("{target}/{name}: ok");
                assert!(!name.starts_with("err-"), "{target}/{name} loaded; it should be refused");
            }
            Ok(Err(e)) => {
                refused += 1;
                assert!(!e.is_empty() && !e.contains('\n'), "{target}/{name}: the error is not one line: {e:?}");
                println!("{target}/{name}: refused: {e}");
                assert!(!name.starts_with("ok-"), "{target}/{name} was refused: {e}");
            }
            Err(_) => panic!("{target}/{name} panicked"),
        }
    }
    println!("{target}: {} inputs, {ok} loaded, {refused} refused", files.len());
    assert!(ok > 0 && refused > 0, "{target}: {ok} inputs loaded and {refused} were refused; want some of each");
}

#[test]
fn obj_scene_inputs_replay() {
    replay("obj_scene");
}

#[test]
fn gltf_model_inputs_replay() {
    replay("gltf_model");
}

#[test]
fn texture_inputs_replay() {
    replay("texture");
}

#[test]
fn page_file_inputs_replay() {
    replay("page_file");
}

#[test]
fn shaders_inputs_replay() {
    replay("shaders");
}

#[test]
fn every_target_has_a_folder() {
    for (target, _) in harness::TARGETS {
        assert!(!inputs(target).is_empty(), "tests/fuzz_regressions/{target} is empty");
    }
}

//! The bad-input corpus (`tests/bad_inputs/`, listed in its `index.txt`, whose head documents
//! the format): every case runs through the binary and must be refused with exit code 2 and one
//! `error:` line holding the listed words, without a panic or a hang, before the GPU where it
//! can be, and without writing or overwriting anything; a fallback case must warn and write its
//! output instead. Then the viewer's reload paths: a failed scene load keeps the previous scene,
//! and a broken shader folder keeps the previous shaders.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clap::Parser as _;
use common::bracket::Bracket;
use tessera::gpu::ReadbackImage;
use tessera::render::{GpuScene, Offscreen, Renderer};
use tessera::scene::camera::Camera;
use tessera::scene::{Scene, SceneSpec};
use tessera::settings::{RenderSettings, SurfaceDetail};

/// The least number of cases the corpus must hold (issue 8).
const MIN_CASES: usize = 40;
/// A case running longer than this hangs.
const CASE_TIMEOUT: Duration = Duration::from_secs(60);
/// What `{protected}` holds before the run, and must hold after it.
const PROTECTED_BYTES: &[u8] = b"made by the user: must keep these bytes\n";

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Cli,
    Load,
    Output,
    Shader,
    Fallback,
}

impl Stage {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "cli" => Stage::Cli,
            "load" => Stage::Load,
            "output" => Stage::Output,
            "shader" => Stage::Shader,
            "fallback" => Stage::Fallback,
            _ => return None,
        })
    }

    /// Refused before the GPU starts: such cases run without a Vulkan driver.
    fn before_gpu(self) -> bool {
        matches!(self, Stage::Cli | Stage::Load | Stage::Output)
    }
}

#[derive(Debug)]
struct Case {
    line: usize,
    name: String,
    stage: Stage,
    words: Vec<String>,
    args: Vec<String>,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(corpus().join("index.txt")).expect("tests/bad_inputs/index.txt");
    let mut cases: Vec<Case> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(" | ").map(str::trim).collect();
        assert_eq!(fields.len(), 4, "index.txt:{line_no}: want `name | stage | words | arguments`: {line}");
        let stage = Stage::parse(fields[1]).unwrap_or_else(|| panic!("index.txt:{line_no}: stage {:?}", fields[1]));
        let words: Vec<String> = fields[2].split(',').map(|w| w.trim().to_string()).filter(|w| !w.is_empty()).collect();
        assert!(!words.is_empty(), "index.txt:{line_no}: no words");
        let args: Vec<String> = fields[3].split_whitespace().map(str::to_string).collect();
        assert!(!args.is_empty(), "index.txt:{line_no}: no arguments");
        assert!(!cases.iter().any(|c| c.name == fields[0]), "index.txt:{line_no}: {} twice", fields[0]);
        cases.push(Case { line: line_no, name: fields[0].to_string(), stage, words, args });
    }
    cases
}

/// The temporary folder of one case, and what its placeholders stand for.
struct Sandbox {
    dir: PathBuf,
    out: PathBuf,
    protected: PathBuf,
}

impl Sandbox {
    fn new(run: &Path, case: &Case) -> Self {
        let dir = run.join(&case.name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let sandbox = Self { out: dir.join("out.png"), protected: dir.join("protected.png"), dir };
        if case.args.iter().any(|a| a.contains("{protected}")) {
            std::fs::write(&sandbox.protected, PROTECTED_BYTES).unwrap();
        }
        sandbox
    }

    fn expand(&self, s: &str) -> String {
        s.replace("{dir}", &corpus().display().to_string())
            .replace("{out}", &self.out.display().to_string())
            .replace("{protected}", &self.protected.display().to_string())
    }

    /// The files in the folder (names only).
    fn listing(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

/// The lines tessera itself wrote: drivers may print their own noise (Mesa's WSI complains
/// when XDG_RUNTIME_DIR is unset), which is not ours to count.
fn own_error_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.starts_with("error: ") && !l.contains("XDG_RUNTIME_DIR")).collect()
}

struct Run {
    code: Option<i32>,
    stderr: String,
    elapsed: Duration,
}

fn run_binary(args: &[String], no_gpu: bool) -> Result<Run, String> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tessera"));
    cmd.args(args).env("RUST_LOG", "warn").stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
    if no_gpu {
        // No Vulkan driver (as tests/cli.rs's no-adapter test): a case that reached the GPU
        // would fail with "no usable GPU adapter" instead of its own error.
        cmd.env("WGPU_BACKEND", "vulkan")
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json");
    }
    let start = Instant::now();
    let mut child = cmd.spawn().map_err(|e| format!("cannot start tessera: {e}"))?;
    // Read stderr on a thread, so a chatty child never blocks on a full pipe.
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut pipe, &mut s).ok();
        s
    });
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("hangs: killed after {CASE_TIMEOUT:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = start.elapsed();
    Ok(Run { code: status.code(), stderr: reader.join().unwrap(), elapsed })
}

/// Runs one case; returns what is wrong with its outcome, if anything.
fn check_case(run_dir: &Path, case: &Case) -> Result<Duration, String> {
    let sandbox = Sandbox::new(run_dir, case);
    let args: Vec<String> = case.args.iter().map(|a| sandbox.expand(a)).collect();
    let words: Vec<String> = case.words.iter().map(|w| sandbox.expand(w)).collect();
    let before = sandbox.listing();
    let run = run_binary(&args, case.stage.before_gpu())?;
    let stderr = &run.stderr;
    let mut problems = Vec::new();
    if stderr.contains("panicked") {
        problems.push("panicked".to_string());
    }
    let errors = own_error_lines(stderr);
    if case.stage == Stage::Fallback {
        if run.code != Some(0) {
            problems.push(format!("exit code {:?}, want 0", run.code));
        }
        if !errors.is_empty() {
            problems.push(format!("error lines {errors:?}"));
        }
        let warned = stderr.lines().any(|l| l.contains("WARN") && words.iter().all(|w| l.contains(w.as_str())));
        if !warned {
            problems.push(format!("no WARN line with all of {words:?}"));
        }
        match std::fs::metadata(&sandbox.out) {
            Ok(m) if m.len() > 0 => {
                // `render` writes a PNG of the asked size; `bake` a page file.
                if args.first().is_some_and(|a| a == "render") {
                    match image::open(&sandbox.out) {
                        Ok(img) if (img.width(), img.height()) == (W, H) => {}
                        Ok(img) => problems.push(format!("{{out}} is {}×{}, want {W}×{H}", img.width(), img.height())),
                        Err(e) => problems.push(format!("{{out}} is not a PNG: {e}")),
                    }
                }
            }
            _ => problems.push("{out} was not written".to_string()),
        }
        let mut want = before.clone();
        want.push("out.png".into());
        want.sort();
        if sandbox.listing() != want {
            problems.push(format!("the temporary folder holds {:?}, want {want:?}", sandbox.listing()));
        }
    } else {
        if run.code != Some(2) {
            problems.push(format!("exit code {:?}, want 2", run.code));
        }
        if errors.len() != 1 {
            problems.push(format!("{} error lines, want 1: {errors:?}", errors.len()));
        } else {
            let missing: Vec<&String> = words.iter().filter(|w| !errors[0].contains(w.as_str())).collect();
            if !missing.is_empty() {
                problems.push(format!("{:?} lacks {missing:?}", errors[0]));
            }
        }
        if sandbox.out.exists() {
            problems.push("{out} was written".to_string());
        }
        if sandbox.listing() != before {
            problems.push(format!("the temporary folder holds {:?}, want {before:?}", sandbox.listing()));
        }
        if before.iter().any(|n| n == "protected.png")
            && std::fs::read(&sandbox.protected).ok().as_deref() != Some(PROTECTED_BYTES)
        {
            problems.push("{protected} lost its bytes".to_string());
        }
    }
    if problems.is_empty() {
        let _ = std::fs::remove_dir_all(&sandbox.dir);
        Ok(run.elapsed)
    } else {
        Err(format!("{}; stderr:\n{stderr}", problems.join("; ")))
    }
}

/// Every file under `dir`, with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.insert(p.clone(), std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

#[test]
fn every_bad_input_is_refused_cleanly() {
    let cases = cases();
    let errors = cases.iter().filter(|c| c.stage != Stage::Fallback).count();
    let fallbacks = cases.len() - errors;
    eprintln!("{} cases: {errors} refused, {fallbacks} fallbacks", cases.len());
    assert!(errors >= MIN_CASES, "only {errors} refused cases, want at least {MIN_CASES}");
    let run_dir = std::env::temp_dir().join(format!("tessera-bad-inputs-{}", std::process::id()));
    let before = snapshot(&corpus());

    // Two workers: most cases take milliseconds, the fallbacks and shader folders about a
    // second (they start the GPU).
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(usize, Result<Duration, String>)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                        let Some(case) = cases.get(i) else { break };
                        done.push((i, check_case(&run_dir, case)));
                    }
                    done
                })
            })
            .collect();
        workers.into_iter().flat_map(|w| w.join().unwrap()).collect()
    });
    let mut failures = Vec::new();
    for (i, result) in results {
        let c = &cases[i];
        match result {
            Ok(t) => eprintln!("ok   {:<48} {:>6.2} s", c.name, t.as_secs_f64()),
            Err(e) => failures.push(format!("index.txt:{} {} ({:?}): {e}", c.line, c.name, c.args)),
        }
    }
    assert!(snapshot(&corpus()) == before, "a case changed a file of tests/bad_inputs/");
    let _ = std::fs::remove_dir_all(&run_dir);
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n\n"));
}

/// Files a case names: its arguments, and what a named OBJ's `mtllib` and a named MTL's map
/// statements name, resolved as the loader resolves them.
fn named_files(case: &Case) -> Vec<PathBuf> {
    let root = corpus();
    let mut named: Vec<PathBuf> = case
        .args
        .iter()
        .flat_map(|a| a.split('=').map(str::to_string).collect::<Vec<_>>())
        .filter(|a| a.contains("{dir}"))
        .map(|a| PathBuf::from(a.replace("{dir}", &root.display().to_string())))
        .collect();
    let mut i = 0;
    while i < named.len() {
        let p = named[i].clone();
        i += 1;
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or_default().to_ascii_lowercase();
        if !(ext == "obj" || ext == "mtl") || !p.is_file() {
            continue;
        }
        let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
        let dir = p.parent().unwrap();
        for line in text.lines() {
            let mut words = line.split_whitespace();
            let Some(key) = words.next() else { continue };
            let linked = key == "mtllib" && ext == "obj"
                || ext == "mtl" && (key.starts_with("map_") || matches!(key, "bump" | "norm" | "disp"));
            if let (true, Some(file)) = (linked, words.last()) {
                named.push(dir.join(file));
            }
        }
    }
    named
}

#[test]
fn every_corpus_file_is_named_by_a_case() {
    let root = corpus();
    let named: Vec<PathBuf> = cases().iter().flat_map(named_files).collect();
    let unused: Vec<String> = snapshot(&root)
        .keys()
        .filter(|f| f.file_name().is_some_and(|n| n != "index.txt"))
        .filter(|f| !named.iter().any(|n| f.starts_with(n)))
        .map(|f| f.strip_prefix(&root).unwrap().display().to_string())
        .collect();
    assert!(unused.is_empty(), "files no case of index.txt names: {unused:?}");
}

// The viewer. `Viewer::load_scene` (src/app/mod.rs) lives inside the windowed viewer, so these
// tests make its calls in its order: `Scene::load`, its virtual-only check, the upload; and on
// any error they keep the previous scene, as it does. What they prove is that a failed load
// leaves nothing behind in the renderer: the previous scene draws exactly as before.

const W: u32 = 32;
const H: u32 = 24;

fn draw(h: &mut common::Harness, scene: &mut GpuScene, settings: &RenderSettings) -> ReadbackImage {
    let off = Offscreen::new(&h.gpu, &h.renderer, W, H);
    let camera = Camera::default();
    let (image, _) = off.render(&h.gpu, &mut h.renderer, scene, &camera, settings).expect("render");
    h.assert_no_errors();
    image
}

/// The viewer's own load path (`tessera::render::load_scene` with no technique to refuse, as
/// the panel's model and material pickers call it): the new scene or the error the panel shows.
fn viewer_reload(
    h: &common::Harness,
    spec: &SceneSpec,
    vt: Option<tessera::render::materials::virtual_texture::VtConfig>,
) -> anyhow::Result<(Scene, GpuScene)> {
    tessera::render::load_scene(&h.gpu, &h.renderer, spec, vt, None)
}

/// The scene a case's arguments name, as the binary builds it.
fn case_scene(case: &Case) -> Option<(SceneSpec, bool)> {
    let root = corpus().display().to_string();
    let args = std::iter::once("tessera".to_string()).chain(case.args.iter().map(|a| {
        a.replace("{dir}", &root).replace("{out}", "/nonexistent/out.png").replace("{protected}", "/nonexistent/p")
    }));
    let scene = match tessera::cli::Cli::try_parse_from(args).ok()?.command? {
        tessera::cli::Command::Render(r) => r.scene,
        tessera::cli::Command::View(v) => v.scene,
        _ => return None,
    };
    Some((scene.scene_spec(), scene.vt_config().is_some()))
}

#[test]
fn a_failed_scene_load_in_the_viewer_keeps_the_previous_scene() {
    let mut h = common::Harness::new();
    let settings = RenderSettings { detail: SurfaceDetail::NormalMap, ..Default::default() };
    let good = SceneSpec {
        model: tessera::scene::ModelChoice::parse("cube"),
        material: Some("bricks".into()),
        ..Default::default()
    };
    let (scene, mut gpu_scene) = viewer_reload(&h, &good, None).expect("the good scene");
    let first = draw(&mut h, &mut gpu_scene, &settings);
    let notes = scene.notes();

    let mut tried = 0;
    for case in cases().iter().filter(|c| c.stage == Stage::Load) {
        let Some((spec, vt)) = case_scene(case) else { continue };
        let vt = vt.then(tessera::render::materials::virtual_texture::VtConfig::default);
        match viewer_reload(&h, &spec, vt) {
            Err(e) => {
                let e = format!("{e:#}");
                assert!(e.contains(case.words[0].as_str()), "{}: {e:?} lacks {:?}", case.name, case.words[0]);
                tried += 1;
            }
            // The CLI refuses a model without UVs for normal mapping; the viewer switches to
            // Blinn-Phong and loads it instead.
            Ok((s, _)) => assert!(!s.mesh.has_uvs, "{}: the viewer loaded it", case.name),
        }
    }
    assert!(tried >= 30, "only {tried} cases reached the viewer's reload");
    // Nothing of the failed loads reached the renderer: the previous scene draws as before.
    assert_eq!(scene.notes(), notes);
    KEPT.good("the previous scene", common::differing_pixels(&draw(&mut h, &mut gpu_scene, &settings), &first));
    // The control: a good reload does change the picture.
    let other = SceneSpec { material: Some("cobblestone".into()), ..good };
    let (_, mut cobble) = viewer_reload(&h, &other, None).expect("cobblestone");
    KEPT.broken("another material", common::differing_pixels(&draw(&mut h, &mut cobble, &settings), &first));
}

fn copy_dir_files(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        } else if p.is_dir() {
            copy_dir_files(&p, &to.join(p.file_name().unwrap()));
        }
    }
}

/// The viewer polls `--shader-dir` and rebuilds its pipelines when a file changes
/// (`Renderer::reload_shaders_if_changed`). Turning the folder into each broken folder of the
/// corpus must keep the previous shaders, and putting the real shaders back must reload.
#[test]
fn a_broken_shader_folder_in_the_viewer_keeps_the_previous_shaders() {
    let live = std::env::temp_dir().join(format!("tessera-bad-inputs-shaders-{}", std::process::id()));
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    copy_dir_files(&real, &live);
    let mut h = common::Harness::with_config(|c| c.shaders = tessera::render::ShaderSource::from_dir(&live));
    let settings = RenderSettings { detail: SurfaceDetail::NormalMap, ..Default::default() };
    let spec = SceneSpec {
        model: tessera::scene::ModelChoice::parse("cube"),
        material: Some("bricks".into()),
        ..Default::default()
    };
    let scene = Scene::load(&spec).unwrap();
    let mut gpu_scene = h.renderer.upload_scene(&h.gpu, &scene);
    let first = draw(&mut h, &mut gpu_scene, &settings);

    let folders: Vec<PathBuf> = cases()
        .iter()
        .filter(|c| c.stage == Stage::Shader)
        .filter_map(|c| c.args.iter().skip_while(|a| *a != "--shader-dir").nth(1).cloned())
        .map(|a| PathBuf::from(a.replace("{dir}", &corpus().display().to_string())))
        .filter(|p| p.is_dir())
        .collect();
    assert!(folders.len() >= 5, "{folders:?}");
    for folder in &folders {
        // The folder becomes the broken one, as a user's edit would make it.
        std::thread::sleep(Duration::from_millis(20));
        copy_dir_files(folder, &live);
        assert!(!reload(&mut h.renderer, &h.gpu), "{}: reloaded", folder.display());
        KEPT.good(
            &folder.display().to_string(),
            common::differing_pixels(&draw(&mut h, &mut gpu_scene, &settings), &first),
        );
    }
    // The control: the real shaders again reload, and draw the first frame.
    std::thread::sleep(Duration::from_millis(20));
    copy_dir_files(&real, &live);
    assert!(reload(&mut h.renderer, &h.gpu), "the real shaders did not reload");
    KEPT.good("the real shaders again", common::differing_pixels(&draw(&mut h, &mut gpu_scene, &settings), &first));
    // A valid edit is taken: the reload rebuilds the pipelines the edited file reaches (and
    // only those), and the frame shows it.
    std::thread::sleep(Duration::from_millis(20));
    let file = live.join("techniques/normal_map.wgsl");
    let text = std::fs::read_to_string(&file).unwrap();
    let shaded = text.lines().find(|l| l.trim_start().starts_with("return facing_output(")).unwrap();
    let edited = text.replace(shaded, "    return vec4<f32>(1.0, 0.0, 0.0, 1.0);");
    assert_ne!(edited, text);
    std::fs::write(&file, edited).unwrap();
    assert!(reload(&mut h.renderer, &h.gpu), "the edit was not taken");
    let red = draw(&mut h, &mut gpu_scene, &settings);
    KEPT.broken("the edit", common::differing_pixels(&red, &first));
    assert!(red.rgba.chunks_exact(4).any(|p| p[..3] == [255, 0, 0]), "no pixel is the edit's red");
    let _ = std::fs::remove_dir_all(&live);
}

/// A reload that fails keeps the frame as it was; the broken pictures are what a reload that
/// was taken draws.
const KEPT: Bracket = Bracket {
    name: "a failed reload in the viewer keeps the frame",
    metric: "pixels that differ from the frame before the reload",
    pass: 0.0,
    fail: 100.0,
    breakage: "another material loaded; a shader edit taken",
};

fn reload(renderer: &mut Renderer, gpu: &tessera::gpu::GpuContext) -> bool {
    let reloaded = renderer.reload_shaders_if_changed(gpu);
    let errors = gpu.take_errors();
    assert!(errors.is_empty(), "the reload raised wgpu errors: {errors:#?}");
    reloaded
}

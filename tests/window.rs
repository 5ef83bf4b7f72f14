//! The viewer in a real window: under an Xvfb X server of the test's own, with the openbox
//! window manager and an XSETTINGS daemon where a test needs them (to minimise, to change the
//! scale factor), driven as a user would, through the X server (xdotool sends real key presses
//! and window requests). Surface faults, which no X server makes on request, are injected
//! through `TESSERA_SURFACE_FAULTS`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Child processes killed when the test ends, however it ends.
struct Kill(Vec<Child>);

impl Drop for Kill {
    /// SIGTERM first, so that Xvfb removes its lock file and socket; SIGKILL after a second.
    fn drop(&mut self) {
        for c in &mut self.0 {
            // SAFETY: kill(2) with a child's pid and a signal number has no memory effects.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
        }
        for c in &mut self.0 {
            let start = Instant::now();
            while matches!(c.try_wait(), Ok(None)) && start.elapsed() < Duration::from_secs(1) {
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn spawn(program: &str, args: &[&str], display: &str, why: &str) -> Child {
    Command::new(program)
        .args(args)
        .env("DISPLAY", display)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {program} ({why}): {e}"))
}

/// An X server of this test's own (`slot` keeps the tests of this file apart), with openbox
/// on it when `window_manager` is set.
fn x_server(slot: u32, window_manager: bool) -> (String, Kill) {
    let number = 100 + (std::process::id() % 400) * 2 + slot;
    let display = format!(":{number}");
    // What an X server killed earlier may have left; a new one refuses to start beside them.
    let _ = std::fs::remove_file(format!("/tmp/.X11-unix/X{number}"));
    let _ = std::fs::remove_file(format!("/tmp/.X{number}-lock"));
    let xvfb = spawn(
        "Xvfb",
        &[display.as_str(), "-screen", "0", "1600x1200x24", "-nolisten", "tcp"],
        &display,
        "apt-get install xvfb",
    );
    let mut children = Kill(vec![xvfb]);
    let socket = format!("/tmp/.X11-unix/X{number}");
    wait_for(Duration::from_secs(10), &format!("Xvfb on {display}"), || Path::new(&socket).exists());
    // The socket comes before the server answers; a client started in between gives up.
    wait_for(Duration::from_secs(20), &format!("Xvfb on {display} to answer"), || {
        xdotool(&display, &["getdisplaygeometry"]).is_some()
    });
    if window_manager {
        children.0.push(spawn("openbox", &[], &display, "apt-get install openbox"));
        // _NET_NUMBER_OF_DESKTOPS is set by a window manager once it manages the screen; one
        // that quit before (a busy machine) is started again.
        wait_for(Duration::from_secs(30), "openbox", || {
            let wm = children.0.last_mut().unwrap();
            if matches!(wm.try_wait(), Ok(Some(_))) {
                *wm = spawn("openbox", &[], &display, "apt-get install openbox");
            }
            xdotool(&display, &["get_num_desktops"]).is_some()
        });
    }
    (display, children)
}

fn wait_for(limit: Duration, what: &str, done: impl FnMut() -> bool) {
    assert!(becomes_true(limit, done), "{what}: not within {limit:?}");
}

/// Whether `done` holds within `limit`.
fn becomes_true(limit: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while !done() {
        if start.elapsed() >= limit {
            return false;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    true
}

/// Runs xdotool; its standard output when it succeeded.
fn xdotool(display: &str, args: &[&str]) -> Option<String> {
    let o = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("cannot run xdotool (apt-get install xdotool): {e}"));
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// A screenshot that shows the viewer, not a blank or half-drawn frame: the model (on the
/// frame's centre column, which the camera looks along at any window shape; in a wide, short
/// frame of the resize burst, 638×242, a column at 5/8 of the width missed it) and the panel
/// (left) both differ from the clear colour, and the frame has the many colours of a lit,
/// textured model and the panel's anti-aliased text. Measured with the panel's sections folded
/// as they start: 783 (363×367, after the resizes, where the panel covers most of the frame)
/// and more at every other size, 4933 at 480×320 with the panel hidden; a frame of the clear
/// colour alone has 1, and the window grabbed before the frame of its new size reached it once
/// had 191.
const LEAST_COLOURS: usize = 400;

/// The frame-time governor off: these tests judge the window's frames, and under a loaded
/// machine its render scale would shrink the 3D view to a few hundred colours (a screenshot
/// after the resize burst once had 231).
const NO_GOVERNOR: [&str; 2] = ["--frame-target-ms", "0"];

fn colours(img: &image::RgbImage) -> usize {
    img.pixels().map(|p| p.0).collect::<std::collections::HashSet<[u8; 3]>>().len()
}

fn assert_not_blank(img: &image::RgbImage, what: &str) {
    let distinct = colours(img);
    eprintln!("{what}: {distinct} colours");
    assert!(distinct > LEAST_COLOURS, "{what}: only {distinct} colours");
    let clear = img.get_pixel(img.width() - 2, 2).0;
    let model =
        (img.height() / 3..img.height() * 2 / 3).filter(|&y| img.get_pixel(img.width() / 2, y).0 != clear).count();
    assert!(model as u32 > img.height() / 6, "{what}: no model in the middle of the view");
    let panel_pixels = (0..img.height()).filter(|&y| img.get_pixel(40, y).0 != clear).count();
    assert!(panel_pixels as u32 > img.height() / 2, "{what}: no panel on the left");
}

/// The window's pixels as the X server holds them (`xwd`): what the surface last presented,
/// where an F12 screenshot draws the frame again offscreen.
fn grab_window(display: &str, window: &str) -> image::RgbImage {
    let o = Command::new("xwd")
        .args(["-silent", "-id", window])
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("cannot run xwd (apt-get install x11-apps): {e}"));
    assert!(o.status.success(), "xwd failed: {}", String::from_utf8_lossy(&o.stderr));
    decode_xwd(&o.stdout)
}

/// An XWD file of a 24- or 32-bit TrueColor window. The header is 25 big-endian words
/// (X11's XWDFileHeader) and the window name; 12-byte colour map entries follow, then the
/// rows, in the byte order the header names.
fn decode_xwd(bytes: &[u8]) -> image::RgbImage {
    let word = |i: usize| u32::from_be_bytes(bytes[i * 4..i * 4 + 4].try_into().unwrap());
    let (header_size, width, height) = (word(0) as usize, word(4), word(5));
    let (lsb_first, bits_per_pixel, bytes_per_line) = (word(7) == 0, word(11), word(12) as usize);
    let masks = [word(14), word(15), word(16)];
    assert!(bits_per_pixel == 32 && word(13) == 4, "xwd: {bits_per_pixel} bits a pixel, visual class {}", word(13));
    let pixels = &bytes[header_size + word(19) as usize * 12..];
    image::RgbImage::from_fn(width, height, |x, y| {
        let at = y as usize * bytes_per_line + x as usize * 4;
        let raw: [u8; 4] = pixels[at..at + 4].try_into().unwrap();
        let p = if lsb_first { u32::from_le_bytes(raw) } else { u32::from_be_bytes(raw) };
        image::Rgb(masks.map(|m| ((p & m) >> m.trailing_zeros()) as u8))
    })
}

fn load_when_written(path: &Path) -> image::RgbImage {
    let mut img = None;
    wait_for(Duration::from_secs(30), &format!("screenshot {}", path.display()), || {
        img = image::open(path).ok().map(|i| i.to_rgb8());
        img.is_some()
    });
    img.unwrap()
}

#[test]
fn viewer_runs_frames_and_saves_a_screenshot() {
    let (display, _x) = x_server(0, false);
    let shot = std::env::temp_dir().join(format!("tessera-window-{}.png", std::process::id()));
    let _ = std::fs::remove_file(&shot);
    let start = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "30", "--width", "480", "--height", "320", "--screenshot", shot.to_str().unwrap()])
        .args(NO_GOVERNOR)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "viewer failed ({:?}):\n{log}", o.status);
    eprintln!("30 frames in {:.1} s", start.elapsed().as_secs_f32());

    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (480, 320));
    assert_not_blank(&img, "30th frame");

    // Where the surface cannot be copied from, the screenshot's frame is drawn offscreen.
    let uncopied = std::env::temp_dir().join(format!("tessera-window-uncopied-{}.png", std::process::id()));
    let _ = std::fs::remove_file(&uncopied);
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "10", "--width", "480", "--height", "320"])
        .args(NO_GOVERNOR)
        .arg("--screenshot")
        .arg(&uncopied)
        .env("DISPLAY", &display)
        .env("RUST_LOG", "info")
        .env("TESSERA_SURFACE_FAULTS", "uncopyable")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && log.contains("screenshots draw their frame offscreen"), "{log}");
    assert_not_blank(&image::open(&uncopied).unwrap().to_rgb8(), "10th frame, drawn offscreen");
    let _ = std::fs::remove_file(&uncopied);

    // Compare mode from the command line: the divider a quarter of the way across, in every row.
    let split = std::env::temp_dir().join(format!("tessera-window-split-{}.png", std::process::id()));
    let _ = std::fs::remove_file(&split);
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "5", "--width", "480", "--height", "320", "--no-panel", "--model", "cube"])
        .args(NO_GOVERNOR)
        .args(["--material", "bricks", "--compare", "blinn-phong:normal-map", "lambert:flat", "--divider", "0.25"])
        .arg("--screenshot")
        .arg(&split)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_divider_at(&image::open(&split).unwrap().to_rgb8(), 120, "view --compare --divider 0.25");
    let _ = std::fs::remove_file(&split);

    // Refuses to overwrite the screenshot without --force.
    let again = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "1", "--screenshot", shot.to_str().unwrap()])
        .env("DISPLAY", &display)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));

    // A fault list that cannot be read is one error line, before any window opens.
    let bad = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "1"])
        .env("DISPLAY", &display)
        .env("TESSERA_SURFACE_FAULTS", "gone@3")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{text}");
    assert!(text.contains("error: TESSERA_SURFACE_FAULTS: \"gone@3\""), "{text}");
}

/// compare.wgsl's divider (linear 0.8, 8-bit sRGB 231) in the two columns about `x`, in every
/// row, and not in the columns beside them.
fn assert_divider_at(img: &image::RgbImage, x: u32, what: &str) {
    const DIVIDER: [u8; 3] = [231; 3];
    for y in 0..img.height() {
        for c in [x - 1, x] {
            assert_eq!(img.get_pixel(c, y).0, DIVIDER, "{what}: row {y}, column {c} is not the divider");
        }
    }
    for c in [x - 3, x + 2] {
        assert!((0..img.height()).any(|y| img.get_pixel(c, y).0 != DIVIDER), "{what}: column {c} is all divider");
    }
}

/// The viewer's log so far.
fn log(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

struct Session {
    display: String,
    window: String,
    dir: PathBuf,
    log: PathBuf,
    shots: u32,
}

impl Session {
    fn wait_log(&self, needle: &str, count: usize) {
        wait_for(Duration::from_secs(20), &format!("log line {needle:?} ×{count}"), || {
            log(&self.log).matches(needle).count() >= count
        });
    }

    /// Presses F12 and returns the screenshot it wrote, checked for blankness.
    fn screenshot(&mut self, what: &str) -> image::RgbImage {
        let img = self.screenshot_unchecked(what);
        assert_not_blank(&img, what);
        img
    }

    /// Presses F12 until the screenshot has `size`, then checks it for blankness. The window
    /// manager may still be handing out a burst's sizes, and a frame of one of those is not
    /// judged: at 300 px the panel reaches the top right corner the check takes the clear
    /// colour from.
    fn screenshot_at(&mut self, size: (u32, u32), what: &str) -> image::RgbImage {
        let mut img = self.screenshot_unchecked(what);
        for _ in 0..20 {
            if img.dimensions() == size {
                break;
            }
            std::thread::sleep(Duration::from_millis(200));
            img = self.screenshot_unchecked(what);
        }
        assert_eq!(img.dimensions(), size, "{what}: the frame does not follow the window");
        assert_not_blank(&img, what);
        img
    }

    fn screenshot_unchecked(&mut self, what: &str) -> image::RgbImage {
        self.shots += 1;
        xdotool(&self.display, &["windowactivate", "--sync", &self.window, "key", "F12"])
            .unwrap_or_else(|| panic!("{what}: cannot press F12"));
        load_when_written(&self.dir.join(format!("tessera-{:04}.png", self.shots)))
    }

    /// What the window itself shows once the viewer has presented a frame at `size`: not
    /// blank. The X server holds the window at its new size before a frame of that size
    /// reaches it (what it shows in between is the old frame cut or padded), so the check waits
    /// for the viewer's word that it presented one, then for the server to show it.
    fn check_window(&self, what: &str, size: (u32, u32)) {
        self.wait_log(&format!("presented a frame at {}×{}", size.0, size.1), 1);
        let mut grab = grab_window(&self.display, &self.window);
        for _ in 0..50 {
            if grab.dimensions() == size && colours(&grab) > LEAST_COLOURS {
                break;
            }
            std::thread::sleep(Duration::from_millis(200));
            grab = grab_window(&self.display, &self.window);
        }
        assert_eq!(grab.dimensions(), size, "{what}: the window's size is not the frame's");
        assert_not_blank(&grab, &format!("{what}, in the window"));
    }
}

#[test]
fn the_window_survives_minimising_resize_bursts_and_a_scale_change() {
    let (display, mut children) = x_server(1, true);
    let dir = test_dir("ops");
    // An XSETTINGS daemon at 96 dpi (Xft/DPI is in 1024ths), whose settings change later.
    let xsettings = dir.join("xsettingsd.conf");
    std::fs::write(&xsettings, "Xft/DPI 98304\n").unwrap();
    let daemon_log = dir.join("xsettingsd.log");
    let daemon = Command::new("xsettingsd")
        .args(["-c", xsettings.to_str().unwrap()])
        .env("DISPLAY", &display)
        .stderr(std::fs::File::create(&daemon_log).unwrap())
        .spawn()
        .expect("cannot start xsettingsd (apt-get install xsettingsd)");
    let settingsd = daemon.id();
    children.0.push(daemon);
    // It says so once it owns the settings selection, which the viewer must find at start.
    wait_for(Duration::from_secs(10), "xsettingsd", || log(&daemon_log).contains("Took ownership"));
    let args = ["--width", "480", "--height", "320", "--model", "cube", "--material", "bricks"];
    // The surface goes out of date, then is lost, in the first frames.
    let faults = [("TESSERA_SURFACE_FAULTS", "outdated@10,lost@20")];
    let filter = "info,tessera::app::surface=debug";
    let mut s = launch((&display, &mut children), dir, &[&args[..], &NO_GOVERNOR].concat(), &faults, filter);
    // Out of date: configured again; lost: created again. Frames go on after both (and every
    // later step is presented through the surface made again).
    s.wait_log("surface out of date: configured again", 1);
    s.wait_log("surface lost: created again", 1);
    let img = s.screenshot("after the surface was out of date, then lost");
    s.check_window("after the surface was out of date, then lost", img.dimensions());

    // Minimised: rendering pauses, and resumes when the window is back.
    xdotool(&display, &["windowminimize", "--sync", &s.window]).expect("minimise");
    s.wait_log("rendering paused", 1);
    xdotool(&display, &["windowactivate", "--sync", &s.window]).expect("restore");
    s.wait_log("rendering resumed", 1);
    let img = s.screenshot("after minimising and restoring");
    s.check_window("after minimising and restoring", img.dimensions());

    // Compare mode: C splits the frame, and a drag with the left button (outside the panel)
    // takes the divider along. Each step waits for a frame, as a hand does: egui judges a press
    // by where the pointer was at the last frame. A frame slower than the wait (a loaded
    // machine) loses the press, and a hand would drag again: so does the test, up to 3 times.
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "c"]).expect("C");
    s.wait_log("compare: on", 1);
    let w = s.window.clone();
    let dragged = (0..3).any(|_| {
        for step in [
            &["mousemove", "--window", &w, "420", "200"][..],
            &["mousedown", "1"],
            &["mousemove", "--window", &w, "360", "200"],
            &["mouseup", "1"],
        ] {
            xdotool(&display, step).unwrap_or_else(|| panic!("xdotool {step:?}"));
            std::thread::sleep(Duration::from_millis(400));
        }
        becomes_true(Duration::from_secs(10), || log(&s.log).contains("compare divider: 0.75"))
    });
    assert!(dragged, "three drags from 420 to 360 never logged \"compare divider: 0.75\"");
    assert_divider_at(&s.screenshot("compare mode, the divider dragged"), 360, "the divider dragged to 360");
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "c"]).expect("C");
    s.wait_log("compare: off", 1);

    // R records the camera while W flies it forward; R again writes the path, which holds
    // the flight: times in order, the camera moved along the way it looks.
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "r"]).expect("R");
    s.wait_log("recording the camera path", 1);
    xdotool(&display, &["keydown", "w"]).expect("W down");
    std::thread::sleep(Duration::from_millis(1500));
    xdotool(&display, &["keyup", "w"]).expect("W up");
    std::thread::sleep(Duration::from_millis(500));
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "r"]).expect("R");
    s.wait_log("written to ./tessera-path-0001.json", 1);
    let path = tessera::scene::path::CameraPath::load(s.dir.join("tessera-path-0001.json").to_str().unwrap())
        .expect("the recorded path loads");
    let (first, last) = (path.frames[0].camera(), path.frames[path.frames.len() - 1].camera());
    assert!(path.frames.len() >= 2, "{path:?}");
    assert!((last.position - first.position).dot(first.forward) > 0.05, "W did not move the recorded camera: {path:?}");

    // T shows the FLIP map against the truth once the camera is still, in the magma scale
    // (purple where the bricks differ a little; the bricks themselves are red and grey), and
    // its mean in the log.
    let magma = |img: &image::RgbImage| {
        img.pixels().filter(|p| u16::from(p.0[2]) > u16::from(p.0[1]) + 40 && p.0[0] > p.0[1]).count()
    };
    let before = magma(&s.screenshot("before the error view"));
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "t"]).expect("T");
    s.wait_log("error view: mean FLIP", 1);
    let after = magma(&s.screenshot("the error view"));
    assert!(
        after > 2000 && after > 10 * before,
        "the error view shows no FLIP map: {before} then {after} purple pixels"
    );
    xdotool(&display, &["windowactivate", "--sync", &s.window, "key", "t"]).expect("T");
    s.wait_log("error view: off", 1);

    // 100 resizes in one burst of requests; the frame then has the last size.
    let sizes: Vec<(u32, u32)> = (0..100).map(|i| (300 + (i * 37) % 400, 220 + (i * 53) % 300)).collect();
    let mut burst = Vec::new();
    for (w, h) in &sizes {
        burst.extend(["windowsize".to_string(), s.window.clone(), w.to_string(), h.to_string()]);
    }
    let burst: Vec<&str> = burst.iter().map(String::as_str).collect();
    xdotool(&display, &burst).expect("resize burst");
    let last = *sizes.last().unwrap();
    s.screenshot_at(last, "after 100 resizes");
    s.check_window("after 100 resizes", last);

    // A new Xft/DPI from the XSETTINGS daemon, as a desktop's display settings send it,
    // doubles the scale factor.
    std::fs::write(&xsettings, "Xft/DPI 196608\n").unwrap();
    let hup = Command::new("kill").args(["-HUP", &settingsd.to_string()]).status().unwrap();
    assert!(hup.success());
    s.wait_log("scale factor: 2", 1);
    // The panel follows (egui draws at 2 pixels a point), and the window doubles its size.
    s.wait_log("panel scale: 2 pixels per point", 1);
    s.screenshot_at((2 * last.0, 2 * last.1), "after the scale factor changed");
    s.check_window("after the scale factor changed", (2 * last.0, 2 * last.1));

    let text = quit(&s, &mut children);
    eprintln!(
        "surface configured again {} times, created again {} times",
        text.matches("surface out of date").count(),
        text.matches("surface lost").count()
    );
}

/// A folder of the test's own, `tessera-window-NAME-PID`, emptied.
fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tessera-window-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A viewer started in `dir` on `display` (one of `children`, killed with them), its log at
/// RUST_LOG `log_filter`; returns the session once its window exists.
fn launch(
    (display, children): (&str, &mut Kill),
    dir: PathBuf,
    args: &[&str],
    env: &[(&str, &str)],
    log_filter: &str,
) -> Session {
    let log_path = dir.join("viewer.log");
    let viewer = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .arg("view")
        .args(args)
        .current_dir(&dir)
        .env("DISPLAY", display)
        .env("RUST_LOG", log_filter)
        .envs(env.iter().copied())
        .env_remove("WAYLAND_DISPLAY")
        .stderr(std::fs::File::create(&log_path).unwrap())
        .spawn()
        .unwrap();
    children.0.push(viewer);
    let mut window = None;
    wait_for(Duration::from_secs(60), "the viewer's window", || {
        window = xdotool(display, &["search", "--name", "^tessera$"]).and_then(|w| w.lines().next().map(String::from));
        window.is_some()
    });
    Session { display: display.to_string(), window: window.unwrap(), dir, log: log_path, shots: 0 }
}

/// [`launch`] on a new X server (with openbox) in a folder of its own; returns the session and
/// the children to kill.
fn start_viewer(slot: u32, name: &str, args: &[&str], env: &[(&str, &str)], log_filter: &str) -> (Session, Kill) {
    let (display, mut children) = x_server(slot, true);
    let s = launch((&display, &mut children), test_dir(name), args, env, log_filter);
    (s, children)
}

/// Presses Esc and waits for the viewer to quit cleanly.
fn quit(s: &Session, children: &mut Kill) -> String {
    xdotool(&s.display, &["windowactivate", "--sync", &s.window, "key", "Escape"]).expect("Esc");
    let viewer = children.0.last_mut().unwrap();
    let mut status = None;
    wait_for(Duration::from_secs(20), "the viewer to quit on Esc", || {
        status = viewer.try_wait().unwrap();
        status.is_some()
    });
    let text = log(&s.log);
    assert!(status.unwrap().success(), "viewer failed ({status:?}):\n{text}");
    assert!(!text.contains("panicked") && !text.contains("ERROR"), "{text}");
    text
}

/// Under frames slowed to a second each (`TESSERA_SLOW_FRAMES`), a 0.3 s press of W moves the
/// camera by 0.3 s of flight, and a tap of a number key or F1 acts at once. Were the camera
/// moved by the frames a key was down for, a press between two frames would move it not at
/// all, and one across a frame by a whole frame's time.
#[test]
fn input_is_taken_by_its_events_times_under_slow_frames() {
    let args = ["--width", "480", "--height", "320", "--model", "cube", "--material", "bricks"];
    let (s, mut children) =
        start_viewer(2, "input", &[&args[..], &NO_GOVERNOR].concat(), &[("TESSERA_SLOW_FRAMES", "1000ms")], "info");
    let key = |keys: &[&str]| {
        let mut all = vec!["windowactivate", "--sync", &s.window];
        all.extend_from_slice(keys);
        xdotool(&s.display, &all).unwrap_or_else(|| panic!("xdotool {keys:?}"));
    };
    // After a frame more (which records the camera after the last move), R stops recording:
    // path N's first and last cameras.
    let stop = |n: u32| {
        std::thread::sleep(Duration::from_millis(2500));
        key(&["key", "r"]);
        let name = format!("tessera-path-{n:04}.json");
        s.wait_log(&format!("written to ./{name}"), 1);
        let path = tessera::scene::path::CameraPath::load(s.dir.join(&name).to_str().unwrap())
            .expect("the recorded path loads");
        (path.frames[0].camera(), path.frames[path.frames.len() - 1].camera())
    };
    key(&["key", "r"]);
    s.wait_log("recording the camera path", 1);
    // A frame records the camera before W goes down, and another after it is up.
    std::thread::sleep(Duration::from_millis(2500));
    let start = Instant::now();
    // One xdotool, so that no process start lengthens the press.
    key(&["keydown", "w", "sleep", "0.3", "keyup", "w"]);
    eprintln!("W held for about {:.3} s", start.elapsed().as_secs_f32());
    let (first, last) = stop(1);
    let moved = (last.position - first.position).length();
    let wanted = 0.3 * tessera::app::input::DEFAULT_SPEED;
    eprintln!("moved {moved:.4} for {wanted:.4}");
    assert!((moved - wanted).abs() <= 0.1 * wanted, "a 0.3 s press moved the camera {moved}, not {wanted} ± 10 %");

    // A right-button drag of 70 pixels right of the panel, in steps over about 0.7 s (across
    // frames), turns the camera by 70 pixels' worth (the thesis' 1/70 radian a pixel).
    key(&["key", "r"]);
    s.wait_log("recording the camera path", 2);
    std::thread::sleep(Duration::from_millis(2500));
    let w = s.window.clone();
    let mut drag = vec!["mousemove", "--window", &w, "380", "160", "mousedown", "3"];
    for _ in 0..7 {
        drag.extend(["sleep", "0.1", "mousemove_relative", "--", "10", "0"]);
    }
    drag.extend(["sleep", "0.1", "mouseup", "3"]);
    xdotool(&s.display, &drag).expect("drag");
    let (first, last) = stop(2);
    let flat = |v: glam::Vec3| glam::Vec3::new(v.x, 0.0, v.z).normalize();
    let turned = flat(first.forward).angle_between(flat(last.forward));
    eprintln!("a 70-pixel drag turned the camera {turned:.4} rad");
    assert!((turned - 1.0).abs() < 0.02, "a 70-pixel drag turned the camera {turned} rad, not 1");

    // Keys that act once: each within a frame of its press, however slow the frames.
    for (k, said) in [("2", "technique: normal-map"), ("F1", "panel: hidden")] {
        let pressed = Instant::now();
        key(&["key", k]);
        s.wait_log(said, 1);
        assert!(pressed.elapsed() < Duration::from_millis(1500), "{k} took {:?}", pressed.elapsed());
    }
    let pressed = Instant::now();
    quit(&s, &mut children);
    assert!(pressed.elapsed() < Duration::from_secs(5), "Esc took {:?}", pressed.elapsed());
}

/// The governor under a scene made slow on purpose: the sphere's adaptive displacement, each
/// frame taking at least 8 µs a triangle, about 3× the 400 ms target at the user's 0.75 pixels
/// a segment. Within 3 s of frames (from the first the governor judges) a frame is within
/// 1.25× the target, by coarser segments, and the frames after it stay about there (the
/// governor settles just under 1.25×, so noise may take a frame over and back).
#[test]
fn the_governor_reaches_its_target_within_three_seconds_of_frames() {
    let args = [
        "--width",
        "320",
        "--height",
        "240",
        "--model",
        "sphere",
        "--technique",
        "displacement",
        "--vt",
        "off",
        "--no-panel",
        "--frame-target-ms",
        "400",
    ];
    let env = [("TESSERA_SLOW_FRAMES", "8us/triangle")];
    let (s, mut children) = start_viewer(3, "governor", &args, &env, "info,tessera::app::redraw=debug");
    let times = |text: &str| -> Vec<f32> {
        let ms = |l: &str| l.split("frame time ").nth(1)?.split(" ms").next()?.parse().ok();
        text.lines().filter_map(ms).collect()
    };
    // The first two: the time before the first frame, and the first frame, which pays for
    // its pipelines and which the governor does not judge.
    wait_for(Duration::from_secs(90), "12 frames", || times(&log(&s.log)).len() >= 14);
    let text = quit(&s, &mut children);
    let frames = &times(&text)[2..];
    let within = |ms: f32| ms <= 1.25 * 400.0;
    let at = frames.iter().position(|&ms| within(ms)).unwrap_or_else(|| panic!("never within the target: {frames:?}"));
    let took: f32 = frames[..at].iter().sum();
    eprintln!("within the target after {took:.0} ms of frames: {frames:?}");
    assert!(frames[0] > 2.0 * 400.0, "the scene is not slow to begin with: {frames:?}");
    assert!(took < 3000.0, "within the target only after {took} ms of frames: {frames:?}");
    let mut after: Vec<f32> = frames[at..].iter().take(8).copied().collect();
    after.sort_by(f32::total_cmp);
    assert!(
        within(after[after.len() / 2]) && after[after.len() - 1] <= 1.5 * 400.0,
        "slow again after settling: {frames:?}"
    );
    assert!(text.contains("governor: adaptive"), "the governor did not coarsen the segments:\n{text}");
}

/// The viewer on wgpu's GL backend: the window shows the frame, and the log names the GL
/// adapter and what it does for want of surface view formats.
#[test]
fn the_viewer_draws_through_gl() {
    let args = ["--backend", "gl", "--width", "480", "--height", "320", "--model", "cube", "--material", "bricks"];
    let (s, mut children) =
        start_viewer(4, "gl", &[&args[..], &NO_GOVERNOR].concat(), &[], "info,tessera::app::surface=debug");
    s.check_window("on GL", (480, 320));
    let text = quit(&s, &mut children);
    assert!(text.contains("(Gl, Cpu)") || text.contains("(Gl,"), "not on GL:\n{text}");
    assert!(text.contains("no surface view formats"), "{text}");
}

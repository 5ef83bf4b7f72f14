//! The viewer in a real window: under the X server in DISPLAY (CI starts Xvfb), or under an
//! Xvfb this test starts itself when DISPLAY is unset.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The display to use, and the Xvfb started for it if there was none.
fn display() -> (String, Option<Xvfb>) {
    if let Ok(d) = std::env::var("DISPLAY")
        && !d.is_empty()
    {
        return (d, None);
    }
    let number = 90 + std::process::id() % 100;
    let name = format!(":{number}");
    let child = Command::new("Xvfb")
        .args([name.as_str(), "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("DISPLAY is unset and Xvfb could not be started (apt-get install xvfb)");
    let socket = format!("/tmp/.X11-unix/X{number}");
    let start = Instant::now();
    while !std::path::Path::new(&socket).exists() {
        assert!(start.elapsed() < Duration::from_secs(10), "Xvfb did not come up on {name}");
        std::thread::sleep(Duration::from_millis(50));
    }
    (name, Some(Xvfb(child)))
}

#[test]
fn viewer_runs_frames_and_saves_a_screenshot() {
    let (display, _xvfb) = display();
    let shot = std::env::temp_dir().join(format!("tessera-window-{}.png", std::process::id()));
    let _ = std::fs::remove_file(&shot);
    let start = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "30", "--width", "480", "--height", "320", "--screenshot", shot.to_str().unwrap()])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "viewer failed ({:?}):\n{log}", o.status);
    eprintln!("30 frames in {:.1} s", start.elapsed().as_secs_f32());

    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (480, 320));
    // Not blank: the panel's text and the lit model give many distinct colours, and the model
    // (right of the panel) and the panel (left) both differ from the clear colour.
    let distinct: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 200, "only {} colours", distinct.len());
    let clear = img.get_pixel(img.width() - 2, 2).0;
    let model = img.get_pixel(img.width() * 5 / 8, img.height() / 2).0;
    assert_ne!(model, clear, "no model in the middle of the view");
    let panel_pixels = (0..img.height()).filter(|&y| img.get_pixel(40, y).0 != clear).count();
    assert!(panel_pixels as u32 > img.height() / 2, "no panel on the left");

    // Refuses to overwrite the screenshot without --force.
    let again = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", "--frames", "1", "--screenshot", shot.to_str().unwrap()])
        .env("DISPLAY", &display)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
}

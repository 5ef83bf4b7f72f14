//! Camera paths: a flight recorded in the viewer (`R`) or bundled, replayed by `render --path`
//! and timed by `bench --path`. A path is a list of camera poses with their times, written as
//! JSON (`tessera-path-NNNN.json`), so that a flight can be shown, compared and measured again.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::camera::Camera;

/// The name that stands for the bundled path over the default scene, the fly-through
/// `bench --adaptive` times.
pub const BUNDLED_FLY_THROUGH: &str = "fly-through";

/// One pose of a path, at `time` seconds from its start.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PathFrame {
    pub time: f32,
    pub position: [f32; 3],
    /// The way the camera looks and its up direction (need not be unit length).
    pub forward: [f32; 3],
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

/// A camera path: its poses in time order.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraPath {
    pub frames: Vec<PathFrame>,
}

impl PathFrame {
    pub fn of(time: f32, c: &Camera) -> Self {
        Self {
            time,
            position: c.position.into(),
            forward: c.forward.into(),
            up: c.up.into(),
            fov_y_degrees: c.fov_y.to_degrees(),
            near: c.near,
            far: c.far,
        }
    }

    pub fn camera(&self) -> Camera {
        let forward = Vec3::from(self.forward).normalize();
        // Up made orthogonal to forward, as `Camera` keeps it.
        let right = forward.cross(Vec3::from(self.up)).normalize();
        Camera {
            position: self.position.into(),
            forward,
            up: right.cross(forward),
            fov_y: self.fov_y_degrees.to_radians(),
            near: self.near,
            far: self.far,
        }
    }

    /// What is wrong with this pose, if anything.
    fn problem(&self) -> Option<String> {
        let numbers = [self.time, self.fov_y_degrees, self.near, self.far]
            .into_iter()
            .chain(self.position)
            .chain(self.forward)
            .chain(self.up);
        let (forward, up) = (Vec3::from(self.forward), Vec3::from(self.up));
        if numbers.into_iter().any(|x| !x.is_finite()) {
            Some("a value is not a finite number".into())
        } else if forward.length() < 1e-6 {
            Some("forward is zero".into())
        } else if forward.normalize().cross(up).length() < 1e-6 {
            Some("up is zero or along forward".into())
        } else if !(1.0..=170.0).contains(&self.fov_y_degrees) {
            Some(format!("fov_y_degrees {} is outside 1..=170", self.fov_y_degrees))
        } else if !(self.near > 0.0 && self.far > self.near) {
            Some(format!("near {} and far {} are not 0 < near < far", self.near, self.far))
        } else {
            None
        }
    }
}

impl CameraPath {
    /// The path `name` names: the bundled fly-through, or a JSON file.
    pub fn load(name: &str) -> Result<Self> {
        let file = if name == BUNDLED_FLY_THROUGH { bundled_fly_through() } else { PathBuf::from(name) };
        let text =
            std::fs::read_to_string(&file).with_context(|| format!("{}: cannot read the path", file.display()))?;
        Self::from_json(&text).with_context(|| format!("{}: not a camera path", file.display()))
    }

    /// Parses and checks a path: at least one frame, every number finite, times in order.
    pub fn from_json(text: &str) -> Result<Self> {
        let path: Self = serde_json::from_str(text)?;
        if path.frames.is_empty() {
            bail!("it has no frames");
        }
        for (i, f) in path.frames.iter().enumerate() {
            if let Some(p) = f.problem() {
                bail!("frame {i}: {p}");
            }
        }
        if let Some(i) = path.frames.windows(2).position(|w| w[1].time < w[0].time) {
            bail!("frame {}: its time {} is before the frame before it", i + 1, path.frames[i + 1].time);
        }
        Ok(path)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a path serialises") + "\n"
    }

    /// Writes the path to the first free `tessera-path-NNNN.json` in `dir`, never over a file.
    pub fn save_new(&self, dir: &Path) -> Result<PathBuf> {
        for i in 1..10000 {
            let file = dir.join(format!("tessera-path-{i:04}.json"));
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&file) {
                Ok(mut f) => {
                    use std::io::Write;
                    f.write_all(self.to_json().as_bytes())
                        .with_context(|| format!("{}: cannot write", file.display()))?;
                    return Ok(file);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e).with_context(|| format!("{}: cannot write", file.display())),
            }
        }
        bail!("{}: every tessera-path-NNNN.json is taken", dir.display())
    }

    /// The cameras to draw: every frame's, or with `fps`, one every 1/fps seconds from the
    /// first frame's time to the last's, each between its two frames.
    pub fn cameras(&self, fps: Option<f32>) -> Vec<Camera> {
        let Some(fps) = fps else {
            return self.frames.iter().map(PathFrame::camera).collect();
        };
        let (start, end) = (self.frames[0].time, self.frames[self.frames.len() - 1].time);
        let count = ((end - start) * fps + 1e-4).floor() as usize + 1;
        (0..count).map(|k| self.at(start + k as f32 / fps)).collect()
    }

    /// The camera at `time`, between the frames either side of it (the first or last beyond).
    pub fn at(&self, time: f32) -> Camera {
        let next = self.frames.partition_point(|f| f.time <= time);
        if next == 0 || next == self.frames.len() {
            return self.frames[next.saturating_sub(1)].camera();
        }
        let (a, b) = (&self.frames[next - 1], &self.frames[next]);
        let t = if b.time > a.time { (time - a.time) / (b.time - a.time) } else { 0.0 };
        let lerp = |x: [f32; 3], y: [f32; 3]| Vec3::from(x).lerp(Vec3::from(y), t).into();
        let mix = |x: f32, y: f32| x + (y - x) * t;
        PathFrame {
            time,
            position: lerp(a.position, b.position),
            forward: lerp(Vec3::from(a.forward).normalize().into(), Vec3::from(b.forward).normalize().into()),
            up: lerp(a.up, b.up),
            fov_y_degrees: mix(a.fov_y_degrees, b.fov_y_degrees),
            near: mix(a.near, b.near),
            far: mix(a.far, b.far),
        }
        .camera()
    }
}

/// The bundled path's file: the fly-through over the default scene (`bench::fly_through`
/// makes it and checks it).
pub fn bundled_fly_through() -> PathBuf {
    crate::assets::assets_dir().join("paths").join("fly-through.json")
}

/// The viewer's recording: the camera of every frame drawn while `R` is on, timed from the
/// first.
#[derive(Debug)]
pub struct PathRecorder {
    start: std::time::Instant,
    path: CameraPath,
}

impl PathRecorder {
    pub fn start() -> Self {
        Self { start: std::time::Instant::now(), path: CameraPath::default() }
    }

    pub fn record(&mut self, camera: &Camera) {
        self.path.frames.push(PathFrame::of(self.start.elapsed().as_secs_f32(), camera));
    }

    /// Frames recorded so far.
    pub fn frames(&self) -> usize {
        self.path.frames.len()
    }

    /// The frames recorded, as a path.
    pub fn finish(self) -> CameraPath {
        self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(time: f32, x: f32) -> PathFrame {
        PathFrame::of(time, &Camera::looking_at(Vec3::new(x, 1.0, 3.0), Vec3::ZERO, 50f32.to_radians()))
    }

    #[test]
    fn a_path_survives_its_file_and_gives_back_its_cameras() {
        let path = CameraPath { frames: vec![frame(0.0, 0.0), frame(0.5, 1.0), frame(1.0, 2.0)] };
        let back = CameraPath::from_json(&path.to_json()).unwrap();
        assert_eq!(back, path);
        let c = back.cameras(None);
        let original = Camera::looking_at(Vec3::new(1.0, 1.0, 3.0), Vec3::ZERO, 50f32.to_radians());
        assert!((c[1].position - original.position).length() < 1e-6);
        assert!((c[1].forward - original.forward).length() < 1e-6 && (c[1].up - original.up).length() < 1e-5);
        assert!((c[1].fov_y - original.fov_y).abs() < 1e-6);
    }

    #[test]
    fn a_frame_rate_resamples_between_the_frames() {
        let path = CameraPath { frames: vec![frame(0.0, 0.0), frame(1.0, 2.0)] };
        let c = path.cameras(Some(4.0));
        assert_eq!(c.len(), 5);
        assert!((c[1].position.x - 0.5).abs() < 1e-5 && (c[4].position.x - 2.0).abs() < 1e-5);
        assert_eq!(path.cameras(Some(0.5)).len(), 1);
        // Beyond its ends a path holds its first and last pose.
        assert_eq!(path.at(-1.0).position, path.frames[0].camera().position);
        assert_eq!(path.at(9.0).position, path.frames[1].camera().position);
    }

    #[test]
    fn bad_paths_are_refused_with_what_is_wrong() {
        let bad = |text: &str, says: &str| {
            let e = format!("{:#}", CameraPath::from_json(text).unwrap_err());
            assert!(e.contains(says), "{e} lacks {says}");
        };
        let one = serde_json::to_value(frame(0.0, 1.0)).unwrap();
        let with = |key: &str, v: serde_json::Value| {
            let mut f = one.clone();
            f[key] = v;
            serde_json::json!({ "frames": [f] }).to_string()
        };
        bad("{\"frames\": [", "EOF");
        bad("{\"frames\": []}", "no frames");
        bad("{\"frames\": [{\"time\": NaN}]}", "expected value");
        bad(&with("position", serde_json::json!([1e39, 0, 0])), "not a finite number");
        bad(&with("forward", serde_json::json!([0, 0, 0])), "forward is zero");
        bad(&with("up", serde_json::json!(one["forward"])), "along forward");
        bad(&with("fov_y_degrees", serde_json::json!(0.0)), "outside 1..=170");
        bad(&with("far", serde_json::json!(0.0)), "near");
        bad(&with("speed", serde_json::json!(1.0)), "unknown field");
        let backwards = CameraPath { frames: vec![frame(1.0, 0.0), frame(0.5, 1.0)] };
        bad(&backwards.to_json(), "frame 1: its time 0.5 is before");
    }

    #[test]
    fn a_saved_path_takes_the_next_free_name() {
        let dir = std::env::temp_dir().join(format!("tessera-path-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut recorder = PathRecorder::start();
        recorder.record(&Camera::default());
        recorder.record(&Camera::default());
        let path = recorder.finish();
        assert_eq!(path.frames.len(), 2);
        assert!(path.frames[1].time >= path.frames[0].time);
        let first = path.save_new(&dir).unwrap();
        let second = path.save_new(&dir).unwrap();
        assert_eq!(first.file_name().unwrap(), "tessera-path-0001.json");
        assert_eq!(second.file_name().unwrap(), "tessera-path-0002.json");
        assert_eq!(CameraPath::load(first.to_str().unwrap()).unwrap(), path);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

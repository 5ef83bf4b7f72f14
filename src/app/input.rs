//! Keyboard and mouse state for the fly camera, apart from the window so it is easy to follow.
//! The camera moves by the time each key was held, from the times its events came, not by the
//! frames it was down for: a tap shorter than a frame moves a tap's worth, and a slow frame
//! neither loses a press nor stretches it.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use glam::Vec3;
use winit::keyboard::KeyCode;

use crate::scene::camera::Camera;

/// Units per second; Shift multiplies it by [`FAST_FACTOR`].
pub const DEFAULT_SPEED: f32 = 1.5;
pub const FAST_FACTOR: f32 = 4.0;
/// The longest a key's hold counts between two events or frames: a stall longer than this
/// (a scene loading) is not flown through.
pub const MAX_STEP: Duration = Duration::from_secs(2);

#[derive(Default)]
pub struct FlyInput {
    /// The keys down as of `flown_to`.
    held: HashSet<KeyCode>,
    /// Key events since `flown_to`, in the order they came, with when they came.
    pending: Vec<(Instant, KeyCode, bool)>,
    /// The time up to which the camera has moved; `None` before the first frame.
    flown_to: Option<Instant>,
    pub looking: bool,
    last_cursor: Option<(f64, f64)>,
}

impl FlyInput {
    /// A key pressed or released at `at`; the camera moves for it at the next [`fly`](Self::fly).
    pub fn key(&mut self, code: KeyCode, pressed: bool, at: Instant) {
        self.pending.push((at, code, pressed));
    }

    /// Forgets held keys, as when the window loses focus and would miss their release.
    pub fn clear(&mut self) {
        self.held.clear();
        self.pending.clear();
        self.looking = false;
        self.last_cursor = None;
    }

    /// The right button went down or up. The cursor's last position stays: the drag's first
    /// motion turns from where the button went down.
    pub fn set_looking(&mut self, on: bool) {
        self.looking = on;
    }

    /// A cursor position; while the right button is held, the motion since the last one looks.
    pub fn cursor(&mut self, camera: &mut Camera, x: f64, y: f64) {
        if self.looking
            && let Some((lx, ly)) = self.last_cursor
        {
            camera.mouse_look((x - lx) as f32, (y - ly) as f32);
        }
        self.last_cursor = Some((x, y));
    }

    /// The camera-frame direction the held keys ask for: x right, y up, z forward.
    pub fn direction(&self) -> Vec3 {
        let on = |keys: &[KeyCode]| keys.iter().any(|k| self.held.contains(k));
        let axis = |pos: bool, neg: bool| f32::from(u8::from(pos)) - f32::from(u8::from(neg));
        Vec3::new(
            axis(on(&[KeyCode::KeyD]), on(&[KeyCode::KeyA])),
            axis(
                on(&[KeyCode::KeyE, KeyCode::Space]),
                on(&[KeyCode::KeyQ, KeyCode::ControlLeft, KeyCode::ControlRight]),
            ),
            axis(on(&[KeyCode::KeyW]), on(&[KeyCode::KeyS])),
        )
    }

    /// Moves the camera at `speed` units a second up to `now`: through each stretch between
    /// key events with the keys that were down in it.
    pub fn fly(&mut self, camera: &mut Camera, speed: f32, now: Instant) {
        let mut from = self.flown_to.unwrap_or(now);
        for (at, code, pressed) in std::mem::take(&mut self.pending) {
            let at = at.clamp(from, now.max(from));
            self.step(camera, speed, at - from);
            if pressed {
                self.held.insert(code);
            } else {
                self.held.remove(&code);
            }
            from = at;
        }
        self.step(camera, speed, now.saturating_duration_since(from));
        self.flown_to = Some(now);
    }

    /// Moves the camera for `time` with the keys held now.
    fn step(&self, camera: &mut Camera, speed: f32, time: Duration) {
        let fast = self.held.contains(&KeyCode::ShiftLeft) || self.held.contains(&KeyCode::ShiftRight);
        let seconds = time.min(MAX_STEP).as_secs_f32();
        camera.fly(self.direction(), speed * if fast { FAST_FACTOR } else { 1.0 } * seconds);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distance(events: &[(f32, KeyCode, bool)], frames: &[f32]) -> f32 {
        let start = Instant::now();
        let at = |s: f32| start + Duration::from_secs_f32(s);
        let mut camera = Camera::default();
        let from = camera.position;
        let mut input = FlyInput::default();
        input.fly(&mut camera, 1.0, at(0.0));
        let mut events = events.iter().peekable();
        for &frame in frames {
            while let Some(&&(t, code, pressed)) = events.peek().filter(|e| e.0 <= frame) {
                input.key(code, pressed, at(t));
                events.next();
            }
            input.fly(&mut camera, 1.0, at(frame));
        }
        (camera.position - from).length()
    }

    #[test]
    fn a_key_moves_the_camera_by_the_time_it_was_held_whatever_the_frames() {
        let tap = [(0.2, KeyCode::KeyW, true), (0.5, KeyCode::KeyW, false)];
        // One frame a second: the press and release both come between two frames.
        assert!((distance(&tap, &[1.0, 2.0]) - 0.3).abs() < 1e-4);
        // Sixty frames a second, the same press.
        let frames: Vec<f32> = (1..=120).map(|i| i as f32 / 60.0).collect();
        assert!((distance(&tap, &frames) - 0.3).abs() < 1e-4);
        // Held across a frame: the part before it and the part after it.
        let across = [(0.5, KeyCode::KeyW, true), (1.25, KeyCode::KeyW, false)];
        assert!((distance(&across, &[1.0, 2.0]) - 0.75).abs() < 1e-4);
        // Shift for part of the hold: that part four times as far.
        let fast = [(0.0, KeyCode::KeyW, true), (0.5, KeyCode::ShiftLeft, true), (0.75, KeyCode::KeyW, false)];
        assert!((distance(&fast, &[1.0]) - (0.5 + 0.25 * FAST_FACTOR)).abs() < 1e-4);
    }

    #[test]
    fn a_drag_turns_by_every_pixel_dragged() {
        let mut camera = Camera::default();
        let before = camera.forward;
        let mut input = FlyInput::default();
        input.cursor(&mut camera, 200.0, 160.0);
        input.set_looking(true);
        for i in 1..=7 {
            input.cursor(&mut camera, 200.0 + 10.0 * f64::from(i), 160.0);
        }
        input.set_looking(false);
        input.cursor(&mut camera, 300.0, 160.0);
        let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z).normalize();
        let turned = flat(before).angle_between(flat(camera.forward));
        assert!((turned - 70.0 * crate::scene::camera::LOOK_RADIANS_PER_PIXEL).abs() < 1e-4, "{turned}");
    }

    #[test]
    fn a_stall_is_not_flown_through_and_focus_lost_forgets_the_keys() {
        let held = [(0.0, KeyCode::KeyW, true)];
        assert!((distance(&held, &[10.0]) - MAX_STEP.as_secs_f32()).abs() < 1e-4);
        let start = Instant::now();
        let mut camera = Camera::default();
        let from = camera.position;
        let mut input = FlyInput::default();
        input.fly(&mut camera, 1.0, start);
        input.key(KeyCode::KeyW, true, start);
        input.clear();
        input.fly(&mut camera, 1.0, start + Duration::from_secs(1));
        assert_eq!(camera.position, from);
    }
}

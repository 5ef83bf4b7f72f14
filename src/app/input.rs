//! Keyboard and mouse state for the fly camera, apart from the window so it is easy to follow.

use std::collections::HashSet;

use glam::Vec3;
use winit::keyboard::KeyCode;

use crate::scene::camera::Camera;

/// Units per second; Shift multiplies it by [`FAST_FACTOR`].
pub const DEFAULT_SPEED: f32 = 1.5;
pub const FAST_FACTOR: f32 = 4.0;

#[derive(Default)]
pub struct FlyInput {
    held: HashSet<KeyCode>,
    pub looking: bool,
    last_cursor: Option<(f64, f64)>,
}

impl FlyInput {
    pub fn key(&mut self, code: KeyCode, pressed: bool) {
        if pressed {
            self.held.insert(code);
        } else {
            self.held.remove(&code);
        }
    }

    /// Forgets held keys, as when the window loses focus and would miss their release.
    pub fn clear(&mut self) {
        self.held.clear();
        self.looking = false;
    }

    pub fn set_looking(&mut self, on: bool) {
        self.looking = on;
        self.last_cursor = None;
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

    /// Moves the camera for `dt` seconds at `speed` units a second.
    pub fn fly(&self, camera: &mut Camera, speed: f32, dt: f32) {
        let fast = self.held.contains(&KeyCode::ShiftLeft) || self.held.contains(&KeyCode::ShiftRight);
        camera.fly(self.direction(), speed * if fast { FAST_FACTOR } else { 1.0 } * dt);
    }
}

//! The first-person fly camera of the thesis (6.7): a position with forward and up vectors that
//! mouse looks rotate, and a perspective projection whose field of view the wheel changes.

use glam::{Mat4, Quat, Vec3};

/// Radians of turn per pixel of mouse motion: the thesis turns by `xrel / 70`.
pub const LOOK_RADIANS_PER_PIXEL: f32 = 1.0 / 70.0;
/// Degrees of field of view per wheel notch. The thesis adds `wheel.y * 0.01` radians (0.57°),
/// which takes over a hundred notches to cross the useful range; two degrees keeps its
/// direction and makes the wheel usable.
pub const FOV_DEG_PER_WHEEL_STEP: f32 = 2.0;
pub const FOV_MIN_DEG: f32 = 10.0;
pub const FOV_MAX_DEG: f32 = 120.0;
/// Keeps the forward vector away from the world up axis so `cross(up, forward)` stays defined.
const MAX_PITCH_COS: f32 = 0.995;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    /// Unit vector the camera looks along.
    pub forward: Vec3,
    /// Unit vector orthogonal to `forward`.
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

impl Default for Camera {
    /// The documented default view used by `tessera render`: the unit-box model seen from the
    /// front, slightly from the right and above, about 4.4 units away (the whole unit box fits
    /// at any aspect ratio down to square).
    fn default() -> Self {
        Self::looking_at(Vec3::new(1.9, 1.6, 3.6), Vec3::ZERO, 50f32.to_radians())
    }
}

impl Camera {
    /// A camera at `position` looking at `target`, with +Y up; looking straight up or down,
    /// with +Z as the up reference instead, where +Y gives no horizon.
    pub fn looking_at(position: Vec3, target: Vec3, fov_y: f32) -> Self {
        let forward = (target - position).normalize();
        let reference = if forward.cross(Vec3::Y).length() < 1e-6 { Vec3::Z } else { Vec3::Y };
        let right = forward.cross(reference).normalize();
        let up = right.cross(forward).normalize();
        Self { position, forward, up, fov_y, near: 0.01, far: 100.0 }
    }

    pub fn right(&self) -> Vec3 {
        self.forward.cross(self.up).normalize()
    }

    pub fn view(&self) -> Mat4 {
        Mat4::look_to_rh(self.position, self.forward, self.up)
    }

    /// wgpu clip space: depth 0..1.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_rh(self.fov_y, aspect.max(1e-3), self.near, self.far)
    }

    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// The thesis' LookHorizontal: rotate forward and up about the world up axis, so the
    /// horizon stays level however far one turns.
    pub fn look_horizontal(&mut self, angle: f32) {
        let q = Quat::from_axis_angle(Vec3::Y, angle);
        self.forward = (q * self.forward).normalize();
        self.up = (q * self.up).normalize();
    }

    /// The thesis' LookVertical: rotate forward about the right axis, then rebuild up. Pitch
    /// stops short of straight up or down, where the right axis would vanish.
    pub fn look_vertical(&mut self, angle: f32) {
        let right = Vec3::Y.cross(self.forward).normalize();
        let forward = (Quat::from_axis_angle(right, angle) * self.forward).normalize();
        if forward.dot(Vec3::Y).abs() > MAX_PITCH_COS {
            return;
        }
        self.forward = forward;
        self.up = forward.cross(right).normalize();
    }

    /// A right-button drag of (dx, dy) pixels, as the thesis maps it.
    pub fn mouse_look(&mut self, dx: f32, dy: f32) {
        self.look_horizontal(-dx * LOOK_RADIANS_PER_PIXEL);
        self.look_vertical(dy * LOOK_RADIANS_PER_PIXEL);
    }

    /// A wheel turn: scrolling up (positive) narrows the view, as zooming in does.
    pub fn zoom(&mut self, wheel_steps: f32) {
        self.set_fov_deg(self.fov_y.to_degrees() - wheel_steps * FOV_DEG_PER_WHEEL_STEP);
    }

    pub fn set_fov_deg(&mut self, deg: f32) {
        self.fov_y = deg.clamp(FOV_MIN_DEG, FOV_MAX_DEG).to_radians();
    }

    /// Moves in the camera's frame: x right, y world up, z forward.
    pub fn fly(&mut self, local: Vec3, distance: f32) {
        if local == Vec3::ZERO {
            return;
        }
        let dir = self.right() * local.x + Vec3::Y * local.y + self.forward * local.z;
        self.position += dir.normalize() * distance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(a: Vec3, b: Vec3) {
        assert!((a - b).length() < 1e-4, "{a} != {b}");
    }

    #[test]
    fn view_maps_position_to_origin_and_forward_to_minus_z() {
        let cam = Camera::looking_at(Vec3::new(3.0, 2.0, 1.0), Vec3::new(0.0, 0.5, 0.0), 1.0);
        let v = cam.view();
        assert_close(v.transform_point3(cam.position), Vec3::ZERO);
        assert_close(v.transform_vector3(cam.forward), Vec3::NEG_Z);
        assert_close(v.transform_vector3(cam.up), Vec3::Y);
    }

    #[test]
    fn projection_puts_near_and_far_at_depth_0_and_1() {
        let cam = Camera::default();
        let p = cam.projection(16.0 / 9.0);
        let near = p.project_point3(Vec3::new(0.0, 0.0, -cam.near));
        let far = p.project_point3(Vec3::new(0.0, 0.0, -cam.far));
        assert!(near.z.abs() < 1e-4 && (far.z - 1.0).abs() < 1e-4, "{near} {far}");
    }

    #[test]
    fn looks_keep_the_frame_orthonormal_and_the_horizon_level() {
        let mut cam = Camera::default();
        for i in 0..500 {
            cam.mouse_look((i % 37) as f32 - 18.0, (i % 23) as f32 - 11.0);
            assert!((cam.forward.length() - 1.0).abs() < 1e-4);
            assert!((cam.up.length() - 1.0).abs() < 1e-4);
            assert!(cam.forward.dot(cam.up).abs() < 1e-3);
            // Level horizon: the right vector has no vertical component.
            assert!(cam.right().y.abs() < 1e-3, "right = {}", cam.right());
        }
    }

    #[test]
    fn horizontal_look_by_a_full_turn_returns_home() {
        let mut cam = Camera::default();
        let start = cam;
        for _ in 0..70 {
            cam.mouse_look(std::f32::consts::TAU, 0.0);
        }
        assert_close(cam.forward, start.forward);
    }

    #[test]
    fn vertical_look_stops_before_the_pole() {
        let mut cam = Camera::default();
        for _ in 0..100 {
            cam.mouse_look(0.0, -40.0);
        }
        assert!(cam.forward.y < 1.0 && cam.forward.y > 0.9, "{}", cam.forward);
        assert!(cam.forward.dot(cam.up).abs() < 1e-3);
    }

    #[test]
    fn zoom_is_clamped() {
        let mut cam = Camera::default();
        cam.zoom(1e6);
        assert!((cam.fov_y.to_degrees() - FOV_MIN_DEG).abs() < 1e-3);
        cam.zoom(-1e6);
        assert!((cam.fov_y.to_degrees() - FOV_MAX_DEG).abs() < 1e-3);
    }

    #[test]
    fn fly_moves_along_the_camera_axes() {
        let mut cam = Camera::looking_at(Vec3::ZERO, Vec3::NEG_Z, 1.0);
        cam.fly(Vec3::Z, 2.0);
        assert_close(cam.position, Vec3::new(0.0, 0.0, -2.0));
        cam.fly(Vec3::X, 1.0);
        assert_close(cam.position, Vec3::new(1.0, 0.0, -2.0));
        cam.fly(Vec3::Y, 1.0);
        assert_close(cam.position, Vec3::new(1.0, 1.0, -2.0));
    }
}

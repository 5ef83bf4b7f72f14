//! Rust mirrors of the uniform structs in `shaders/frame.wgsl`.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4};

use crate::scene::camera::Camera;
use crate::settings::RenderSettings;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub model: [[f32; 4]; 4],
    pub normal_matrix: [[f32; 4]; 4],
    pub camera_pos: [f32; 4],
    pub light_dir: [f32; 4],
    pub light_color: [f32; 4],
    pub params: [f32; 4],
    pub flags: [u32; 4],
    /// Set by the feedback pass alone (see `frame.wgsl`).
    pub feedback: [f32; 4],
    /// 1: back faces are drawn in the flag colour (`RenderSettings::flag_back_faces`).
    pub flag_back_faces: u32,
    pub _pad: [u32; 3],
}

impl FrameUniforms {
    /// `bump`: bump-mapping factor (bump scale over the mesh's world length per uv unit).
    pub fn new(
        camera: &Camera,
        settings: &RenderSettings,
        model: Mat4,
        aspect: f32,
        target_is_srgb: bool,
        bump: f32,
    ) -> Self {
        let normal = Mat4::from_mat3(Mat3::from_mat4(model).inverse().transpose());
        let light = &settings.light;
        Self {
            view_proj: camera.view_projection(aspect).to_cols_array_2d(),
            model: model.to_cols_array_2d(),
            normal_matrix: normal.to_cols_array_2d(),
            camera_pos: camera.position.extend(1.0).into(),
            light_dir: light.direction.normalize_or_zero().extend(0.0).into(),
            light_color: light.color.extend(light.ambient).into(),
            params: [settings.specular_power, settings.displace_ratio, bump, 0.0],
            flags: [
                u32::from(settings.color_texture),
                u32::from(settings.show_normals),
                u32::from(target_is_srgb),
                settings.vt_debug as u32,
            ],
            feedback: [0.0; 4],
            flag_back_faces: u32::from(settings.flag_back_faces),
            _pad: [0; 3],
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MaterialUniforms {
    pub specular_color: [f32; 4],
    /// See `height_atlas::AtlasLayout::uniform`.
    pub height_atlas: [u32; 4],
}

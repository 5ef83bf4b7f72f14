//! The uniform structs of `shaders/frame.wgsl` and `shaders/material_direct.wgsl`, with their
//! WGSL twins checked by `gpu::layout`.

use glam::{Mat3, Mat4};

use crate::scene::camera::Camera;
use crate::settings::{Light, LightKind, MAX_LIGHTS, RenderSettings};

/// `LightUniform::kind` of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 0;
/// `LightUniform::kind` of a point light.
pub const LIGHT_POINT: u32 = 1;

crate::gpu_struct! {
    /// One light as the shaders read it (`LightUniform` in frame.wgsl).
    pub struct LightUniform {
        /// A directional light's unit vector towards it, or a point light's world position.
        pub vector: [f32; 3],
        /// `LIGHT_DIRECTIONAL` or `LIGHT_POINT`.
        pub kind: u32,
        pub color: [f32; 3],
        pub intensity: f32,
    }
}

impl LightUniform {
    /// An unused slot.
    pub const OFF: Self = Self { vector: [0.0, 1.0, 0.0], kind: LIGHT_DIRECTIONAL, color: [0.0; 3], intensity: 0.0 };
}

impl From<&Light> for LightUniform {
    fn from(light: &Light) -> Self {
        let (vector, kind) = match light.kind {
            LightKind::Directional => (light.vector.normalize_or(glam::Vec3::Y), LIGHT_DIRECTIONAL),
            LightKind::Point => (light.vector, LIGHT_POINT),
        };
        Self { vector: vector.into(), kind, color: light.color.into(), intensity: light.intensity }
    }
}

crate::gpu_struct! {
    /// The per-pass uniforms every surface shader reads (`FrameUniforms` in frame.wgsl).
    pub struct FrameUniforms {
        pub view_proj: [[f32; 4]; 4],
        pub model: [[f32; 4]; 4],
        /// Inverse transpose of the model matrix's upper 3×3, as a mat4 for alignment.
        pub normal_matrix: [[f32; 4]; 4],
        /// `RenderSettings::lights`; the first `light_count` are lit with.
        pub lights: [LightUniform; MAX_LIGHTS],
        pub camera_pos: [f32; 3],
        pub specular_power: f32,
        pub ambient: f32,
        pub light_count: u32,
        pub displace_ratio: f32,
        /// Bump scale over the mesh's world length per uv unit.
        pub bump_factor: f32,
        /// Mip offset of this pass: the feedback pass renders smaller, so its derivatives are
        /// larger by this many levels.
        pub lod_offset: f32,
        /// Mip bias of every material lookup (`RenderSettings::lod_bias`).
        pub lod_bias: f32,
        pub color_texture: u32,
        pub show_normals: u32,
        /// 1 when the target stores sRGB, so raw values such as normals are pre-linearised.
        pub target_srgb: u32,
        /// `VtDebug` as a number: 0 off, 1 mip level, 2 page.
        pub vt_debug: u32,
        /// 1: back faces are drawn in the flag colour (`RenderSettings::flag_back_faces`).
        pub flag_back_faces: u32,
        /// The feedback pass only: log2 of the tessellation level whose vertex-stage height
        /// lookups it requests pages for, where `feedback_vertex_heights` is 1.
        pub feedback_tess_log2: f32,
        pub feedback_vertex_heights: u32,
        /// `settings::Reflectance`, for the lighting models that take it.
        pub roughness: f32,
        pub fresnel_f0: f32,
        pub diffuse_share: f32,
        pub metallic: f32,
        /// Adaptive tessellation: an edge's level is its world length × `tess_per_length` /
        /// its distance from the eye, clamped to 1..=`tess_max` (0 and 1 in uniform mode).
        pub tess_per_length: f32,
        pub tess_max: f32,
        /// The mesh's mean world length per uv unit.
        pub world_per_uv: f32,
        /// 1 in adaptive mode.
        pub tess_adaptive: u32,
        /// 1: displacement shows its levels (`RenderSettings::show_tess_levels`).
        pub tess_debug: u32,
        /// Adaptive tessellation's flatness threshold in the units of a level: the flatness
        /// pixels over the target pixels per segment (0: the flatness rule is off).
        pub tess_flat_level: f32,
        /// The main pass's page requests (`render::materials::feedback`): one pixel of each tile of
        /// `feedback_tile` pixels a side asks each frame (0: the main pass asks nothing), into
        /// the tile's slot in rows of `feedback_tiles_x`; which pixel turns with
        /// `feedback_frame`.
        pub feedback_tile: u32,
        pub feedback_tiles_x: u32,
        pub feedback_frame: u32,
        /// WGSL aligns the matrix to 16 bytes.
        pub _pad: [u32; 2],
        /// The inverse of `view_proj` (the visibility buffer's shading pass unprojects depths).
        pub inverse_view_proj: [[f32; 4]; 4],
        /// `RenderSettings::clear_color`, for the visibility buffer's empty samples.
        pub background: [f32; 4],
    }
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
        let view_proj = camera.view_projection(aspect);
        let mut lights = [LightUniform::OFF; MAX_LIGHTS];
        for (slot, light) in lights.iter_mut().zip(settings.lights.lights()) {
            *slot = LightUniform::from(light);
        }
        Self {
            view_proj: view_proj.to_cols_array_2d(),
            model: model.to_cols_array_2d(),
            normal_matrix: normal.to_cols_array_2d(),
            lights,
            camera_pos: camera.position.into(),
            specular_power: settings.specular_power,
            ambient: settings.lights.ambient,
            light_count: settings.lights.lights().len() as u32,
            displace_ratio: settings.displace_ratio,
            bump_factor: bump,
            lod_offset: 0.0,
            lod_bias: settings.lod_bias,
            color_texture: u32::from(settings.color_texture),
            show_normals: u32::from(settings.show_normals),
            target_srgb: u32::from(target_is_srgb),
            vt_debug: settings.vt_debug as u32,
            flag_back_faces: u32::from(settings.flag_back_faces),
            feedback_tess_log2: 0.0,
            feedback_vertex_heights: 0,
            roughness: settings.reflectance.roughness,
            fresnel_f0: settings.reflectance.fresnel_f0,
            diffuse_share: settings.reflectance.diffuse_share,
            metallic: settings.reflectance.metallic,
            tess_per_length: 0.0,
            tess_max: 1.0,
            world_per_uv: 1.0,
            tess_adaptive: 0,
            tess_debug: u32::from(settings.show_tess_levels),
            tess_flat_level: 0.0,
            feedback_tile: 0,
            feedback_tiles_x: 0,
            feedback_frame: 0,
            _pad: [0; 2],
            inverse_view_proj: view_proj.inverse().to_cols_array_2d(),
            background: settings.clear_color.map(|c| c as f32),
        }
    }
}

/// Every material's specular albedo, which its specular map multiplies.
pub const SPECULAR_COLOR: [f32; 3] = [1.0, 1.0, 1.0];

crate::gpu_struct! {
    /// A directly textured material's uniforms (`MaterialUniforms` in material_direct.wgsl).
    pub struct MaterialUniforms {
        /// Multiplied by the specular map.
        pub specular_color: [f32; 3],
        /// The height pyramid in the atlas (`height_atlas::AtlasLayout`): the finest level
        /// stored, the level-0 size, and the pyramid's level count.
        pub height_first_level: u32,
        pub height_size: [u32; 2],
        pub height_levels: u32,
        pub _pad: u32,
    }
}

//! What the user controls, in one place: the panel and the CLI write it, the renderer reads it.

use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Technique {
    /// Blinn-Phong with the colour texture (thesis pipeline 1).
    BlinnPhong,
    /// Blinn-Phong with tangent-space normal mapping (thesis pipeline 2).
    NormalMap,
}

impl Technique {
    pub const ALL: [Technique; 2] = [Technique::BlinnPhong, Technique::NormalMap];

    pub fn name(self) -> &'static str {
        match self {
            Technique::BlinnPhong => "blinn-phong",
            Technique::NormalMap => "normal-map",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Technique::BlinnPhong => "Blinn-Phong",
            Technique::NormalMap => "Normal mapping",
        }
    }

    /// Whether the technique reads textures across the surface, which needs UVs.
    pub fn needs_uvs(self) -> bool {
        matches!(self, Technique::NormalMap)
    }
}

/// A directional light, as the thesis' light vector, colour and ambient intensity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Unit vector from the surface towards the light.
    pub direction: Vec3,
    pub color: Vec3,
    /// Ambient term = ambient × albedo (thesis 6.5).
    pub ambient: f32,
}

impl Light {
    /// Direction from azimuth (around +Y, 0 = towards +Z) and elevation, in degrees.
    pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        Vec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos()).normalize()
    }
}

impl Default for Light {
    fn default() -> Self {
        Self { direction: Self::direction_from_angles(35.0, 40.0), color: Vec3::ONE, ambient: 0.15 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub technique: Technique,
    /// Off: a white albedo, to judge the lighting alone.
    pub color_texture: bool,
    /// Output the shading normal as colour (n * 0.5 + 0.5).
    pub show_normals: bool,
    pub wireframe: bool,
    pub light: Light,
    pub specular_power: f32,
    /// Linear RGBA.
    pub clear_color: [f64; 4],
    /// Cull back faces (the default); tests turn it off to look for cracks.
    pub cull_back_faces: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            technique: Technique::NormalMap,
            color_texture: true,
            show_normals: false,
            wireframe: false,
            light: Light::default(),
            specular_power: 32.0,
            clear_color: [0.02, 0.025, 0.035, 1.0],
            cull_back_faces: true,
        }
    }
}

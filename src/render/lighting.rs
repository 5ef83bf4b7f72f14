//! The lighting models. Each is one WGSL file under `shaders/lighting/` that offers
//! `gpu_interface::LIGHTING_FUNCTIONS` (naga checks it), a CPU port of the same formula (for
//! the tests that hold the shader to it), and one line in [`MODELS`]; the composer puts the
//! file chosen by `RenderSettings::lighting` into the `<lighting>` slot.

use glam::Vec3;

use super::uniforms::FrameUniforms;
use crate::settings::LightingModel;

/// A lighting model: what the command line and the panel call it, and its WGSL.
#[derive(Debug)]
pub struct LightingInfo {
    /// The name `--lighting` takes.
    pub name: &'static str,
    /// What the panel shows.
    pub label: &'static str,
    /// The file's path under the shader folder.
    pub file: &'static str,
    /// The file as compiled in.
    pub source: &'static str,
    /// The same formula on the CPU.
    pub cpu: fn(&FrameUniforms, &ShadedPoint) -> Vec3,
    /// The settings it reads, which the panel shows for it.
    pub params: &'static [LightingParam],
}

/// A lighting model's setting beside the light and the maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightingParam {
    /// `RenderSettings::specular_power`.
    SpecularPower,
    /// `Reflectance::roughness`.
    Roughness,
    /// `Reflectance::fresnel_f0`.
    FresnelF0,
    /// `Reflectance::diffuse_share`.
    DiffuseShare,
    /// `Reflectance::metallic`.
    Metallic,
}

macro_rules! lighting_model {
    ($name:literal, $label:literal, $file:literal, $cpu:path, [$($param:ident),*]) => {
        LightingInfo {
            name: $name,
            label: $label,
            file: concat!("lighting/", $file),
            source: include_str!(concat!("../../shaders/lighting/", $file)),
            cpu: $cpu,
            params: &[$(LightingParam::$param),*],
        }
    };
}

/// Every lighting model; the first is the default. To add one, write its WGSL file and add
/// its line here.
#[rustfmt::skip]
pub const MODELS: &[LightingInfo] = &[
    lighting_model!("blinn-phong", "Blinn-Phong (thesis 6.5)", "blinn_phong.wgsl", cpu::blinn_phong, [SpecularPower]),
    lighting_model!("lambert", "Lambert", "lambert.wgsl", cpu::lambert, []),
    lighting_model!("phong", "Phong", "phong.wgsl", cpu::phong, [SpecularPower]),
    lighting_model!("cook-torrance", "Cook-Torrance (thesis)", "cook_torrance.wgsl", cpu::cook_torrance, [Roughness, FresnelF0, DiffuseShare]),
    lighting_model!("gltf", "glTF metallic-roughness", "gltf.wgsl", cpu::gltf, [Roughness, Metallic]),
];

impl LightingInfo {
    pub fn of(model: LightingModel) -> &'static LightingInfo {
        &MODELS[model.index()]
    }
}

/// The model after `model` in [`MODELS`], wrapping round (the viewer's L key).
pub fn next(model: LightingModel) -> LightingModel {
    LightingModel::from_index((model.index() + 1) % MODELS.len())
}

/// Every lighting model, as settings hold them.
pub fn all() -> impl Iterator<Item = LightingModel> {
    (0..MODELS.len()).map(LightingModel::from_index)
}

/// The model `--lighting NAME` names.
pub fn by_name(name: &str) -> Option<LightingModel> {
    MODELS.iter().position(|m| m.name == name).map(LightingModel::from_index)
}

/// A shaded point as the WGSL `SurfacePoint` holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadedPoint {
    pub world_pos: Vec3,
    /// Unit.
    pub normal: Vec3,
    pub albedo: Vec3,
    pub specular: Vec3,
}

/// The lighting models' formulas on the CPU, written as the WGSL files write them.
pub mod cpu {
    use std::f32::consts::PI;

    use glam::Vec3;

    use super::ShadedPoint;
    use crate::render::uniforms::FrameUniforms;

    /// (L, V, ambient term) of every model.
    fn common(f: &FrameUniforms, p: &ShadedPoint) -> (Vec3, Vec3, Vec3) {
        let l = Vec3::from(f.light_dir).normalize();
        let v = (Vec3::from(f.camera_pos) - p.world_pos).normalize();
        (l, v, f.ambient * p.albedo)
    }

    pub fn lambert(f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let (l, _, ambient) = common(f, p);
        ambient + Vec3::from(f.light_color) * (p.normal.dot(l).max(0.0) * p.albedo)
    }

    pub fn blinn_phong(f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let (l, v, ambient) = common(f, p);
        let h = (l + v).normalize();
        let n_dot_l = p.normal.dot(l).max(0.0);
        let spec = if n_dot_l > 0.0 { p.normal.dot(h).max(0.0).powf(f.specular_power) } else { 0.0 };
        ambient + Vec3::from(f.light_color) * (n_dot_l * p.albedo + spec * p.specular)
    }

    pub fn phong(f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let (l, v, ambient) = common(f, p);
        let r = (-l).reflect(p.normal);
        let n_dot_l = p.normal.dot(l).max(0.0);
        let spec = if n_dot_l > 0.0 { r.dot(v).max(0.0).powf(f.specular_power) } else { 0.0 };
        ambient + Vec3::from(f.light_color) * (n_dot_l * p.albedo + spec * p.specular)
    }

    pub fn cook_torrance(f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let (l, v, ambient) = common(f, p);
        let h = (l + v).normalize();
        let (n_dot_l, n_dot_v) = (p.normal.dot(l), p.normal.dot(v));
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            return ambient;
        }
        let (n_dot_h, v_dot_h) = (p.normal.dot(h).max(1e-4), v.dot(h).max(1e-4));
        let (m2, nh2) = (f.roughness * f.roughness, n_dot_h * n_dot_h);
        let d = ((nh2 - 1.0) / (m2 * nh2)).exp() / (PI * m2 * nh2 * nh2);
        let fresnel = f.fresnel_f0 + (1.0 - f.fresnel_f0) * (1.0 - v_dot_h).powi(5);
        let g = (2.0 * n_dot_h * n_dot_v / v_dot_h).min(2.0 * n_dot_h * n_dot_l / v_dot_h).min(1.0);
        let r_s = fresnel * d * g / (PI * n_dot_l * n_dot_v);
        let k = f.diffuse_share;
        ambient + Vec3::from(f.light_color) * (n_dot_l * (k * p.albedo + (1.0 - k) * r_s * p.specular))
    }

    pub fn gltf(f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let (l, v, ambient) = common(f, p);
        let h = (l + v).normalize();
        let (n_dot_l, n_dot_v) = (p.normal.dot(l), p.normal.dot(v));
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            return ambient;
        }
        let (n_dot_h, v_dot_h) = (p.normal.dot(h).max(0.0), v.dot(h).max(0.0));
        let alpha = f.roughness * f.roughness;
        let a2 = alpha * alpha;
        let denom = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
        let d = a2 / (PI * denom * denom);
        let vis = 0.5
            / (n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt()
                + n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt());
        let f0 = Vec3::splat(0.04).lerp(p.albedo, f.metallic);
        let fresnel = f0 + (Vec3::ONE - f0) * (1.0 - v_dot_h).powi(5);
        let diffuse = (Vec3::ONE - fresnel) * (1.0 - f.metallic) * p.albedo / PI;
        let specular = fresnel * (d * vis) * p.specular;
        ambient + Vec3::from(f.light_color) * (PI * n_dot_l * (diffuse + specular))
    }
}

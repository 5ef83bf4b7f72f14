//! The lighting models. Each is one WGSL file under `shaders/lighting/` that offers
//! `gpu_interface::LIGHTING_FUNCTIONS` (naga checks it): one light's share at a point. A CPU
//! port of the same formula (for the tests that hold the shader to it) and one line in
//! [`MODELS`] go with it; the composer puts the file chosen by `RenderSettings::lighting` into
//! the `<lighting>` slot. The ambient term and the sum over the lights (shading.wgsl,
//! [`cpu::shade`]) are the same for every model.

use glam::Vec3;

use crate::render::base::uniforms::FrameUniforms;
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
    /// The same formula on the CPU: the point's response to one light of unit irradiance.
    pub cpu: fn(&FrameUniforms, &ShadedPoint, &LightVectors) -> Vec3,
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
            source: include_str!(concat!("../../../shaders/lighting/", $file)),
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
    /// The roughness map's factor (1 where there is none).
    pub roughness: f32,
}

/// L, V, H and the cosines, as light_vectors.wgsl's `LightVectors` holds them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightVectors {
    pub l: Vec3,
    pub v: Vec3,
    pub h: Vec3,
    pub n_dot_l: f32,
    pub n_dot_v: f32,
}

/// The lighting models' formulas on the CPU, written as the WGSL files write them, and the sum
/// over the lights as shading.wgsl writes it.
pub mod cpu {
    use std::f32::consts::PI;

    use glam::Vec3;

    use super::{LightVectors, LightingInfo, ShadedPoint};
    use crate::render::base::uniforms::{FrameUniforms, LIGHT_POINT, LightUniform};
    use crate::settings::MIN_ROUGHNESS;

    /// light_vectors.wgsl's `LIGHT_NEAREST`.
    const LIGHT_NEAREST: f32 = 1e-2;

    /// The unit vector from `at` towards the light.
    pub fn light_towards(light: &LightUniform, at: Vec3) -> Vec3 {
        if light.kind == LIGHT_POINT {
            let d = Vec3::from(light.vector) - at;
            return d / d.length().max(LIGHT_NEAREST);
        }
        light.vector.into()
    }

    /// The light's irradiance at `at` on a surface facing it.
    pub fn light_irradiance(light: &LightUniform, at: Vec3) -> Vec3 {
        let falloff = if light.kind == LIGHT_POINT {
            let d = Vec3::from(light.vector).distance(at).max(LIGHT_NEAREST);
            1.0 / (d * d)
        } else {
            1.0
        };
        Vec3::from(light.color) * (light.intensity * falloff)
    }

    pub fn light_vectors(f: &FrameUniforms, p: &ShadedPoint, l: Vec3) -> LightVectors {
        let v = (Vec3::from(f.camera_pos) - p.world_pos).normalize();
        LightVectors { l, v, h: (l + v).normalize(), n_dot_l: p.normal.dot(l), n_dot_v: p.normal.dot(v) }
    }

    /// The share of the frame's light `i` at `p` under `model`.
    pub fn light_term(model: &LightingInfo, f: &FrameUniforms, p: &ShadedPoint, i: usize) -> Vec3 {
        let light = &f.lights[i];
        let lv = light_vectors(f, p, light_towards(light, p.world_pos));
        light_irradiance(light, p.world_pos) * (model.cpu)(f, p, &lv)
    }

    /// `p` shaded under every light of the frame: ambient × albedo plus each light's share.
    pub fn shade(model: &LightingInfo, f: &FrameUniforms, p: &ShadedPoint) -> Vec3 {
        let count = (f.light_count as usize).min(f.lights.len());
        (0..count).fold(f.ambient * p.albedo, |c, i| c + light_term(model, f, p, i))
    }

    pub fn lambert(_: &FrameUniforms, p: &ShadedPoint, lv: &LightVectors) -> Vec3 {
        lv.n_dot_l.max(0.0) * p.albedo
    }

    pub fn blinn_phong(f: &FrameUniforms, p: &ShadedPoint, lv: &LightVectors) -> Vec3 {
        let n_dot_l = lv.n_dot_l.max(0.0);
        let spec = if n_dot_l > 0.0 { p.normal.dot(lv.h).max(0.0).powf(f.specular_power) } else { 0.0 };
        n_dot_l * p.albedo + spec * p.specular
    }

    pub fn phong(f: &FrameUniforms, p: &ShadedPoint, lv: &LightVectors) -> Vec3 {
        let r = (-lv.l).reflect(p.normal);
        let n_dot_l = lv.n_dot_l.max(0.0);
        let spec = if n_dot_l > 0.0 { r.dot(lv.v).max(0.0).powf(f.specular_power) } else { 0.0 };
        n_dot_l * p.albedo + spec * p.specular
    }

    pub fn cook_torrance(f: &FrameUniforms, p: &ShadedPoint, lv: &LightVectors) -> Vec3 {
        let LightVectors { v, h, n_dot_l, n_dot_v, .. } = *lv;
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            return Vec3::ZERO;
        }
        let (n_dot_h, v_dot_h) = (p.normal.dot(h).max(1e-4), v.dot(h).max(1e-4));
        let m = (f.roughness * p.roughness).max(MIN_ROUGHNESS);
        let (m2, nh2) = (m * m, n_dot_h * n_dot_h);
        let d = ((nh2 - 1.0) / (m2 * nh2)).exp() / (PI * m2 * nh2 * nh2);
        let fresnel = f.fresnel_f0 + (1.0 - f.fresnel_f0) * (1.0 - v_dot_h).powi(5);
        let g = (2.0 * n_dot_h * n_dot_v / v_dot_h).min(2.0 * n_dot_h * n_dot_l / v_dot_h).min(1.0);
        let r_s = fresnel * d * g / (PI * n_dot_l * n_dot_v);
        let k = f.diffuse_share;
        n_dot_l * (k * p.albedo + (1.0 - k) * r_s * p.specular)
    }

    pub fn gltf(f: &FrameUniforms, p: &ShadedPoint, lv: &LightVectors) -> Vec3 {
        let LightVectors { v, h, n_dot_l, n_dot_v, .. } = *lv;
        if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
            return Vec3::ZERO;
        }
        let (n_dot_h, v_dot_h) = (p.normal.dot(h).max(0.0), v.dot(h).max(0.0));
        let roughness = (f.roughness * p.roughness).max(MIN_ROUGHNESS);
        let alpha = roughness * roughness;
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
        PI * n_dot_l * (diffuse + specular)
    }
}

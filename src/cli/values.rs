//! The option values the subcommands share: clap's enums for the library's, and the parsers
//! that check a value's range and say what it should be.

use anyhow::Result;

use crate::settings::{Light, SurfaceDetail, VtDebug};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum NormalConventionArg {
    Gl,
    Dx,
}

impl From<NormalConventionArg> for crate::scene::texture_set::NormalConvention {
    fn from(c: NormalConventionArg) -> Self {
        match c {
            NormalConventionArg::Gl => Self::OpenGl,
            NormalConventionArg::Dx => Self::DirectX,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ShadingArg {
    Forward,
    Visibility,
    Auto,
}

impl From<ShadingArg> for crate::settings::Shading {
    fn from(s: ShadingArg) -> Self {
        match s {
            ShadingArg::Forward => Self::Forward,
            ShadingArg::Visibility => Self::Visibility,
            ShadingArg::Auto => Self::Auto,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CullArg {
    Back,
    None,
}

/// `R,G,B`, each 0..=255.
pub(super) fn parse_rgb(s: &str) -> Result<[u8; 3], String> {
    let channel = |c: &str| c.parse::<u8>().map_err(|_| format!("'{c}' is not a colour channel 0..=255"));
    parse_three(s, "channels, not 3 (R,G,B)", channel)
}

/// A `--light` value: `sun:AZ,EL`, `dir:X,Y,Z` or `point:X,Y,Z`, then `@INTENSITY` and
/// `#RRGGBB`, each optional.
pub(super) fn parse_light(s: &str) -> Result<Light, String> {
    let (rest, color) = match s.split_once('#') {
        Some((rest, hex)) => (rest, parse_hex_color(hex)?),
        None => (s, glam::Vec3::ONE),
    };
    let (rest, intensity) = match rest.split_once('@') {
        Some((rest, i)) => (rest, parse_in(i, 0.0, 1.0e6)?),
        None => (rest, 1.0),
    };
    let (kind, values) = rest.split_once(':').ok_or_else(|| format!("'{s}' has no KIND: (sun:, dir: or point:)"))?;
    let light = match kind.trim() {
        "sun" => {
            let angles: Vec<f32> =
                values.split(',').map(|v| parse_in(v.trim(), -360.0, 360.0)).collect::<Result<_, _>>()?;
            let [az, el] = angles[..] else {
                return Err(format!("'{values}' has {} angles, not 2 (AZIMUTH,ELEVATION)", angles.len()));
            };
            Light::sun(az, el)
        }
        "dir" => {
            let d = glam::Vec3::from(parse_point(values)?);
            if d.length() < 1e-6 {
                return Err(format!("'{values}' is no direction"));
            }
            Light::sun(0.0, 90.0).towards(d)
        }
        "point" => Light::point(parse_point(values)?.into(), 1.0),
        other => return Err(format!("'{other}' is not a kind of light (sun, dir, point)")),
    };
    Ok(Light { color, intensity, ..light })
}

/// `RRGGBB`, sRGB, as linear light.
pub(super) fn parse_hex_color(hex: &str) -> Result<glam::Vec3, String> {
    let bad = || format!("'#{hex}' is not a colour #RRGGBB");
    if hex.len() != 6 || !hex.is_ascii() {
        return Err(bad());
    }
    let channel = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
    let linear = |i: usize| channel(i).map(|c| srgb_to_linear(c) as f32);
    Ok(glam::Vec3::new(linear(0)?, linear(2)?, linear(4)?))
}

/// `X,Y,Z`, each a finite number.
pub(super) fn parse_point(s: &str) -> Result<[f32; 3], String> {
    let coordinate = |c: &str| match c.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{c}' is not a finite number")),
    };
    parse_three(s, "coordinates, not 3 (X,Y,Z)", coordinate)
}

/// Three comma-separated values, each parsed by `item`; `what` names a wrong count.
pub(super) fn parse_three<T: std::fmt::Debug>(
    s: &str,
    what: &str,
    item: impl Fn(&str) -> Result<T, String>,
) -> Result<[T; 3], String> {
    let parts: Vec<T> = s.split(',').map(|c| item(c.trim())).collect::<Result<_, _>>()?;
    parts.try_into().map_err(|p: Vec<T>| format!("'{s}' has {} {what}", p.len()))
}

pub(super) fn parse_fov(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, 170.0)
}

/// An 8-bit sRGB channel in linear light, as the renderer clears with.
pub(super) fn srgb_to_linear(c: u8) -> f64 {
    let c = f64::from(c) / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum VtDebugArg {
    Off,
    /// A colour per mip level of the page each pixel reads (after fallback).
    Mip,
    /// A colour per page each pixel reads.
    Page,
}

impl From<VtDebugArg> for VtDebug {
    fn from(v: VtDebugArg) -> Self {
        match v {
            VtDebugArg::Off => VtDebug::Off,
            VtDebugArg::Mip => VtDebug::Mip,
            VtDebugArg::Page => VtDebug::Page,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// A finite number in `lo..=hi`, or the reason it is not.
pub(super) fn parse_in(s: &str, lo: f32, hi: f32) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && (lo..=hi).contains(&v) { Ok(v) } else { Err(format!("{v} is not in {lo}..={hi}")) }
}

pub(super) fn parse_specular_power(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, 4096.0)
}

pub(super) fn parse_roughness(s: &str) -> Result<f32, String> {
    parse_in(s, crate::settings::MIN_ROUGHNESS, 1.0)
}

pub(super) fn parse_unit(s: &str) -> Result<f32, String> {
    parse_in(s, 0.0, 1.0)
}

pub(super) fn parse_tess_level(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, crate::tess::MAX_LEVEL as f32)
}

/// `--tess`: `auto`, or a uniform level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TessArg {
    Auto,
    Level(f32),
}

pub(super) fn parse_tess(s: &str) -> Result<TessArg, String> {
    if s == "auto" {
        return Ok(TessArg::Auto);
    }
    parse_tess_level(s).map(TessArg::Level).map_err(|e| format!("{e} (or auto)"))
}

pub(super) fn parse_tess_pixels(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= 1000.0 { Ok(v) } else { Err(format!("{v} is not above 0 and at most 1000")) }
}

pub(super) fn parse_displace(s: &str) -> Result<f32, String> {
    parse_in(s, -10.0, 10.0)
}

pub(super) fn parse_backend(s: &str) -> Result<crate::gpu::Backend, String> {
    crate::gpu::Backend::parse(s)
        .ok_or_else(|| format!("'{s}' is not a backend ({})", crate::gpu::Backend::NAMES.join(", ")))
}

pub(super) fn parse_model(s: &str) -> Result<String, String> {
    if s.trim().is_empty() {
        Err("the model is empty: name a bundled model, an OBJ or a glTF file".into())
    } else {
        Ok(s.into())
    }
}

pub(super) fn parse_bump_scale(s: &str) -> Result<f32, String> {
    parse_in(s, 0.0, 100.0)
}

pub(super) fn parse_technique(s: &str) -> Result<SurfaceDetail, String> {
    crate::render::pipelines::techniques::by_name(s).ok_or_else(|| {
        let names: Vec<&str> =
            SurfaceDetail::ALL.iter().map(|&d| crate::render::pipelines::techniques::info(d).name).collect();
        format!("'{s}' is not a technique ({})", names.join(", "))
    })
}

pub(super) fn parse_lighting(s: &str) -> Result<crate::settings::LightingModel, String> {
    crate::render::pipelines::lighting::by_name(s).ok_or_else(|| {
        let names: Vec<&str> = crate::render::pipelines::lighting::MODELS.iter().map(|m| m.name).collect();
        format!("'{s}' is not a lighting model ({})", names.join(", "))
    })
}

pub(super) fn parse_lod_bias(s: &str) -> Result<f32, String> {
    parse_in(s, -crate::settings::MAX_LOD_BIAS, crate::settings::MAX_LOD_BIAS)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SpacingArg {
    Equal,
    FractionalOdd,
    FractionalEven,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum InnerArg {
    Area,
    Finest,
}

impl From<InnerArg> for crate::settings::InnerLevel {
    fn from(a: InnerArg) -> Self {
        match a {
            InnerArg::Area => Self::Area,
            InnerArg::Finest => Self::Finest,
        }
    }
}

impl From<SpacingArg> for crate::tess::general::Spacing {
    fn from(s: SpacingArg) -> Self {
        match s {
            SpacingArg::Equal => Self::Equal,
            SpacingArg::FractionalOdd => Self::FractionalOdd,
            SpacingArg::FractionalEven => Self::FractionalEven,
        }
    }
}

/// `LIGHTING:TECHNIQUE`, as --compare takes each side.
pub(super) fn parse_side(s: &str) -> Result<crate::render::record::compare::Side, String> {
    let (lighting, technique) =
        s.split_once(':').ok_or_else(|| format!("'{s}' is not LIGHTING:TECHNIQUE (for example blinn-phong:pom)"))?;
    Ok(crate::render::record::compare::Side {
        lighting: parse_lighting(lighting)?,
        detail: parse_technique(technique)?,
    })
}

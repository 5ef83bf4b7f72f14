//! The command line: `tessera view` (the default), `tessera render`, `bench`, `bake`,
//! `gen-assets`, `soak`.
//! Every failure is one `error:` line on stderr and exit code 2.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use crate::assets::models::BuiltinModel;
use crate::output::refuse_overwrite;
use crate::scene::camera::Camera;
use crate::scene::material::MapOverrides;
use crate::scene::{ModelChoice, SceneSpec};
use crate::settings::{Light, LightSet, Reflectance, RenderSettings, SurfaceDetail, VtDebug};

/// Exit code for every error: bad input, a missing GPU, a failed render.
pub const EXIT_ERROR: i32 = 2;

#[derive(Parser, Debug)]
#[command(name = "tessera", version, args_conflicts_with_subcommands = true, about = "Blinn-Phong, normal mapping and displacement on wgpu: a viewer, a headless renderer and a benchmark", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of `view`, which runs when no subcommand is given.
    #[command(flatten)]
    pub view: ViewArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the viewer window (the default).
    View(ViewArgs),
    /// Render one frame headless to a PNG, from the fixed default camera.
    Render(RenderArgs),
    /// Reproduce the thesis' Table 7.1 headless: fps of normal mapping and displacement at
    /// levels 1, 32 and 64 on the three test models, beside the thesis' own figures.
    Bench(BenchArgs),
    /// Write the bundled models and materials again from their procedural generators.
    GenAssets(GenAssetsArgs),
    /// Write a large test image (an RGB PNG, row by row) for `bake`: gradients, a grid every
    /// 128 and 1024 texels, fine noise.
    GenImage(GenImageArgs),
    /// Cut an image, a material or the procedural rock into a `.tvt` page file (every mip, in
    /// bordered 128² pages); `--material NAME.tvt` then loads it.
    Bake(BakeArgs),
    /// Run the renderer offscreen along a seeded random path and report what it survived.
    ///
    /// Every frame moves the camera; every few frames the technique, the tessellation level
    /// and the target size change; every so often another model or material is loaded; each
    /// scene reads its material through a 16-slot virtual texture, which the view overfills;
    /// halfway, a broken edit lands in a temporary copy of the shaders, and its
    /// reload must be refused while frames go on with the old shaders. The report gives wgpu
    /// validation errors, memory (resident, the C heap, and what tessera holds: its Rust heap
    /// and device memory) at frame 100, every 50 frames after it and at the end, the device's
    /// live objects, GPU texture and buffer bytes, frames per second and page faults.
    ///
    /// Exits 2 on any wgpu validation error, a blank frame, a broken shader edit that the
    /// reload took, or, in runs of 200 frames or more, what tessera holds or the device's live
    /// objects growing more than 5 % from the first third of the readings (from frame 100) to
    /// the last, lowest reading against lowest reading (shorter runs report the growth without
    /// judging it). Runs under 24 frames skip the shader edit.
    Soak(SoakArgs),
    /// Print one patch's tessellation as OpenGL makes it (point and triangle counts), and
    /// draw it as SVG, as the GL specification's figures do.
    Pattern(PatternArgs),
    /// One PNG of every lighting model × surface-detail technique for one model and material:
    /// a row per lighting model, a column per technique, each cell labelled with its names and
    /// the GPU time of its frame.
    Gallery(GalleryArgs),
}

/// The gallery's field of view.
const GALLERY_FOV_DEG: f32 = 38.0;

#[derive(Args, Debug, Clone)]
pub struct GalleryArgs {
    /// A bundled model (terrain, cube, cylinder, sphere), an OBJ file or a glTF file.
    #[arg(long, default_value = "cube", value_parser = parse_model, value_name = "NAME|PATH")]
    pub model: String,
    /// A bundled material, a folder of maps or a page file, as `--material` takes them
    /// elsewhere (generated materials need `--vt on`).
    #[arg(long, default_value = "bricks", value_name = "NAME|DIR|FILE.tvt")]
    pub material: String,
    /// Each cell's width in pixels.
    #[arg(long, default_value_t = 192, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub cell_width: u32,
    /// Each cell's height in pixels.
    #[arg(long, default_value_t = 144, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub cell_height: u32,
    /// Read the material through the virtual texture, or straight from textures.
    #[arg(long, value_enum, default_value_t = OnOff::Off)]
    pub vt: OnOff,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
}

impl GalleryArgs {
    pub fn options(&self) -> crate::gallery::GalleryOptions {
        let model = ModelChoice::parse(&self.model);
        let settings = RenderSettings {
            tess_mode: crate::settings::TessMode::Adaptive,
            displace_ratio: model.own_displace_ratio().unwrap_or(crate::settings::DEFAULT_DISPLACE_RATIO),
            ..Default::default()
        };
        let setup = crate::render::load::SceneSetup {
            spec: SceneSpec { model: model.clone(), material: Some(self.material.clone()), ..Default::default() },
            settings,
            vt: (self.vt == OnOff::On).then(crate::render::vt_gpu::VtConfig::default),
            width: self.cell_width,
            height: self.cell_height,
            renderer: crate::render::RendererConfig::new(crate::render::HEADLESS_FORMAT),
            compare: None,
        };
        // Narrower than the viewer's 50°, so that the model fills its small cell.
        let mut camera = model.default_camera();
        camera.set_fov_deg(GALLERY_FOV_DEG);
        crate::gallery::GalleryOptions { setup, camera, out: self.out.clone(), force: self.force }
    }
}

#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Model: terrain (a 64×64 grid, the default scene), cube, cylinder, sphere (the thesis'
    /// test models), all bundled, or a path to an OBJ file or a glTF 2.0 file (.gltf with its
    /// buffers and images beside it, or .glb), drawn in its own materials unless --material
    /// names one.
    #[arg(long, default_value = "terrain", value_name = "terrain|cube|cylinder|sphere|PATH", value_parser = parse_model)]
    pub model: String,
    /// Material: a bundled name (bricks, cobblestone), `procedural[:SIZE]` (the paged rock,
    /// 131072² unless SIZE), `terrain[:SIZE]` (the paged terrain, likewise), a folder holding
    /// color, normal, specular and height images, or a `.tvt` page file from `tessera bake`.
    /// Without it (and with `--vt on`), the bundled terrain wears the procedural terrain and
    /// the sphere the procedural rock; other models use their MTL maps where they exist, and
    /// bricks elsewhere.
    #[arg(long, value_name = "NAME|DIR|FILE.tvt")]
    pub material: Option<String>,
    /// Colour (albedo, sRGB) map, replacing the material's.
    #[arg(long, alias = "color", value_name = "FILE")]
    pub color_map: Option<PathBuf>,
    /// Tangent-space normal map (OpenGL convention, green up), replacing the material's.
    #[arg(long, alias = "normal", value_name = "FILE")]
    pub normal_map: Option<PathBuf>,
    /// Specular intensity map, replacing the material's.
    #[arg(long, alias = "specular", value_name = "FILE")]
    pub specular_map: Option<PathBuf>,
    /// Height map (8 or 16 bit), replacing the material's. (`--height` is the image height.)
    #[arg(long, value_name = "FILE")]
    pub height_map: Option<PathBuf>,
    /// The normal map's convention, whatever its file name says: gl (green up, OpenGL,
    /// Blender) or dx (green down, DirectX, Unreal; converted on load). By default a name such
    /// as `NormalDX` or `nor_dx` says dx, and anything else gl.
    #[arg(long, value_enum, value_name = "gl|dx")]
    pub normal_convention: Option<NormalConventionArg>,
    /// Surface-detail technique (each is a module under src/render/techniques/): flat (also:
    /// blinn-phong), normal-map, displacement, bump, parallax, steep-parallax, pom or
    /// pom-shadow; by default displacement on the terrain and normal-map elsewhere. The
    /// lighting model is --lighting's.
    #[arg(long, value_parser = parse_technique, value_name = "NAME")]
    pub technique: Option<SurfaceDetail>,
    /// Lighting model (each is a WGSL file under shaders/lighting/): blinn-phong, lambert,
    /// phong, cook-torrance or gltf.
    #[arg(long, default_value = "blinn-phong", value_parser = parse_lighting, value_name = "NAME")]
    pub lighting: crate::settings::LightingModel,
    /// A light; give it up to 4 times (the first replaces the default, sun:35,40).
    /// `sun:AZIMUTH,ELEVATION` (degrees) or `dir:X,Y,Z` (towards the light) for a directional
    /// light, `point:X,Y,Z` for a point light at that position (the model fills the box
    /// -1..1); then optionally `@INTENSITY` (default 1; a point light's is its irradiance at
    /// one unit away, falling with the squared distance) and `#RRGGBB` (sRGB, default white).
    /// Example: --light sun:35,40 --light point:1.5,1,1.5@4#ffb060
    #[arg(long = "light", value_parser = parse_light, value_name = "KIND:VALUES[@I][#RGB]")]
    pub lights: Vec<Light>,
    /// Ambient intensity: the ambient term is this times the albedo, 0..=1.
    #[arg(long, default_value_t = LightSet::default().ambient, value_parser = parse_unit)]
    pub ambient: f32,
    /// Compare mode: the frame split by a divider, the left side drawn with one choice, the
    /// right with another, each `LIGHTING:TECHNIQUE` (for example blinn-phong:normal-map
    /// gltf:pom), one camera; they replace --lighting and --technique.
    #[arg(long, num_args = 2, value_names = ["LEFT", "RIGHT"], value_parser = parse_side)]
    pub compare: Option<Vec<crate::render::compare::Side>>,
    /// With --compare: where the divider stands, as a fraction of the width, 0..=1.
    #[arg(long, default_value_t = 0.5, value_parser = parse_unit, requires = "compare")]
    pub divider: f32,
    /// Width in pixels of the window or image.
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Height in pixels of the window or image.
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Start with the colour texture off (white albedo).
    #[arg(long)]
    pub no_color_texture: bool,
    /// Show the shading normal as colour.
    #[arg(long)]
    pub show_normals: bool,
    /// Draw the wireframe.
    #[arg(long)]
    pub wireframe: bool,
    /// MSAA samples wanted (the largest supported count up to this is used).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub msaa: u32,
    /// Specular power (Blinn-Phong's and Phong's exponent).
    #[arg(long, default_value_t = 32.0, value_parser = parse_specular_power)]
    pub specular_power: f32,
    /// Roughness of cook-torrance (Beckmann m) and gltf, 0.02..=1.
    #[arg(long, default_value_t = Reflectance::default().roughness, value_parser = parse_roughness)]
    pub roughness: f32,
    /// Schlick's reflectance at normal incidence of cook-torrance, 0..=1.
    #[arg(long = "f0", default_value_t = Reflectance::default().fresnel_f0, value_parser = parse_unit, value_name = "F0")]
    pub fresnel_f0: f32,
    /// Diffuse share K of cook-torrance, 0..=1.
    #[arg(long, default_value_t = Reflectance::default().diffuse_share, value_parser = parse_unit, value_name = "K")]
    pub diffuse_share: f32,
    /// Metallic of gltf, 0..=1.
    #[arg(long, default_value_t = Reflectance::default().metallic, value_parser = parse_unit)]
    pub metallic: f32,
    /// Tessellation of `--technique displacement`: `auto` (each edge's level from its length
    /// on screen) or one level for every patch, 1..=64 (a fractional level rounds up, as
    /// OpenGL's equal_spacing does).
    #[arg(long = "tess", default_value = "auto", value_parser = parse_tess, value_name = "auto|LEVEL")]
    pub tess: TessArg,
    /// Adaptive mode's target pixels per segment (an edge's level is its length in pixels over
    /// this), above 0.
    #[arg(long, default_value_t = crate::settings::DEFAULT_TESS_PIXELS, value_parser = parse_tess_pixels, value_name = "P")]
    pub tess_pixels: f32,
    /// Adaptive mode's highest level, 1..=64.
    #[arg(long, default_value_t = crate::tess::MAX_LEVEL, value_parser = clap::value_parser!(u32).range(1..=64), value_name = "LEVEL")]
    pub tess_max: u32,
    /// Adaptive mode's triangle budget: above it every level is lowered (and the panel and the
    /// log say so). It sizes the emitted lists and the displaced points: about 88 bytes a
    /// triangle.
    #[arg(long, default_value_t = crate::settings::DEFAULT_TESS_BUDGET, value_parser = clap::value_parser!(u32).range(1..=(1 << 24)), value_name = "N")]
    pub tess_budget: u32,
    /// Show displacement's tessellation levels instead of shading: each patch's interior in
    /// its inner level's colour, each edge in its own (the panel has the legend).
    #[arg(long)]
    pub show_tess_levels: bool,
    /// Adaptive mode's spacing (OpenGL's): fractional spacings let levels change without
    /// popping.
    #[arg(long, value_enum, default_value_t = SpacingArg::FractionalOdd)]
    pub tess_spacing: SpacingArg,
    /// Adaptive mode's flatness rule: level 1 for edges and patches whose heights, times the
    /// displace ratio, span under a quarter of a pixel on screen (from the height map's
    /// min/max pyramid).
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub tess_flatness: OnOff,
    /// How displacement's pixels are shaded: forward (each triangle's fragments), visibility
    /// (the draw writes which patch each sample sees, then one pass shades each pixel once per
    /// patch; needs MSAA and no wireframe, else forward, said once), or auto (the visibility
    /// buffer where triangles average 2 pixels or less).
    #[arg(long, value_enum, default_value_t = ShadingArg::Auto)]
    pub shading: ShadingArg,
    /// Displace ratio: world units per unit of height (negative pushes inwards); by default
    /// 0.06, and 0.12 for the terrain, whose material is made for it.
    #[arg(long = "displace", value_parser = parse_displace, value_name = "RATIO", allow_negative_numbers = true)]
    pub displace_ratio: Option<f32>,
    /// Bump-mapping strength of the displacement technique, relative to the displaced
    /// surface's own slope (1 matches the geometry).
    #[arg(long, default_value_t = 1.0, value_parser = parse_bump_scale, allow_negative_numbers = true)]
    pub bump_scale: f32,
    /// Mip levels added to every texture lookup, -4..=4 (negative: sharper, more aliased).
    #[arg(long, default_value_t = 0.0, value_parser = parse_lod_bias, value_name = "LEVELS", allow_negative_numbers = true)]
    pub lod_bias: f32,
    /// Sample every material through the virtual texture (a paged cache and a page table), or
    /// straight from textures.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub vt: OnOff,
    /// A virtual texture debug view instead of the colour map: each pixel coloured by the mip
    /// level or the page it reads (unlit).
    #[arg(long, value_enum, default_value_t = VtDebugArg::Off)]
    pub vt_debug: VtDebugArg,
    /// The virtual texture's feedback pass renders this many times smaller on each side.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub vt_feedback: u32,
    /// Virtual texture cache slots (128² pages with borders; 900 is about 4096² texels a map),
    /// shared out among the scene's materials (at least 16 each).
    #[arg(long, default_value_t = 900, value_parser = clap::value_parser!(u32).range(2..=65536))]
    pub vt_slots: u32,
    /// Read shaders from this folder instead of the built-in copies, and reload them when they
    /// change (the viewer checks twice a second).
    #[arg(long, value_name = "DIR")]
    pub shader_dir: Option<PathBuf>,
    /// Background colour, 8-bit sRGB (for example 255,0,255: magenta, to look for cracks).
    #[arg(long, value_parser = parse_rgb, value_name = "R,G,B")]
    pub background: Option<[u8; 3]>,
    /// Cull back faces, or draw them (to see through cracks to the far side).
    #[arg(long, value_enum, default_value_t = CullArg::Back)]
    pub cull: CullArg,
}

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
fn parse_rgb(s: &str) -> Result<[u8; 3], String> {
    let channel = |c: &str| c.parse::<u8>().map_err(|_| format!("'{c}' is not a colour channel 0..=255"));
    parse_three(s, "channels, not 3 (R,G,B)", channel)
}

/// A `--light` value: `sun:AZ,EL`, `dir:X,Y,Z` or `point:X,Y,Z`, then `@INTENSITY` and
/// `#RRGGBB`, each optional.
fn parse_light(s: &str) -> Result<Light, String> {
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
fn parse_hex_color(hex: &str) -> Result<glam::Vec3, String> {
    let bad = || format!("'#{hex}' is not a colour #RRGGBB");
    if hex.len() != 6 || !hex.is_ascii() {
        return Err(bad());
    }
    let channel = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
    let linear = |i: usize| channel(i).map(|c| srgb_to_linear(c) as f32);
    Ok(glam::Vec3::new(linear(0)?, linear(2)?, linear(4)?))
}

/// `X,Y,Z`, each a finite number.
fn parse_point(s: &str) -> Result<[f32; 3], String> {
    let coordinate = |c: &str| match c.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{c}' is not a finite number")),
    };
    parse_three(s, "coordinates, not 3 (X,Y,Z)", coordinate)
}

/// Three comma-separated values, each parsed by `item`; `what` names a wrong count.
fn parse_three<T: std::fmt::Debug>(
    s: &str,
    what: &str,
    item: impl Fn(&str) -> Result<T, String>,
) -> Result<[T; 3], String> {
    let parts: Vec<T> = s.split(',').map(|c| item(c.trim())).collect::<Result<_, _>>()?;
    parts.try_into().map_err(|p: Vec<T>| format!("'{s}' has {} {what}", p.len()))
}

fn parse_fov(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, 170.0)
}

/// An 8-bit sRGB channel in linear light, as the renderer clears with.
fn srgb_to_linear(c: u8) -> f64 {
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
fn parse_in(s: &str, lo: f32, hi: f32) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && (lo..=hi).contains(&v) { Ok(v) } else { Err(format!("{v} is not in {lo}..={hi}")) }
}

fn parse_specular_power(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, 4096.0)
}

fn parse_roughness(s: &str) -> Result<f32, String> {
    parse_in(s, crate::settings::MIN_ROUGHNESS, 1.0)
}

fn parse_unit(s: &str) -> Result<f32, String> {
    parse_in(s, 0.0, 1.0)
}

fn parse_tess_level(s: &str) -> Result<f32, String> {
    parse_in(s, 1.0, crate::tess::MAX_LEVEL as f32)
}

/// `--tess`: `auto`, or a uniform level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TessArg {
    Auto,
    Level(f32),
}

fn parse_tess(s: &str) -> Result<TessArg, String> {
    if s == "auto" {
        return Ok(TessArg::Auto);
    }
    parse_tess_level(s).map(TessArg::Level).map_err(|e| format!("{e} (or auto)"))
}

fn parse_tess_pixels(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= 1000.0 { Ok(v) } else { Err(format!("{v} is not above 0 and at most 1000")) }
}

fn parse_displace(s: &str) -> Result<f32, String> {
    parse_in(s, -10.0, 10.0)
}

fn parse_model(s: &str) -> Result<String, String> {
    if s.trim().is_empty() {
        Err("the model is empty: name a bundled model, an OBJ or a glTF file".into())
    } else {
        Ok(s.into())
    }
}

fn parse_bump_scale(s: &str) -> Result<f32, String> {
    parse_in(s, 0.0, 100.0)
}

fn parse_technique(s: &str) -> Result<SurfaceDetail, String> {
    crate::render::techniques::by_name(s).ok_or_else(|| {
        let names: Vec<&str> = SurfaceDetail::ALL.iter().map(|&d| crate::render::techniques::info(d).name).collect();
        format!("'{s}' is not a technique ({})", names.join(", "))
    })
}

fn parse_lighting(s: &str) -> Result<crate::settings::LightingModel, String> {
    crate::render::lighting::by_name(s).ok_or_else(|| {
        let names: Vec<&str> = crate::render::lighting::MODELS.iter().map(|m| m.name).collect();
        format!("'{s}' is not a lighting model ({})", names.join(", "))
    })
}

fn parse_lod_bias(s: &str) -> Result<f32, String> {
    parse_in(s, -crate::settings::MAX_LOD_BIAS, crate::settings::MAX_LOD_BIAS)
}

/// The surface-detail technique a model is shown with unless the user picks one: the terrain
/// is displaced (what it is for), the rest normal-mapped.
fn default_detail(model: &ModelChoice) -> SurfaceDetail {
    match model {
        ModelChoice::Builtin(BuiltinModel::Terrain) => SurfaceDetail::Displacement,
        _ => SurfaceDetail::NormalMap,
    }
}

impl SceneArgs {
    pub fn scene_spec(&self) -> SceneSpec {
        let overrides = MapOverrides {
            color: self.color_map.clone(),
            normal: self.normal_map.clone(),
            specular: self.specular_map.clone(),
            height: self.height_map.clone(),
            normal_convention: self.normal_convention.map(Into::into),
        };
        let model = ModelChoice::parse(&self.model);
        // The bundled terrain and sphere show what virtual texturing is for: they wear the
        // generated terrain and rock, textures far larger than memory. `--material bricks`
        // gives the thesis' look; without virtual textures those cannot be had, so bricks it is.
        let own = model.default_virtual_material().filter(|_| overrides == MapOverrides::default());
        let material = match &self.material {
            None if self.vt == OnOff::On => own.map(str::to_string),
            m => m.clone(),
        };
        SceneSpec { model, material, overrides }
    }

    /// The lights `--light` and `--ambient` ask for; more than `MAX_LIGHTS` is an error
    /// (`main` checks before anything runs).
    pub fn light_set(&self) -> Result<LightSet, String> {
        let default = [Light::default()];
        let lights = if self.lights.is_empty() { &default[..] } else { &self.lights[..] };
        LightSet::new(self.ambient, lights).map_err(|e| format!("--light given {e}"))
    }

    pub fn settings(&self) -> RenderSettings {
        let left = self.compare.as_ref().map(|sides| sides[0]);
        RenderSettings {
            detail: left
                .map(|s| s.detail)
                .or(self.technique)
                .unwrap_or_else(|| default_detail(&ModelChoice::parse(&self.model))),
            lighting: left.map_or(self.lighting, |s| s.lighting),
            lights: self.light_set().unwrap_or_default(),
            color_texture: !self.no_color_texture,
            show_normals: self.show_normals,
            wireframe: self.wireframe,
            specular_power: self.specular_power,
            reflectance: Reflectance {
                roughness: self.roughness,
                fresnel_f0: self.fresnel_f0,
                diffuse_share: self.diffuse_share,
                metallic: self.metallic,
            },
            tess_level: match self.tess {
                TessArg::Level(l) => crate::tess::effective_level(l),
                TessArg::Auto => crate::settings::DEFAULT_TESS_LEVEL,
            },
            show_tess_levels: self.show_tess_levels,
            tess_mode: match self.tess {
                TessArg::Level(_) => crate::settings::TessMode::Uniform,
                TessArg::Auto => crate::settings::TessMode::Adaptive,
            },
            adaptive: crate::settings::AdaptiveTess {
                pixels: self.tess_pixels,
                max_level: self.tess_max,
                budget: self.tess_budget,
                spacing: self.tess_spacing.into(),
                flatness: self.tess_flatness == OnOff::On,
                ..Default::default()
            },
            displace_ratio: self
                .displace_ratio
                .or_else(|| ModelChoice::parse(&self.model).own_displace_ratio())
                .unwrap_or(crate::settings::DEFAULT_DISPLACE_RATIO),
            bump_scale: self.bump_scale,
            vt_debug: self.vt_debug.into(),
            lod_bias: self.lod_bias,
            shading: self.shading.into(),
            cull_back_faces: self.cull == CullArg::Back,
            clear_color: match self.background {
                Some(rgb) => {
                    let [r, g, b] = rgb.map(srgb_to_linear);
                    [r, g, b, 1.0]
                }
                None => RenderSettings::default().clear_color,
            },
            ..Default::default()
        }
    }

    /// The virtual texture settings, or `None` with `--vt off`.
    pub fn vt_config(&self) -> Option<crate::render::vt_gpu::VtConfig> {
        (self.vt == OnOff::On).then(|| crate::render::vt_gpu::VtConfig { slots: self.vt_slots, ..Default::default() })
    }

    /// The renderer settings these options ask for, for frames of `format`.
    pub fn renderer_config(&self, format: wgpu::TextureFormat) -> crate::render::RendererConfig {
        let mut config = crate::render::RendererConfig::new(format);
        config.msaa = self.msaa;
        config.shaders = self.shader_source();
        config.feedback_scale = self.vt_feedback;
        config
    }

    pub fn shader_source(&self) -> crate::render::ShaderSource {
        self.shader_dir.clone().map(crate::render::ShaderSource::from_dir).unwrap_or_default()
    }

    /// The scene, settings and sizes these options ask for.
    pub fn setup(&self) -> crate::render::load::SceneSetup {
        crate::render::load::SceneSetup {
            spec: self.scene_spec(),
            settings: self.settings(),
            vt: self.vt_config(),
            width: self.width,
            height: self.height,
            renderer: self.renderer_config(crate::render::HEADLESS_FORMAT),
            compare: self
                .compare
                .as_ref()
                .map(|sides| crate::render::compare::SplitChoice { right: sides[1], divider: self.divider }),
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Run this many frames, then exit (for scripted runs; see --screenshot).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// With --frames: save the last frame (panel included) to this PNG.
    #[arg(long, value_name = "FILE.png", requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Overwrite an existing --screenshot file.
    #[arg(long)]
    pub force: bool,
    /// Start with the panel hidden (F1 toggles it).
    #[arg(long)]
    pub no_panel: bool,
}

impl ViewArgs {
    pub fn options(&self) -> crate::app::ViewerOptions {
        crate::app::ViewerOptions {
            setup: self.scene.setup(),
            frames: self.frames,
            screenshot: self.screenshot.clone(),
            force: self.force,
            no_panel: self.no_panel,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Also write what the frame did as JSON (triangles, technique, adapter, size, timings).
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Camera position (default 1.9,1.6,3.6: the model from the front, right and above; for
    /// the terrain 0,0.42,1.3, above its near edge).
    // A value may start with a minus sign that no number stands alone after (`-1.5,-0.8,1.2`).
    #[arg(long, value_parser = parse_point, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub camera: Option<[f32; 3]>,
    /// The point the camera looks at (default the origin, the model's centre; for the terrain
    /// 0,0,-0.35, across it).
    #[arg(long, value_parser = parse_point, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_at: Option<[f32; 3]>,
    /// Vertical field of view in degrees, 1..=170 (default 50).
    #[arg(long, value_parser = parse_fov, value_name = "DEG")]
    pub fov: Option<f32>,
}

/// `LIGHTING:TECHNIQUE`, as --compare takes each side.
fn parse_side(s: &str) -> Result<crate::render::compare::Side, String> {
    let (lighting, technique) =
        s.split_once(':').ok_or_else(|| format!("'{s}' is not LIGHTING:TECHNIQUE (for example blinn-phong:pom)"))?;
    Ok(crate::render::compare::Side { lighting: parse_lighting(lighting)?, detail: parse_technique(technique)? })
}

impl RenderArgs {
    pub fn options(&self) -> Result<crate::headless::RenderOptions> {
        Ok(crate::headless::RenderOptions {
            setup: self.scene.setup(),
            out: self.out.clone(),
            stats: self.stats.clone(),
            force: self.force,
            camera: self.camera()?,
        })
    }

    /// The model's default camera, moved by whichever of `--camera`, `--look-at` and `--fov`
    /// are given.
    fn camera(&self) -> Result<Camera> {
        let model = ModelChoice::parse(&self.scene.model);
        let (default_position, default_target) = model.default_view();
        let default = model.default_camera();
        let position = self.camera.map_or(default_position, glam::Vec3::from);
        let target = self.look_at.map_or(default_target, glam::Vec3::from);
        if (target - position).length() < 1e-6 {
            bail!("--camera and --look-at: the camera cannot look at its own position ({position})");
        }
        let fov = self.fov.map_or(default.fov_y, f32::to_radians);
        Ok(Camera::looking_at(position, target, fov))
    }
}

#[derive(Args, Debug, Clone)]
pub struct SoakArgs {
    /// Frames to render.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: u64,
    /// Seed of the path: equal seeds follow equal paths.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Shortest side of the offscreen target, which is resized every few frames.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub min_size: u32,
    /// Longest side of the offscreen target.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub max_size: u32,
    /// Virtual texture cache slots of each scene.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(2..=65536))]
    pub vt_slots: u32,
    /// MSAA samples wanted.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub msaa: u32,
    /// The most triangles a displaced frame may generate: the tessellation level is lowered
    /// on the meshes that would exceed it (the sphere stops at level 8 by default).
    #[arg(long, default_value_t = 500_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_triangles: u64,
    /// Shaders to start from instead of the built-in ones. They are copied into a temporary
    /// folder, where the broken edit is made; this folder is never written.
    #[arg(long, value_name = "DIR")]
    pub shader_dir: Option<PathBuf>,
    /// Also write the report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json file.
    #[arg(long)]
    pub force: bool,
    /// Leak memory or device objects every frame: the memory check's negative control.
    #[arg(long, value_enum, hide = true)]
    pub leak: Option<LeakArg>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LeakArg {
    Bytes,
    Objects,
}

#[derive(Args, Debug)]
pub struct PatternArgs {
    /// The inner level, 1..=64.
    #[arg(long, value_parser = parse_tess_level, value_name = "LEVEL")]
    pub inner: f32,
    /// The three outer levels, 1..=64 each; outer level i is the edge opposite corner i.
    #[arg(long, value_parser = parse_outer_levels, value_name = "A,B,C")]
    pub outer: OuterLevels,
    #[arg(long, value_enum, default_value_t = SpacingArg::Equal)]
    pub spacing: SpacingArg,
    /// Also draw the patch as SVG into this file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Overwrite an existing --svg file.
    #[arg(long)]
    pub force: bool,
}

/// `--outer A,B,C`.
#[derive(Clone, Copy, Debug)]
pub struct OuterLevels([f32; 3]);

fn parse_outer_levels(s: &str) -> Result<OuterLevels, String> {
    parse_three(s, "levels, not 3", parse_tess_level).map(OuterLevels)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SpacingArg {
    Equal,
    FractionalOdd,
    FractionalEven,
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

impl PatternArgs {
    pub fn run(&self) -> Result<()> {
        use crate::tess::general::{TessLevels, tessellate};
        if let Some(path) = &self.svg {
            crate::output::check_output_path(path)?;
            refuse_overwrite(path, self.force)?;
        }
        let spacing = self.spacing.into();
        let [a, b, c] = self.outer.0;
        let pattern = tessellate(TessLevels { outer: self.outer.0, inner: self.inner }, spacing);
        let title = format!("{}, outer {a}, {b}, {c}, inner {}", spacing.glsl(), self.inner);
        println!("{title}: {} points, {} triangles", pattern.points.len(), pattern.triangles.len());
        if let Some(path) = &self.svg {
            std::fs::write(path, crate::tess::figure::svg(&pattern, &title))
                .with_context(|| format!("{}: cannot write", path.display()))?;
            println!("wrote {}", path.display());
        }
        Ok(())
    }
}

impl SoakArgs {
    /// Runs the soak, prints its report (and writes it with --json), and fails if it failed.
    pub fn run(&self) -> Result<()> {
        if let Some(path) = &self.json {
            refuse_overwrite(path, self.force)?;
        }
        let config = crate::soak::SoakConfig {
            frames: self.frames,
            seed: self.seed,
            min_size: self.min_size,
            max_size: self.max_size,
            vt_slots: self.vt_slots,
            msaa: self.msaa,
            max_triangles: self.max_triangles,
            shader_dir: self.shader_dir.clone(),
            leak: self.leak.map(|l| match l {
                LeakArg::Bytes => crate::soak::Leak::Bytes,
                LeakArg::Objects => crate::soak::Leak::Objects,
            }),
        };
        let report = crate::soak::run(&config)?;
        print!("{}", report.summary());
        if let Some(path) = &self.json {
            let json = serde_json::to_string_pretty(&report)?;
            std::fs::write(path, json + "\n").map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
        }
        let failures = report.failures();
        if !failures.is_empty() {
            bail!("soak failed: {}", failures.join("; "));
        }
        Ok(())
    }
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Frames per run (the thesis: 10240).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    /// Runs per case, averaged (the thesis: 10).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: Option<u32>,
    /// A fast pass: 1 frame, 1 run, 320×180.
    #[arg(long)]
    pub quick: bool,
    /// Frame width (default 640, or 320 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub width: Option<u32>,
    /// Frame height (default 360, or 180 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub height: Option<u32>,
    /// MSAA samples wanted.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub msaa: u32,
    /// Most anisotropic filtering taps (1: trilinear only), for both direct and virtual
    /// textures.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u16).range(1..=16))]
    pub anisotropy: u16,
    /// Write the results as JSON here.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json or --plot file.
    #[arg(long)]
    pub force: bool,
    /// Table 7.1 through the virtual texture (`on`, the default) or plain textures (`off`);
    /// `--vt` alone (or `compare`) instead runs virtual against direct textures on the same
    /// scenes, and a fly-through over the procedural rock (fault latency, uploads, hit rate).
    #[arg(long, value_enum, num_args = 0..=1, default_value_t = BenchVtArg::On, default_missing_value = "compare")]
    pub vt: BenchVtArg,
    /// Only these models' rows of Table 7.1 (comma-separated; default: all three).
    #[arg(long, value_delimiter = ',', value_parser = parse_builtin_model)]
    pub models: Vec<BuiltinModel>,
    /// Instead of Table 7.1: adaptive tessellation at several target pixels per segment
    /// against uniform levels 16 and 64 and normal mapping (triangles, time, GPU time per
    /// pass, and FLIP against uniform 64 at twice the size), on the sphere and the cylinder
    /// unless --models says otherwise.
    #[arg(long, conflicts_with = "vt")]
    pub adaptive: bool,
    /// Instead of Table 7.1: every surface-detail technique with Blinn-Phong lighting (ms per
    /// frame, fps relative to normal mapping, and FLIP against displacement at uniform level
    /// 64 at twice the size), on the sphere and the cylinder unless --models says otherwise.
    #[arg(long, conflicts_with_all = ["vt", "adaptive"])]
    pub techniques: bool,
    /// With --techniques: also draw quality against cost as a scatter plot (PNG), one labelled
    /// point per technique and model.
    #[arg(long, value_name = "FILE.png", requires = "techniques")]
    pub plot: Option<PathBuf>,
    /// Instead of one table: every mode in turn (Table 7.1 with its adaptive row, --adaptive,
    /// --vt, --techniques), each as it runs alone, written into this folder as Markdown and
    /// JSON with the adapter's name, features and limits (report.md, report.json, and a pair
    /// per mode). An existing folder needs --force.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["adaptive", "techniques", "json", "plot"])]
    pub report: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchVtArg {
    On,
    Off,
    Compare,
}

fn parse_builtin_model(s: &str) -> Result<BuiltinModel, String> {
    BuiltinModel::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = BuiltinModel::ALL.iter().map(|m| m.name()).collect();
        format!("'{s}' is not a bundled model ({})", names.join(", "))
    })
}

impl BenchArgs {
    fn options(&self) -> crate::bench::BenchOptions {
        use crate::bench::BenchVt;
        crate::bench::BenchOptions {
            frames: self.frames,
            runs: self.runs,
            quick: self.quick,
            width: self.width,
            height: self.height,
            msaa: self.msaa,
            anisotropy: self.anisotropy,
            json: self.json.clone(),
            force: self.force,
            vt: match self.vt {
                BenchVtArg::On => BenchVt::On,
                BenchVtArg::Off => BenchVt::Off,
                BenchVtArg::Compare => BenchVt::Compare,
            },
            models: self.models.clone(),
            adaptive: self.adaptive,
            techniques: self.techniques,
            report: self.report.clone(),
            plot: self.plot.clone(),
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct BakeArgs {
    /// An image (it becomes the colour map; PNG and TIFF stream in strips), a material folder
    /// or bundled material name, `procedural:SIZE` for the procedural rock at SIZE² texels, or
    /// with --tiles a folder of tiles.
    #[arg(value_name = "IMAGE|DIR|NAME|procedural:SIZE")]
    pub input: String,
    /// INPUT is a folder of tiles in a grid, named by row and column (r0_c0.png, 0_1.png,
    /// x1_y0.png), baked as one image.
    #[arg(long)]
    pub tiles: bool,
    /// The page file to write.
    #[arg(long, value_name = "NAME.tvt")]
    pub out: PathBuf,
    /// Overwrite an existing page file.
    #[arg(long)]
    pub force: bool,
    /// What the borders of edge pages show: the opposite edge (tiling materials) or the edge
    /// texel.
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// The most memory the bake may hold, in GiB: an image streams in strips within it (its
    /// decoder's buffers too); a material folder is decoded whole within it.
    #[arg(long, default_value_t = 1.0, value_parser = parse_memory)]
    pub max_memory: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WrapArg {
    Repeat,
    Clamp,
}

fn parse_memory(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= 1024.0 { Ok(v) } else { Err(format!("{v} is not in (0, 1024] GiB")) }
}

impl BakeArgs {
    fn options(&self) -> crate::bake::BakeOptions {
        crate::bake::BakeOptions {
            input: self.input.clone(),
            tiles: self.tiles,
            out: self.out.clone(),
            force: self.force,
            wrap: match self.wrap {
                WrapArg::Repeat => crate::vt::layout::Wrap::Repeat,
                WrapArg::Clamp => crate::vt::layout::Wrap::Clamp,
            },
            max_memory: self.max_memory,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct GenAssetsArgs {
    /// Folder to write `models/` and `materials/` into.
    #[arg(long, default_value = "assets")]
    pub out: PathBuf,
    /// Material texture size in texels (the thesis' 1024).
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=8192))]
    pub size: u32,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug, Clone)]
pub struct GenImageArgs {
    /// Width × height in texels, such as 65536x32768.
    #[arg(value_name = "WxH", value_parser = parse_image_size)]
    pub size: (u32, u32),
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

fn parse_image_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(|| format!("'{s}' is not WxH"))?;
    let side = |t: &str| match t.trim().parse::<u32>() {
        Ok(v) if (1..=1 << 20).contains(&v) => Ok(v),
        _ => Err(format!("'{t}' is not a side of 1 to 1048576 texels")),
    };
    Ok((side(w)?, side(h)?))
}

impl GenImageArgs {
    fn run(&self) -> anyhow::Result<()> {
        let (w, h) = self.size;
        let bar = indicatif::ProgressBar::new(u64::from(h));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows, {elapsed} elapsed, {eta} left")
                .map_err(|e| anyhow::anyhow!("progress bar: {e}"))?,
        );
        let result = crate::assets::big_image::write_png(&self.out, w, h, self.force, |y| {
            if y % 256 == 0 || y == h {
                bar.set_position(u64::from(y));
            }
        });
        bar.finish_and_clear();
        result?;
        println!("wrote {} ({w}×{h})", self.out.display());
        Ok(())
    }
}

/// clap's message as one line: its first line names the problem, and where that line ends in
/// a colon ("the following required arguments were not provided:"), the lines up to the next
/// blank one name the arguments.
fn one_line(text: &str) -> String {
    let mut lines = text.lines().skip_while(|l| l.trim().is_empty());
    let Some(first) = lines.next() else { return "error: bad arguments".into() };
    if !first.trim_end().ends_with(':') {
        return first.to_string();
    }
    let rest: Vec<&str> = lines.take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
    format!("{} {}", first.trim_end(), rest.join(", "))
}

/// Parses the command line, runs it and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return 0;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return EXIT_ERROR;
        }
    };
    let scene = match &cli.command {
        None => Some(&cli.view.scene),
        Some(Command::View(args)) => Some(&args.scene),
        Some(Command::Render(args)) => Some(&args.scene),
        _ => None,
    };
    if let Some(Err(e)) = scene.map(SceneArgs::light_set) {
        eprintln!("error: {e}");
        return EXIT_ERROR;
    }
    let result = match cli.command {
        None => crate::app::run(cli.view.options()),
        Some(Command::View(args)) => crate::app::run(args.options()),
        Some(Command::Render(args)) => args.options().and_then(|o| crate::headless::run_render(&o)).map(|_| ()),
        Some(Command::Bench(args)) => crate::bench::run(&args.options()).map(|_| ()),
        Some(Command::Bake(args)) => crate::bake::run(&args.options()),
        Some(Command::Soak(args)) => args.run(),
        Some(Command::Pattern(args)) => args.run(),
        Some(Command::Gallery(args)) => crate::gallery::run(&args.options()).map(|_| ()),
        Some(Command::GenImage(args)) => args.run(),
        Some(Command::GenAssets(args)) => crate::assets::generate_all(&args.out, args.size, args.force).map(|files| {
            println!("wrote {} files under {}", files.len(), args.out.display());
        }),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            EXIT_ERROR
        }
    }
}

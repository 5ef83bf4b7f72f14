//! The options every front end that draws a scene shares (`view`, `render`): the model, the
//! material, the technique and its settings, the lights, the virtual texture and the renderer.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::values::*;
use crate::scene::material::MapOverrides;
use crate::scene::{ModelChoice, SceneSpec};
use crate::settings::{Light, LightSet, Reflectance, RenderSettings, SurfaceDetail};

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
    /// Surface-detail technique (each is a WGSL file under shaders/techniques/): blinn-phong
    /// (also: flat; no detail), normal-map, displacement, bump, parallax, steep-parallax, pom
    /// or pom-shadow; by default displacement on the terrain and normal-map elsewhere. The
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
    pub compare: Option<Vec<crate::render::record::compare::Side>>,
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
    /// The wgpu backend: vulkan, gl (OpenGL; on Linux through EGL), or auto (WGPU_BACKEND
    /// where it is set, else Vulkan, Metal or DX12, and OpenGL where none of them has an
    /// adapter).
    #[arg(long, default_value = "auto", value_name = "auto|vulkan|gl", value_parser = parse_backend)]
    pub backend: crate::gpu::Backend,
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
    /// Adaptive mode's inner levels: from each patch's area (about one point per target
    /// segment squared), or the finest of its outer levels (no interior segment longer than
    /// its finest edge's, at up to several times the triangles on long or thin patches).
    #[arg(long, value_enum, default_value_t = InnerArg::Area)]
    pub tess_inner: InnerArg,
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
                .unwrap_or_else(|| ModelChoice::parse(&self.model).default_detail()),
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
                inner: self.tess_inner.into(),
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
    pub fn vt_config(&self) -> Option<crate::render::materials::virtual_texture::VtConfig> {
        (self.vt == OnOff::On)
            .then(|| crate::render::materials::virtual_texture::VtConfig { slots: self.vt_slots, ..Default::default() })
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
                .map(|sides| crate::render::record::compare::SplitChoice { right: sides[1], divider: self.divider }),
            backend: self.backend,
        }
    }
}

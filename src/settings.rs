//! What the user controls, in one place: the panel and the CLI write it, the renderer reads it.

use glam::Vec3;

use crate::tess::general::Spacing;

pub use crate::surface_detail::SurfaceDetail;

/// The most lights a frame sums over (`FrameUniforms::lights`).
pub const MAX_LIGHTS: usize = 4;

/// Where a light's rays come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightKind {
    /// From one direction, as the thesis' light vector: every point gets the same irradiance.
    Directional,
    /// From a point: the irradiance falls with the square of the distance.
    Point,
}

impl LightKind {
    pub const ALL: [LightKind; 2] = [LightKind::Directional, LightKind::Point];

    pub fn label(self) -> &'static str {
        match self {
            LightKind::Directional => "directional",
            LightKind::Point => "point",
        }
    }
}

/// One light. Every lighting model adds `color × intensity × falloff × its reflectance` of
/// each light to the ambient term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Directional: the unit vector from the surface towards the light. Point: the light's
    /// position in world space.
    pub vector: Vec3,
    /// Linear RGB.
    pub color: Vec3,
    /// Directional: the irradiance scale (1: the thesis' light). Point: the irradiance at one
    /// world unit from the light.
    pub intensity: f32,
}

impl Light {
    /// Direction from azimuth (around +Y, 0 = towards +Z) and elevation, in degrees.
    pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        Vec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos()).normalize()
    }

    /// (azimuth, elevation) in degrees of a direction, as [`Self::direction_from_angles`]
    /// takes them.
    pub fn angles_of(direction: Vec3) -> (f32, f32) {
        let d = direction.normalize_or(Vec3::Y);
        (d.x.atan2(d.z).to_degrees(), d.y.clamp(-1.0, 1.0).asin().to_degrees())
    }

    /// A white directional light of intensity 1 from these angles.
    pub fn sun(azimuth_deg: f32, elevation_deg: f32) -> Self {
        Self {
            kind: LightKind::Directional,
            vector: Self::direction_from_angles(azimuth_deg, elevation_deg),
            color: Vec3::ONE,
            intensity: 1.0,
        }
    }

    /// This light, now from `direction` (a directional light's vector).
    pub fn towards(self, direction: Vec3) -> Self {
        Self { vector: direction.normalize_or(Vec3::Y), ..self }
    }

    /// A white point light at `position`, as bright at distance `distance` as the sun.
    pub fn point(position: Vec3, distance: f32) -> Self {
        Self { kind: LightKind::Point, vector: position, color: Vec3::ONE, intensity: distance * distance }
    }
}

impl Default for Light {
    /// The thesis' light: white, from azimuth 35°, elevation 40°.
    fn default() -> Self {
        Self::sun(35.0, 40.0)
    }
}

/// The lights of a frame: the ambient intensity and up to [`MAX_LIGHTS`] lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSet {
    /// Ambient term = ambient × albedo (thesis 6.5).
    pub ambient: f32,
    lights: [Light; MAX_LIGHTS],
    count: usize,
}

impl LightSet {
    /// `lights` beyond [`MAX_LIGHTS`] are an error.
    pub fn new(ambient: f32, lights: &[Light]) -> Result<Self, String> {
        let mut set = Self { ambient, lights: [Light::default(); MAX_LIGHTS], count: 0 };
        for light in lights {
            if !set.push(*light) {
                return Err(format!("{} lights: at most {MAX_LIGHTS}", lights.len()));
            }
        }
        Ok(set)
    }

    /// Ambient light alone.
    pub fn ambient_only(ambient: f32) -> Self {
        Self { ambient, lights: [Light::default(); MAX_LIGHTS], count: 0 }
    }

    pub fn lights(&self) -> &[Light] {
        &self.lights[..self.count]
    }

    pub fn lights_mut(&mut self) -> &mut [Light] {
        &mut self.lights[..self.count]
    }

    /// False when the set is full.
    pub fn push(&mut self, light: Light) -> bool {
        if self.count == MAX_LIGHTS {
            return false;
        }
        self.lights[self.count] = light;
        self.count += 1;
        true
    }

    pub fn remove(&mut self, index: usize) {
        if index < self.count {
            self.lights.copy_within(index + 1..self.count, index);
            self.count -= 1;
        }
    }
}

impl Default for LightSet {
    /// The thesis' scene: one white directional light and ambient 0.15.
    fn default() -> Self {
        let mut set = Self::ambient_only(0.15);
        set.push(Light::default());
        set
    }
}

/// The smallest roughness: Beckmann's and GGX's peaks grow without bound as it falls.
pub const MIN_ROUGHNESS: f32 = 0.02;

/// What the physically based lighting models take beside the maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflectance {
    /// Cook-Torrance's Beckmann m (the slope's RMS), and glTF's perceptual roughness; 0.02..=1.
    pub roughness: f32,
    /// Schlick's reflectance at normal incidence (Cook-Torrance), 0..=1.
    pub fresnel_f0: f32,
    /// Cook-Torrance's diffuse share K, 0..=1.
    pub diffuse_share: f32,
    /// glTF's metallic, 0..=1.
    pub metallic: f32,
}

impl Default for Reflectance {
    fn default() -> Self {
        Self { roughness: 0.35, fresnel_f0: 0.04, diffuse_share: 0.7, metallic: 0.0 }
    }
}

/// A lighting model, as an entry of the renderer's list (`render::pipelines::lighting::MODELS`; the
/// first, Blinn-Phong, is the default). Only that list makes them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightingModel(usize);

impl LightingModel {
    pub fn from_index(index: usize) -> Self {
        Self(index)
    }

    pub fn index(self) -> usize {
        self.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// How the surface's detail is found: with the lighting model, the frame's technique.
    pub detail: SurfaceDetail,
    /// How a shaded point is lit.
    pub lighting: LightingModel,
    /// Off: a white albedo, to judge the lighting alone.
    pub color_texture: bool,
    /// Output the shading normal as colour (n * 0.5 + 0.5).
    pub show_normals: bool,
    pub wireframe: bool,
    pub lights: LightSet,
    /// Blinn-Phong's and Phong's exponent.
    pub specular_power: f32,
    /// The other lighting models' parameters.
    pub reflectance: Reflectance,
    /// Linear RGBA.
    pub clear_color: [f64; 4],
    /// Cull back faces (the default); tests turn it off to look for cracks.
    pub cull_back_faces: bool,
    /// Uniform mode's tessellation level of the displacement technique, 1..=64 (thesis:
    /// `tess_level`).
    pub tess_level: u32,
    /// One level for every patch, or levels from the screen.
    pub tess_mode: TessMode,
    pub adaptive: AdaptiveTess,
    /// World units per unit of height: position += direction × height × ratio. Negative
    /// values push inwards (thesis: `displace_ratio`).
    pub displace_ratio: f32,
    /// Bump-mapping strength relative to the displaced surface's own slope (1 = consistent
    /// with the geometry; the thesis hand-tuned a constant 200 instead).
    pub bump_scale: f32,
    /// Displace shared points from shared data so the mesh stays closed; off displaces as the
    /// thesis does, which cracks at hard edges and UV seams.
    pub watertight: bool,
    /// A virtual texture debug view in place of the colour map (unlit).
    pub vt_debug: VtDebug,
    /// Displacement shows its tessellation levels instead of shading: each patch's interior
    /// in its inner level's colour, each edge in its own level's.
    pub show_tess_levels: bool,
    /// Draw back faces in [`BACK_FACE_FLAG`] instead of shading them. Seen from outside, a
    /// closed surface shows only front faces, so every flagged pixel is a look through a crack
    /// at the inside of the far surface (the crack tests count them).
    pub flag_back_faces: bool,
    /// Mip levels added to every material lookup, direct or virtual (negative: sharper).
    /// The virtual texture adds its own bias while its cache is oversubscribed.
    pub lod_bias: f32,
    /// How displacement's pixels are shaded. The default is the forward path, which the
    /// tests' references were drawn with; the command line and the viewer start in `Auto`.
    pub shading: Shading,
}

/// How displacement's pixels are shaded (`--shading`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shading {
    /// The draw's fragment stage shades every pixel each triangle touches.
    #[default]
    Forward,
    /// The draw writes a visibility buffer (which patch, where in it, at what depth), and a
    /// full-screen pass shades each distinct surface point of a pixel once.
    Visibility,
    /// The visibility buffer where triangles are small ([`AUTO_VISIBILITY_PIXELS`]), else the
    /// forward path.
    Auto,
}

impl Shading {
    pub const ALL: [Shading; 3] = [Shading::Forward, Shading::Visibility, Shading::Auto];

    /// Its name on the command line and in the panel.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Forward => "forward",
            Shading::Visibility => "visibility",
            Shading::Auto => "auto",
        }
    }
}

/// `Shading::Auto` takes the visibility buffer where the frame's triangles would cover this
/// many pixels each or fewer, were they all on screen: in adaptive mode, a target of s pixels a
/// segment makes triangles of about s²/2 pixels; in uniform mode, the frame's pixels over its
/// triangles.
pub const AUTO_VISIBILITY_PIXELS: f32 = 2.0;

/// How displacement picks its tessellation levels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TessMode {
    /// `tess_level` for every patch, in equal spacing: the thesis' pipeline (`--tess LEVEL`).
    #[default]
    Uniform,
    /// Each edge's level from its length on screen (`--tess auto`).
    Adaptive,
}

/// Adaptive tessellation's controls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveTess {
    /// Target pixels per segment: an edge's level is its length in pixels over this.
    pub pixels: f32,
    /// The highest level, 1..=64.
    pub max_level: u32,
    /// The most triangles one frame may emit; above it every level is lowered.
    pub budget: u32,
    pub spacing: Spacing,
    /// How a patch's inner level follows its size.
    pub inner: InnerLevel,
    /// Cull patches outside the view (and, with back-face culling, those facing away); off
    /// only to show that culling changes no pixel.
    pub cull_patches: bool,
    /// Level 1 where the height map is flat: where the heights an edge or patch can be
    /// displaced by project to under [`FLATNESS_PIXELS`] (`--tess-flatness`).
    pub flatness: bool,
}

/// How adaptive mode sets a patch's inner level, which no neighbour shares (the outer levels
/// follow the edges). The inner ring pattern divides every side into as many segments, so a
/// long side and a short one get the same count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InnerLevel {
    /// The finest outer level: no interior segment is longer than the finest edge's.
    Finest,
    /// From the patch's area: the inner pattern then has about one point per target segment
    /// squared, however long and thin the patch is.
    #[default]
    Area,
}

impl InnerLevel {
    pub fn name(self) -> &'static str {
        match self {
            Self::Finest => "finest",
            Self::Area => "area",
        }
    }
}

/// The flatness rule's threshold: displacement that spans less than this many pixels on screen
/// is drawn flat.
pub const FLATNESS_PIXELS: f32 = 0.25;

/// The target pixels per segment by default.
pub const DEFAULT_TESS_PIXELS: f32 = 0.75;
/// The triangle budget by default: 2²¹, 24 MiB of emitted indices, as much of emitted points,
/// and 128 MiB of their displaced points.
pub const DEFAULT_TESS_BUDGET: u32 = 1 << 21;

impl Default for AdaptiveTess {
    fn default() -> Self {
        Self {
            pixels: DEFAULT_TESS_PIXELS,
            max_level: crate::tess::MAX_LEVEL,
            budget: DEFAULT_TESS_BUDGET,
            spacing: Spacing::FractionalOdd,
            inner: InnerLevel::Area,
            cull_patches: true,
            flatness: true,
        }
    }
}

/// The colour `flag_back_faces` draws back faces in (8-bit sRGB, as it reads back).
pub const BACK_FACE_FLAG: [u8; 3] = [0, 255, 0];

/// What a virtual-textured surface shows instead of its colour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VtDebug {
    #[default]
    Off,
    /// A colour per mip level of the page each pixel reads (after fallback).
    Mip,
    /// A colour per page each pixel reads.
    Page,
}

impl VtDebug {
    pub const ALL: [VtDebug; 3] = [VtDebug::Off, VtDebug::Mip, VtDebug::Page];

    pub fn label(self) -> &'static str {
        match self {
            VtDebug::Off => "off",
            VtDebug::Mip => "mip level",
            VtDebug::Page => "page",
        }
    }
}

/// The thesis' figures use displace ratios of 0.06 and 0.30.
pub const DEFAULT_DISPLACE_RATIO: f32 = 0.06;
pub const DEFAULT_TESS_LEVEL: u32 = 16;
/// The LOD bias a user may set, either way.
pub const MAX_LOD_BIAS: f32 = 4.0;

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            detail: SurfaceDetail::NormalMap,
            lighting: LightingModel::default(),
            color_texture: true,
            show_normals: false,
            wireframe: false,
            lights: LightSet::default(),
            specular_power: 32.0,
            reflectance: Reflectance::default(),
            clear_color: [0.02, 0.025, 0.035, 1.0],
            cull_back_faces: true,
            vt_debug: VtDebug::Off,
            show_tess_levels: false,
            tess_level: DEFAULT_TESS_LEVEL,
            tess_mode: TessMode::Uniform,
            adaptive: AdaptiveTess::default(),
            displace_ratio: DEFAULT_DISPLACE_RATIO,
            bump_scale: 1.0,
            watertight: true,
            flag_back_faces: false,
            lod_bias: 0.0,
            shading: Shading::Forward,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_light_set_holds_up_to_four_lights_in_order() {
        let lights: Vec<Light> = (0..MAX_LIGHTS).map(|i| Light::sun(i as f32 * 10.0, 30.0)).collect();
        let mut set = LightSet::new(0.2, &lights).unwrap();
        assert_eq!(set.lights(), &lights[..]);
        assert!(!set.push(Light::default()), "a fifth light");
        assert!(LightSet::new(0.2, &[Light::default(); MAX_LIGHTS + 1]).is_err());
        set.remove(1);
        assert_eq!(set.lights(), &[lights[0], lights[2], lights[3]]);
        set.remove(7);
        assert_eq!(set.lights().len(), 3);
        assert!(set.push(Light::default()));
        assert_eq!(LightSet::ambient_only(0.5).lights(), &[]);
        assert_eq!(LightSet::default().lights(), &[Light::default()]);
    }

    #[test]
    fn angles_and_directions_convert_both_ways() {
        for (az, el) in [(35.0, 40.0), (-170.0, -60.0), (90.0, 0.0), (0.0, 85.0)] {
            let (a, e) = Light::angles_of(Light::direction_from_angles(az, el));
            assert!((a - az).abs() < 1e-3 && (e - el).abs() < 1e-3, "({az}, {el}) came back as ({a}, {e})");
        }
        let point = Light::point(Vec3::new(0.0, 2.0, 0.0), 2.0);
        assert_eq!((point.kind, point.intensity), (LightKind::Point, 4.0));
    }
}

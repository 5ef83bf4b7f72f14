//! Materials: which colour, normal, specular and height maps a surface uses, where they come
//! from (a bundled material, a folder, single files, an OBJ's MTL), and their decoded data.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use super::texture_set::{MapRole, NormalConvention, role_of};
use crate::assets::materials::{NORMAL_STRENGTH, normal_from_height};
use crate::texture::{MapKind, TextureData};

/// The material used where nothing else is named.
pub const DEFAULT_MATERIAL: &str = "bricks";
/// Specular intensity of a material that has no specular map.
pub const DEFAULT_SPECULAR: u8 = 96;
pub const FLAT_NORMAL: [u8; 4] = [128, 128, 255, 255];
const IMAGE_EXTENSIONS: [&str; 5] = ["png", "jpg", "jpeg", "tif", "tiff"];
/// OpenEXR holds linear floats, which tessera reads as heights only (colour, normal and
/// specular maps are 8-bit encodings).
const HEIGHT_EXTENSIONS: [&str; 1] = ["exr"];

/// Where each map of a material lives. Only the colour map is required.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialSpec {
    pub name: String,
    pub color: Option<PathBuf>,
    pub normal: Option<PathBuf>,
    pub specular: Option<PathBuf>,
    pub height: Option<PathBuf>,
    /// Which way the normal map's green points; a DirectX map is converted on load.
    pub normal_convention: NormalConvention,
    /// A roughness map: where there is no specular map, the specular map is made from it.
    pub roughness: Option<PathBuf>,
    /// Maps the folder holds that tessera does not draw with (ambient occlusion, metalness,
    /// a second convention's normal map), for the notes.
    pub unused: Vec<(MapRole, PathBuf)>,
    /// A `.tvt` page file holding every map (`tessera bake`); the map paths are then unset.
    pub page_file: Option<PathBuf>,
    /// A generated material (`procedural[:SIZE]`, the rock; `terrain[:SIZE]`): pages made on
    /// demand, shown through the virtual texture only.
    pub procedural: Option<crate::vt::Generated>,
}

/// Single-map overrides from `--color`, `--normal`, `--specular`, `--height`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapOverrides {
    pub color: Option<PathBuf>,
    pub normal: Option<PathBuf>,
    pub specular: Option<PathBuf>,
    pub height: Option<PathBuf>,
    /// `--normal-convention`: the normal map's convention whatever its name says.
    pub normal_convention: Option<NormalConvention>,
}

impl MaterialSpec {
    /// `NAME` (a folder under `assets/materials/`), a path to a material folder, or a `.tvt`
    /// page file.
    pub fn resolve(name_or_dir: &str) -> Result<Self> {
        if let Some(generated) = crate::vt::Generated::parse(name_or_dir) {
            let generated = generated?;
            return Ok(Self { name: generated.label(), procedural: Some(generated), ..Default::default() });
        }
        let as_path = Path::new(name_or_dir);
        if as_path.extension().is_some_and(|e| e.eq_ignore_ascii_case("tvt")) {
            if as_path.is_dir() {
                bail!("{name_or_dir}: a folder, not a page file");
            }
            if !as_path.is_file() {
                bail!("{name_or_dir}: no such page file");
            }
            let name =
                as_path.file_stem().map_or_else(|| name_or_dir.to_string(), |s| s.to_string_lossy().into_owned());
            return Ok(Self { name, page_file: Some(as_path.to_path_buf()), ..Default::default() });
        }
        let bundled = crate::assets::assets_dir().join("materials").join(name_or_dir);
        let dir = if as_path.is_dir() {
            as_path.to_path_buf()
        } else if !name_or_dir.contains(['/', '\\']) && bundled.is_dir() {
            bundled
        } else {
            bail!(
                "{name_or_dir}: no such material folder (bundled materials: {})",
                crate::assets::bundled_material_names().join(", ")
            );
        };
        Self::from_dir(&dir)
    }

    /// A folder of images, each map found by its file name as the common texture libraries
    /// name them (`texture_set::role_of`): colour, normal (OpenGL's preferred where both
    /// conventions are there), specular, height and roughness; ambient occlusion and metalness
    /// are recognised and noted. Two images for one map (`color.png` and `color.jpg`) are an
    /// error, as is a folder named like a map: which one was meant cannot be guessed.
    pub fn from_dir(dir: &Path) -> Result<Self> {
        let entries: Vec<PathBuf> = match std::fs::read_dir(dir) {
            Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).collect(),
            Err(e) => bail!("{}: cannot read the material folder: {e}", dir.display()),
        };
        let is = |p: &Path, extensions: &[&str]| {
            p.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.iter().any(|x| e.eq_ignore_ascii_case(x)))
        };
        let mut found: Vec<(MapRole, PathBuf)> = entries
            .into_iter()
            .filter_map(|p| Some((role_of(p.file_stem()?.to_str()?)?, p)))
            .filter(|(role, p)| is(p, &IMAGE_EXTENSIONS) || (*role == MapRole::Height && is(p, &HEIGHT_EXTENSIONS)))
            .collect();
        found.sort_by(|a, b| a.1.cmp(&b.1));
        let take = |role: MapRole| -> Result<Option<PathBuf>> { one_map(dir, &found, role) };
        let gl = take(MapRole::Normal(NormalConvention::OpenGl))?;
        let dx = take(MapRole::Normal(NormalConvention::DirectX))?;
        let mut unused: Vec<(MapRole, PathBuf)> =
            found.iter().filter(|(r, _)| matches!(r, MapRole::Occlusion | MapRole::Metalness)).cloned().collect();
        let (normal, normal_convention) = match (gl, dx) {
            (Some(gl), Some(dx)) => {
                unused.push((MapRole::Normal(NormalConvention::DirectX), dx));
                (Some(gl), NormalConvention::OpenGl)
            }
            (Some(gl), None) => (Some(gl), NormalConvention::OpenGl),
            (None, dx) => (dx, NormalConvention::DirectX),
        };
        let spec = Self {
            name: dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| dir.display().to_string()),
            color: take(MapRole::Color)?,
            normal,
            specular: take(MapRole::Specular)?,
            height: take(MapRole::Height)?,
            normal_convention,
            roughness: take(MapRole::Roughness)?,
            unused,
            page_file: None,
            procedural: None,
        };
        if spec.color.is_none() {
            bail!(
                "{}: the material folder has no colour map (an image named color, albedo, basecolor or diffuse, such as color.png)",
                dir.display()
            );
        }
        Ok(spec)
    }

    pub fn with_overrides(mut self, o: &MapOverrides) -> Self {
        for (slot, value) in [
            (&mut self.color, &o.color),
            (&mut self.normal, &o.normal),
            (&mut self.specular, &o.specular),
            (&mut self.height, &o.height),
        ] {
            if let Some(v) = value {
                *slot = Some(v.clone());
            }
        }
        if let Some(convention) = o.normal_convention {
            self.normal_convention = convention;
        }
        self
    }

    /// Decodes every map; a map the spec lacks becomes its documented stand-in, and the log says
    /// which.
    pub fn load(&self) -> Result<Material> {
        if let Some(generated) = self.procedural {
            return self.load_procedural(generated);
        }
        if let Some(path) = &self.page_file {
            return self.load_page_file(path);
        }
        self.load_images()
    }

    /// A generated material: pages made on demand, with flat stand-ins for the direct path.
    fn load_procedural(&self, generated: crate::vt::Generated) -> Result<Material> {
        let mut material = self.virtual_only_material(generated.source()?);
        material.notes = vec!["made page by page: only the virtual texture shows it".into()];
        Ok(material)
    }

    /// A material only a virtual texture shows, paged from `source`, flat stand-ins for the
    /// direct path.
    fn virtual_only_material(&self, source: std::sync::Arc<dyn crate::vt::source::PageSource>) -> Material {
        Material {
            name: self.name.clone(),
            color: TextureData::constant_rgba(MapKind::Color, [128, 128, 128, 255]),
            normal: TextureData::constant_rgba(MapKind::Normal, FLAT_NORMAL),
            specular: TextureData::constant_rgba(MapKind::Specular, [DEFAULT_SPECULAR; 4]),
            height: TextureData::constant_height(0),
            has_height: true,
            notes: Vec::new(),
            source: Some(source),
            virtual_only: true,
        }
    }

    /// A baked page file, whose maps are also assembled whole for the direct path.
    fn load_page_file(&self, path: &Path) -> Result<Material> {
        if self.color.is_some() || self.normal.is_some() || self.specular.is_some() || self.height.is_some() {
            bail!("{}: a page file's maps cannot be replaced one by one; bake a new one", path.display());
        }
        let file = std::sync::Arc::new(crate::vt::page_file::PageFile::open(path)?);
        let layout = crate::vt::source::PageSource::layout(file.as_ref()).clone();
        if layout.width.max(layout.height) > crate::vt::source::MAX_ASSEMBLED_SIZE {
            // Too large for ordinary textures: like a generated material, pages only.
            let mut material = self.virtual_only_material(file);
            material.notes = vec![format!(
                "{}×{}, larger than direct textures hold ({} a side): only the virtual texture shows it",
                layout.width,
                layout.height,
                crate::vt::source::MAX_ASSEMBLED_SIZE
            )];
            return Ok(material);
        }
        let [color, normal, specular, height] = crate::vt::source::assemble_maps(file.as_ref())?;
        Ok(Material {
            name: self.name.clone(),
            color,
            normal,
            specular,
            height,
            has_height: true,
            notes: Vec::new(),
            source: Some(file),
            virtual_only: false,
        })
    }

    /// Image files, each missing map replaced by its stand-in.
    fn load_images(&self) -> Result<Material> {
        let Some(color_path) = &self.color else {
            bail!("material {}: no colour map", self.name);
        };
        let (mut warnings, mut notes) = (Vec::new(), Vec::new());
        let color = load_map(color_path, MapKind::Color, &mut warnings)?;
        let height = self.height.as_ref().map(|p| load_map(p, MapKind::Height, &mut warnings)).transpose()?;
        let normal = self
            .normal
            .as_ref()
            .map(|p| load_normal_map(p, self.normal_convention, &mut notes, &mut warnings))
            .transpose()?;
        let specular = self.specular.as_ref().map(|p| load_map(p, MapKind::Specular, &mut warnings)).transpose()?;
        let roughness = match &self.roughness {
            Some(p) => Some((file_name(p), load_map(p, MapKind::Specular, &mut warnings)?)),
            None => None,
        };
        for (role, p) in &self.unused {
            notes.push(format!("{}: {}, not drawn with", file_name(p), role.label()));
        }
        let maps = DecodedMaps { color, normal, specular, roughness, height };
        Ok(maps.into_material(&self.name, notes, warnings))
    }
}

/// A material's maps as decoded, before stand-ins fill in what it lacks: from image files
/// ([`MaterialSpec`]) or from a glTF file's textures (`scene::gltf_model`).
pub struct DecodedMaps {
    pub color: TextureData,
    /// In OpenGL's convention already.
    pub normal: Option<TextureData>,
    pub specular: Option<TextureData>,
    /// What the notes call the roughness map, and the map: roughness in its red channel.
    pub roughness: Option<(String, TextureData)>,
    pub height: Option<TextureData>,
}

impl DecodedMaps {
    /// The material, each missing map replaced by its stand-in; `notes` and `warnings` (what
    /// decoding met) are logged and kept with the stand-ins' notes for the panel.
    pub fn into_material(self, name: &str, mut notes: Vec<String>, warnings: Vec<String>) -> Material {
        let DecodedMaps { color, normal, specular, roughness, height } = self;
        let normal = match (normal, &height) {
            (Some(map), _) => map,
            (None, Some(h)) => {
                notes.push("no normal map: derived from the height map".to_string());
                derive_normal(h)
            }
            (None, None) => {
                notes.push("no normal map: flat".to_string());
                TextureData::constant_rgba(MapKind::Normal, FLAT_NORMAL)
            }
        };
        let specular = specular_with_roughness(specular, roughness, &mut notes);
        let has_height = height.is_some();
        let height = height.unwrap_or_else(|| {
            notes.push("no height map: flat".to_string());
            TextureData::constant_height(0)
        });
        for n in &notes {
            log::info!("material {name}: {n}");
        }
        for w in &warnings {
            log::warn!("material {name}: {w}");
        }
        notes.extend(warnings);
        let (name, source, virtual_only) = (name.to_string(), None, false);
        Material { name, color, normal, specular, height, has_height, notes, source, virtual_only }
    }
}

/// The specular map, with the roughness map in its alpha (white where there is none), so that
/// both travel as one map through the direct and the virtual path. Without a specular map, one
/// is made from the roughness, 1 − roughness, or else the constant.
fn specular_with_roughness(
    specular: Option<TextureData>,
    roughness: Option<(String, TextureData)>,
    notes: &mut Vec<String>,
) -> TextureData {
    let mut specular = match (specular, &roughness) {
        (Some(map), _) => map,
        (None, Some((label, r))) => {
            notes.push(format!("no specular map: made from the roughness map {label}, 1 − roughness"));
            let mut map = r.clone();
            map.invert_rgb();
            map
        }
        (None, None) => {
            notes.push(format!("no specular map: constant {DEFAULT_SPECULAR}/255"));
            let s = DEFAULT_SPECULAR;
            TextureData::constant_rgba(MapKind::Specular, [s, s, s, 255])
        }
    };
    match &roughness {
        Some((label, r)) if (r.width, r.height) == (specular.width, specular.height) => {
            notes.push(format!("{label}: roughness, scaling the panel's"));
            specular.set_alpha_from_red(r);
        }
        Some((label, r)) => notes.push(format!(
            "{label}: a roughness map of {}×{} beside a specular map of {}×{}: not drawn with",
            r.width, r.height, specular.width, specular.height
        )),
        None => specular.fill_alpha(255),
    }
    specular
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The one image of `found` that is `role`'s map; several are an error naming them, and a
/// folder named like a map is one too.
fn one_map(dir: &Path, found: &[(MapRole, PathBuf)], role: MapRole) -> Result<Option<PathBuf>> {
    let hits: Vec<&PathBuf> = found.iter().filter(|(r, _)| *r == role).map(|(_, p)| p).collect();
    match hits.as_slice() {
        [] => Ok(None),
        [one] if one.is_dir() => {
            bail!("{}: a folder, not an image; the {} map must be a PNG or JPEG file", one.display(), role.label())
        }
        [one] => Ok(Some(one.to_path_buf())),
        several => bail!(
            "{}: the material folder has {} {} maps ({}); keep one",
            dir.display(),
            several.len(),
            role.label(),
            several.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// A normal map in OpenGL's convention: a DirectX one has its green flipped, and a note says so.
pub(crate) fn load_normal_map(
    path: &Path,
    convention: NormalConvention,
    notes: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Result<TextureData> {
    let mut map = load_map(path, MapKind::Normal, warnings)?;
    if convention == NormalConvention::DirectX {
        notes.push(format!("{}: a DirectX normal map, its green flipped to OpenGL's", file_name(path)));
        map.flip_green();
    }
    Ok(map)
}

/// Decodes one map, after [`check_image_file`].
pub(crate) fn load_map(path: &Path, kind: MapKind, warnings: &mut Vec<String>) -> Result<TextureData> {
    check_image_file(path, kind, warnings)?;
    TextureData::load(path, kind)
}

/// A look at an image file's header that catches what the decoder would let through: a JPEG
/// cut short (it would fill the rest with grey) is an error; a CMYK JPEG (converted to RGB
/// without its colour profile) and a 16-bit greyscale colour map (most likely a height map
/// given as the colour map) load, with a warning in `warnings`.
pub(crate) fn check_image_file(path: &Path, kind: MapKind, warnings: &mut Vec<String>) -> Result<()> {
    match sniff_image(path) {
        Sniffed::JpegTruncated => bail!(
            "{}: cannot decode {} map: the JPEG is truncated (its image data ends without the end-of-image marker)",
            path.display(),
            kind.label()
        ),
        Sniffed::JpegCmyk => warnings.push(format!(
            "{}: a CMYK JPEG as the {} map: converted to RGB without its colour profile, so its colours may be off",
            path.display(),
            kind.label()
        )),
        Sniffed::PngGrey16 if kind == MapKind::Color => warnings.push(format!(
            "{}: a 16-bit greyscale image as the colour map (is it a height map?): shown as 8-bit grey",
            path.display()
        )),
        _ => {}
    }
    Ok(())
}

/// What the first bytes (for a JPEG, the markers) of an image file tell.
#[derive(Debug, PartialEq)]
enum Sniffed {
    /// Nothing of note, or a file the decoder will refuse and name itself.
    Other,
    PngGrey16,
    JpegCmyk,
    JpegTruncated,
}

fn sniff_image(path: &Path) -> Sniffed {
    use std::io::Read;
    let Ok(mut file) = std::fs::File::open(path) else { return Sniffed::Other };
    let mut head = Vec::with_capacity(26);
    if (&mut file).take(26).read_to_end(&mut head).is_err() {
        return Sniffed::Other;
    }
    if head.len() >= 26 && head.starts_with(b"\x89PNG\r\n\x1a\n") && &head[12..16] == b"IHDR" {
        // IHDR: bit depth at byte 24, colour type at 25 (0 grey, 4 grey with alpha).
        return if head[24] == 16 && matches!(head[25], 0 | 4) { Sniffed::PngGrey16 } else { Sniffed::Other };
    }
    if !head.starts_with(&[0xFF, 0xD8]) || file.read_to_end(&mut head).is_err() {
        return Sniffed::Other;
    }
    sniff_jpeg(&head)
}

/// Walks a JPEG's markers to its first scan: the frame header gives the number of colour
/// components (4: CMYK or YCCK), and the end-of-image marker must follow the scan data (marker
/// bytes inside entropy-coded data are escaped, so FF D9 there is the end).
fn sniff_jpeg(b: &[u8]) -> Sniffed {
    let mut components = 0;
    let mut i = 2;
    while i + 4 <= b.len() {
        if b[i] != 0xFF {
            // Not at a marker: a damaged file, which the decoder reports.
            return Sniffed::Other;
        }
        let marker = b[i + 1];
        if marker == 0xFF {
            i += 1;
            continue;
        }
        if matches!(marker, 0x01 | 0xD0..=0xD7) {
            i += 2;
            continue;
        }
        let length = usize::from(u16::from_be_bytes([b[i + 2], b[i + 3]]));
        if matches!(marker, 0xC0..=0xCF) && !matches!(marker, 0xC4 | 0xC8 | 0xCC) {
            components = b.get(i + 9).copied().unwrap_or(0);
        }
        if marker == 0xDA {
            let data = b.get(i + 2 + length..).unwrap_or_default();
            return if !data.windows(2).any(|w| w == [0xFF, 0xD9]) {
                Sniffed::JpegTruncated
            } else if components == 4 {
                Sniffed::JpegCmyk
            } else {
                Sniffed::Other
            };
        }
        i += 2 + length;
    }
    // The markers end before the image data: the decoder reports it.
    Sniffed::Other
}

fn derive_normal(height: &TextureData) -> TextureData {
    let h = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        height.width,
        height.height,
        height.mips[0].chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]])).collect(),
    )
    .expect("height level 0 holds width * height texels");
    let normal = image::DynamicImage::ImageRgb8(normal_from_height(&h, NORMAL_STRENGTH));
    TextureData::from_image(&normal, MapKind::Normal)
}

/// A material's decoded maps.
#[derive(Clone)]
pub struct Material {
    pub name: String,
    pub color: TextureData,
    pub normal: TextureData,
    pub specular: TextureData,
    pub height: TextureData,
    /// False when `height` is the flat stand-in: the techniques that read height draw this
    /// material as normal mapping (`render::pipelines::techniques::for_material`).
    pub has_height: bool,
    /// Which stand-ins were used, for the log and the panel.
    pub notes: Vec<String>,
    /// Where a virtual texture pages this material from, when it came as pages (a page file);
    /// otherwise it is paged from the maps above.
    pub source: Option<std::sync::Arc<dyn crate::vt::source::PageSource>>,
    /// The maps above are stand-ins: the material exists only as pages.
    pub virtual_only: bool,
}

impl Material {
    /// The maps in the virtual texture's order (`vt::source::MAPS`).
    pub fn maps(&self) -> [&TextureData; 4] {
        [&self.color, &self.normal, &self.specular, &self.height]
    }
}

#[cfg(test)]
mod tests;

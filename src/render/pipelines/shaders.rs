//! WGSL sources: shared files are written once and pulled into each entry shader with
//! `#include "file.wgsl"`, resolved here before naga sees them. Two includes are slots that a
//! [`Composition`] fills: `#include <material>` (the direct or the virtual material module)
//! and `#include <lighting>` (a lighting model). Sources are compiled into the binary; with a
//! shader folder set (`--shader-dir`), they are read from disk instead so that edits reload
//! while the viewer runs.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

use crate::settings::{LightingModel, SurfaceDetail};

/// Every WGSL file but the lighting models and the techniques (their registries,
/// `lighting::MODELS` and `techniques::info`, hold those), by file name, as compiled in.
const EMBEDDED: &[(&str, &str)] = &[
    ("feedback.wgsl", include_str!("../../../shaders/feedback.wgsl")),
    ("bump.wgsl", include_str!("../../../shaders/bump.wgsl")),
    ("compare.wgsl", include_str!("../../../shaders/compare.wgsl")),
    ("frame.wgsl", include_str!("../../../shaders/frame.wgsl")),
    ("light_vectors.wgsl", include_str!("../../../shaders/light_vectors.wgsl")),
    ("material_direct.wgsl", include_str!("../../../shaders/material_direct.wgsl")),
    ("material_vt.wgsl", include_str!("../../../shaders/material_vt.wgsl")),
    ("mesh_vertex.wgsl", include_str!("../../../shaders/mesh_vertex.wgsl")),
    ("parallax_march.wgsl", include_str!("../../../shaders/parallax_march.wgsl")),
    ("parallax_surface.wgsl", include_str!("../../../shaders/parallax_surface.wgsl")),
    ("patch_data.wgsl", include_str!("../../../shaders/patch_data.wgsl")),
    ("raw.wgsl", include_str!("../../../shaders/raw.wgsl")),
    ("shading.wgsl", include_str!("../../../shaders/shading.wgsl")),
    ("tess_adaptive.wgsl", include_str!("../../../shaders/tess_adaptive.wgsl")),
    ("tess_adaptive_common.wgsl", include_str!("../../../shaders/tess_adaptive_common.wgsl")),
    ("tess_common.wgsl", include_str!("../../../shaders/tess_common.wgsl")),
    ("tess_fixed.wgsl", include_str!("../../../shaders/tess_fixed.wgsl")),
    ("tess_general.wgsl", include_str!("../../../shaders/tess_general.wgsl")),
    ("tess_general_core.wgsl", include_str!("../../../shaders/tess_general_core.wgsl")),
    ("tess_levels.wgsl", include_str!("../../../shaders/tess_levels.wgsl")),
    ("tess_pattern.wgsl", include_str!("../../../shaders/tess_pattern.wgsl")),
    ("varyings.wgsl", include_str!("../../../shaders/varyings.wgsl")),
    ("visibility.wgsl", include_str!("../../../shaders/visibility.wgsl")),
    ("upscale.wgsl", include_str!("../../../shaders/upscale.wgsl")),
];

/// The feedback pass's vertex stages (its fragment stage is the virtual material module's).
pub const FEEDBACK_SHADER: &str = "feedback.wgsl";

/// The entry shaders that include a material module, and so exist in both variants: every
/// technique's and the feedback pass's.
pub fn material_shaders() -> impl Iterator<Item = &'static str> {
    SurfaceDetail::ALL.into_iter().map(|d| super::techniques::info(d).file).chain([FEEDBACK_SHADER])
}

/// The files that are shaders in their own right (the rest are only included).
pub fn entry_shaders() -> impl Iterator<Item = &'static str> {
    material_shaders().chain([
        "tess_pattern.wgsl",
        "tess_general.wgsl",
        "tess_adaptive.wgsl",
        "raw.wgsl",
        "compare.wgsl",
        "upscale.wgsl",
    ])
}

/// Every WGSL file compiled in, by its path under the shader folder.
pub fn embedded() -> impl Iterator<Item = (&'static str, &'static str)> {
    let techniques = SurfaceDetail::ALL.into_iter().map(super::techniques::info).map(|t| (t.file, t.source));
    EMBEDDED.iter().copied().chain(super::lighting::MODELS.iter().map(|m| (m.file, m.source))).chain(techniques)
}

/// Which material module fills a surface shader's `<material>` slot: the same entry shader
/// reads its maps as textures or through the virtual texture, because both modules give one
/// set of functions (`gpu_interface::MATERIAL_FUNCTIONS`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MaterialVariant {
    #[default]
    Direct,
    Virtual,
}

impl MaterialVariant {
    pub const ALL: [MaterialVariant; 2] = [MaterialVariant::Direct, MaterialVariant::Virtual];

    pub fn file(self) -> &'static str {
        match self {
            MaterialVariant::Direct => "material_direct.wgsl",
            MaterialVariant::Virtual => "material_vt.wgsl",
        }
    }
}

/// What fills an entry shader's slots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Composition {
    pub material: MaterialVariant,
    pub lighting: LightingModel,
}

impl Composition {
    /// Every material module with every lighting model.
    pub fn all() -> impl Iterator<Item = Composition> {
        MaterialVariant::ALL
            .into_iter()
            .flat_map(|material| super::lighting::all().map(move |lighting| Composition { material, lighting }))
    }

    /// The file `#include <slot>` names.
    fn slot_file(self, slot: &str) -> Option<&'static str> {
        match slot {
            "material" => Some(self.material.file()),
            "lighting" => Some(super::lighting::LightingInfo::of(self.lighting).file),
            _ => None,
        }
    }
}

/// The deepest `#include` nesting the composer follows; deeper is an error, not a stack
/// overflow (every file is included once, so only a chain of this many distinct files gets
/// here).
pub const MAX_INCLUDE_DEPTH: usize = 64;

#[derive(Clone, Debug, Default)]
pub struct ShaderSource {
    /// `None`: the embedded sources (or the in-memory files of [`ShaderSource::from_memory`]).
    pub dir: Option<PathBuf>,
    /// Files given in memory, by name: a shader folder without the folder.
    memory: Option<std::sync::Arc<Vec<(String, String)>>>,
    /// Leave out the lines marked [`MAIN_PASS_REQUESTS`]: the main pass writes no page
    /// requests (`FeedbackSource::SeparatePass`).
    without_main_pass_requests: bool,
}

/// The end of a line that only a main pass writing page requests has (its storage buffer,
/// its write, the early depth tests it forces): left out where the adapter cannot have them.
pub const MAIN_PASS_REQUESTS: &str = "// in-pass feedback";

impl ShaderSource {
    pub fn from_dir(dir: impl Into<PathBuf>) -> Self {
        Self { dir: Some(dir.into()), ..Default::default() }
    }

    /// The same files, composed with (`true`, the default) or without the lines marked
    /// [`MAIN_PASS_REQUESTS`].
    pub fn with_main_pass_requests(mut self, on: bool) -> Self {
        self.without_main_pass_requests = !on;
        self
    }

    /// A shader folder's files given in memory, as (file name, text): what `--shader-dir`
    /// reads, composed and validated by the same code. A name given twice takes its first text.
    pub fn from_memory(files: impl IntoIterator<Item = (String, String)>) -> Self {
        Self { dir: None, memory: Some(std::sync::Arc::new(files.into_iter().collect())), ..Default::default() }
    }

    fn read(&self, name: &str) -> Result<String> {
        if let Some(files) = &self.memory {
            return files
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, s)| s.clone())
                .ok_or_else(|| anyhow!("{name}: cannot read shader: no such file"));
        }
        match &self.dir {
            Some(dir) => {
                let path = dir.join(name);
                std::fs::read_to_string(&path).map_err(|e| anyhow!("{}: cannot read shader: {e}", path.display()))
            }
            None => embedded()
                .find(|(n, _)| *n == name)
                .map(|(_, s)| s.to_string())
                .ok_or_else(|| anyhow!("{name}: no such embedded shader")),
        }
    }

    /// The newest modification time of the files `name` is built from, for reload checks.
    pub fn modified(&self, name: &str) -> Option<std::time::SystemTime> {
        let dir = self.dir.as_ref()?;
        let files: Vec<(String, bool)> =
            Composition::all().filter_map(|c| self.compose_with_files(name, c).ok()).flat_map(|(_, f)| f).collect();
        files.iter().filter_map(|(f, _)| std::fs::metadata(dir.join(f)).ok()?.modified().ok()).max()
    }

    /// `name` with every `#include` replaced by the included file (each file at most once),
    /// its slots filled by the default composition.
    pub fn compose(&self, name: &str) -> Result<String> {
        self.compose_with(name, Composition::default())
    }

    /// [`compose`](Self::compose) with the slots filled by `composition`.
    pub fn compose_with(&self, name: &str, composition: Composition) -> Result<String> {
        Ok(self.compose_with_files(name, composition)?.0)
    }

    /// The composed text and the files it was made of, in the order they were first met; the
    /// files that filled a slot are marked `true`.
    fn compose_with_files(&self, name: &str, composition: Composition) -> Result<(String, Vec<(String, bool)>)> {
        let mut seen = HashSet::new();
        let mut files = Vec::new();
        let mut out = String::new();
        self.append((name, false), composition, 0, &mut seen, &mut files, &mut out)?;
        Ok((out, files))
    }

    fn append(
        &self,
        (name, slot): (&str, bool),
        composition: Composition,
        depth: usize,
        seen: &mut HashSet<String>,
        files: &mut Vec<(String, bool)>,
        out: &mut String,
    ) -> Result<()> {
        if !seen.insert(name.to_string()) {
            return Ok(());
        }
        files.push((name.to_string(), slot));
        let text = self.read(name)?;
        for (i, line) in text.lines().enumerate() {
            if self.without_main_pass_requests && line.trim_end().ends_with(MAIN_PASS_REQUESTS) {
                continue;
            }
            let Some(rest) = line.trim().strip_prefix("#include") else {
                out.push_str(line);
                out.push('\n');
                continue;
            };
            let rest = rest.trim();
            let target = match rest.strip_prefix('<').and_then(|r| r.strip_suffix('>')) {
                Some(slot) => (
                    composition.slot_file(slot).ok_or_else(|| {
                        anyhow!("{name}:{}: no slot <{slot}> (there are <material> and <lighting>)", i + 1)
                    })?,
                    true,
                ),
                None => {
                    let target = rest.trim_matches('"');
                    if target.is_empty() || Path::new(target).components().count() != 1 {
                        bail!("{name}:{}: bad #include line: {line}", i + 1);
                    }
                    (target, false)
                }
            };
            if depth >= MAX_INCLUDE_DEPTH {
                bail!("{name}:{}: #include nested deeper than {MAX_INCLUDE_DEPTH} files", i + 1);
            }
            self.append(target, composition, depth + 1, seen, files, out)?;
        }
        Ok(())
    }

    /// Composes and validates `name` with naga, so a broken edit is reported as text instead of
    /// becoming a wgpu validation error.
    pub fn load_validated(&self, name: &str) -> Result<String> {
        self.load_composed(name, Composition::default())
    }

    /// [`load_validated`](Self::load_validated) with the slots filled by `composition`; a
    /// material module or lighting model that lacks a function of its interface (or has it
    /// with another signature) is refused here, naming the file.
    pub fn load_composed(&self, name: &str, composition: Composition) -> Result<String> {
        let (source, files) = self.compose_with_files(name, composition)?;
        let module = validate_wgsl(name, &source)?;
        let lighting = super::lighting::LightingInfo::of(composition.lighting).file;
        for (file, functions) in [
            (composition.material.file(), super::gpu_interface::MATERIAL_FUNCTIONS),
            (lighting, super::gpu_interface::LIGHTING_FUNCTIONS),
        ] {
            if files.iter().any(|(f, slot)| *slot && f == file) {
                super::gpu_interface::check_functions(&module, functions).map_err(|e| anyhow!("{file}: {e}"))?;
            }
        }
        if self.dir.is_some() || self.memory.is_some() {
            self.check_entry_points(name, composition, &module)?;
        }
        Ok(source)
    }

    /// A shader read from a folder must keep the entry points of its built-in copy, which the
    /// pipelines name: valid WGSL without one (an emptied file, an include cycle that leaves
    /// only helpers) would otherwise fail later, as wgpu errors at pipeline creation.
    fn check_entry_points(&self, name: &str, composition: Composition, module: &naga::Module) -> Result<()> {
        let Ok((builtin, _)) = ShaderSource::default().compose_with_files(name, composition) else {
            return Ok(());
        };
        let Ok(builtin) = naga::front::wgsl::parse_str(&builtin) else {
            return Ok(());
        };
        let missing: Vec<&str> = builtin
            .entry_points
            .iter()
            .filter(|e| !module.entry_points.iter().any(|m| m.name == e.name && m.stage == e.stage))
            .map(|e| e.name.as_str())
            .collect();
        if !missing.is_empty() {
            let file = self.dir.as_ref().map_or_else(|| name.to_string(), |d| d.join(name).display().to_string());
            bail!("{file}: no entry point {} (tessera's pipelines need it)", missing.join(", "));
        }
        Ok(())
    }
}

/// Parses and validates WGSL with naga, with all capabilities wgpu may grant.
pub fn validate_wgsl(name: &str, source: &str) -> Result<naga::Module> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| anyhow!("{name}: {}", e.emit_to_string(source)))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| anyhow!("{name}: {}", e.emit_to_string(source)))?;
    Ok(module)
}

/// The probes' trilinear sampler (`probed` in material_direct.wgsl) replaced by the
/// material's. GL's shader translation pairs each texture with one sampler, and refuses a
/// module whose textures meet two; the probes serve only the visibility buffer's shading,
/// which GL does not have, so on GL the replaced lookup is never reached.
pub fn one_sampler_per_texture(source: String) -> String {
    source.replace(PROBE_TAP, &PROBE_TAP.replace("probe_sampler", "material_sampler"))
}

/// The probes' lookup, as material_direct.wgsl writes it.
pub const PROBE_TAP: &str = "textureSampleLevel(map, probe_sampler,";

#[cfg(test)]
mod tests {
    use super::*;

    /// Without the main pass's page requests (an adapter that cannot write storage from
    /// fragments or force early depth tests), every surface shader still validates with
    /// neither capability; with them, the same validation refuses it.
    #[test]
    fn without_main_pass_requests_the_shaders_need_neither_capability() {
        let caps = naga::valid::Capabilities::all() - naga::valid::Capabilities::EARLY_DEPTH_TEST;
        let validate = |text: &str| {
            let module = naga::front::wgsl::parse_str(text).expect("parses");
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps).validate(&module).is_ok()
        };
        let virtual_ = Composition { material: MaterialVariant::Virtual, ..Default::default() };
        for detail in SurfaceDetail::ALL {
            let file = crate::render::pipelines::techniques::info(detail).file;
            let with = ShaderSource::default().compose_with(file, virtual_).unwrap();
            let without = ShaderSource::default().with_main_pass_requests(false).compose_with(file, virtual_).unwrap();
            assert!(with.contains("page_requests[") && !validate(&with), "{file}: needs early depth tests");
            assert!(!without.contains(MAIN_PASS_REQUESTS) && !without.contains("page_requests["), "{file}");
            assert!(validate(&without), "{file} without the main pass's requests");
        }
    }

    /// GL's sources lose the probes' own sampler: the lookup it replaces is in every direct
    /// technique's source once, and the result still validates.
    #[test]
    fn on_gl_the_probes_take_the_material_sampler() {
        let direct = Composition { material: MaterialVariant::Direct, ..Default::default() };
        for detail in SurfaceDetail::ALL {
            let file = crate::render::pipelines::techniques::info(detail).file;
            let text = ShaderSource::default().load_composed(file, direct).unwrap();
            assert_eq!(text.matches(PROBE_TAP).count(), 1, "{file}");
            let gl = one_sampler_per_texture(text);
            assert!(!gl.contains(PROBE_TAP) && gl.matches("probe_sampler").count() == 1, "{file}: {PROBE_TAP}");
            validate_wgsl(file, &gl).unwrap();
        }
    }

    #[test]
    fn every_entry_shader_composes_and_validates() {
        let src = ShaderSource::default();
        for name in entry_shaders() {
            let text = src.load_validated(name).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(!text.contains("#include"));
        }
        for name in material_shaders() {
            let virtual_ = Composition { material: MaterialVariant::Virtual, ..Default::default() };
            let text = src.load_composed(name, virtual_).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(text.contains("fn fs_feedback") && !text.contains("var height_atlas"), "{name}");
        }
    }

    #[test]
    fn every_wgsl_file_on_disk_is_embedded_and_reached_from_an_entry_point() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let on_disk = src_files(&dir);
        let embedded: Vec<String> = embedded().map(|(n, _)| n.to_string()).collect();
        assert_eq!(on_disk, {
            let mut e = embedded.clone();
            e.sort();
            e
        });
        let src = ShaderSource::from_dir(&dir);
        let mut reached = HashSet::new();
        for name in entry_shaders() {
            for c in Composition::all() {
                reached.extend(src.compose_with_files(name, c).unwrap().1.into_iter().map(|(f, _)| f));
            }
        }
        for f in &on_disk {
            assert!(reached.contains(f), "{f} is neither an entry point nor included by one");
        }
    }

    /// The WGSL files under `dir` and its folders, by their paths under it.
    fn src_files(dir: &Path) -> Vec<String> {
        fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) {
            for e in std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()) {
                let name = format!("{prefix}{}", e.file_name().to_string_lossy());
                if e.path().is_dir() {
                    walk(&e.path(), &format!("{name}/"), out);
                } else if name.ends_with(".wgsl") {
                    out.push(name);
                }
            }
        }
        let mut v = Vec::new();
        walk(dir, "", &mut v);
        v.sort();
        v
    }

    #[test]
    fn files_in_memory_compose_as_a_folder_does() {
        let files =
            |list: &[(&str, &str)]| ShaderSource::from_memory(list.iter().map(|(n, t)| (n.to_string(), t.to_string())));
        // A cycle resolves: each file once, where it is first included.
        let src = files(&[
            ("a.wgsl", "#include \"b.wgsl\"\nfn a() {}\n"),
            ("b.wgsl", "#include \"a.wgsl\"\n#include \"b.wgsl\"\nfn b() {}\n"),
        ]);
        assert_eq!(src.compose("a.wgsl").unwrap(), "fn b() {}\nfn a() {}\n");
        assert!(src.modified("a.wgsl").is_none());
        let err = format!("{:#}", files(&[("a.wgsl", "#include \"gone.wgsl\"\n")]).compose("a.wgsl").unwrap_err());
        assert!(err.contains("gone.wgsl") && err.contains("cannot read shader"), "{err}");
        // A chain of distinct files deeper than the cap is an error, not a stack overflow.
        let chain = |n: usize| {
            ShaderSource::from_memory((0..=n).map(|i| {
                let text = if i < n { format!("#include \"f{}.wgsl\"\n", i + 1) } else { String::new() };
                (format!("f{i}.wgsl"), text)
            }))
        };
        assert!(chain(MAX_INCLUDE_DEPTH).compose("f0.wgsl").is_ok());
        let err = format!("{:#}", chain(MAX_INCLUDE_DEPTH + 1).compose("f0.wgsl").unwrap_err());
        assert!(err.contains("deeper than 64"), "{err}");
    }

    #[test]
    fn includes_resolve_once_and_bad_ones_fail() {
        let dir = std::env::temp_dir().join(format!("tessera-shaders-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.wgsl"), "#include \"b.wgsl\"\n#include \"b.wgsl\"\nfn a() {}\n").unwrap();
        std::fs::write(dir.join("b.wgsl"), "fn b() {}\n").unwrap();
        std::fs::write(dir.join("c.wgsl"), "#include \"../x.wgsl\"\n").unwrap();
        std::fs::write(dir.join("d.wgsl"), "fn d() -> f32 { return 1u; }\n").unwrap();
        let src = ShaderSource::from_dir(&dir);
        assert_eq!(src.compose("a.wgsl").unwrap(), "fn b() {}\nfn a() {}\n");
        assert!(src.compose("c.wgsl").is_err());
        assert!(src.compose("missing.wgsl").is_err());
        let err = format!("{:#}", src.load_validated("d.wgsl").unwrap_err());
        assert!(err.contains("d.wgsl"), "{err}");
    }

    #[test]
    fn slots_are_filled_by_the_composition_and_unknown_ones_refused() {
        let files =
            |list: &[(&str, &str)]| ShaderSource::from_memory(list.iter().map(|(n, t)| (n.to_string(), t.to_string())));
        let src = files(&[
            ("a.wgsl", "#include <material>\n#include <lighting>\n"),
            ("material_direct.wgsl", "fn direct() {}\n"),
            ("material_vt.wgsl", "fn virtual_() {}\n"),
            ("lighting/blinn_phong.wgsl", "fn lit() {}\n"),
        ]);
        let virtual_ = Composition { material: MaterialVariant::Virtual, ..Default::default() };
        assert_eq!(src.compose("a.wgsl").unwrap(), "fn direct() {}\nfn lit() {}\n");
        assert_eq!(src.compose_with("a.wgsl", virtual_).unwrap(), "fn virtual_() {}\nfn lit() {}\n");
        // A material module named as a file is that file, not a slot.
        let named =
            files(&[("a.wgsl", "#include \"material_direct.wgsl\"\n"), ("material_direct.wgsl", "fn d() {}\n")]);
        assert_eq!(named.compose_with("a.wgsl", virtual_).unwrap(), "fn d() {}\n");
        let e = format!("{:#}", files(&[("a.wgsl", "#include <shadow>\n")]).compose("a.wgsl").unwrap_err());
        assert!(e.contains("a.wgsl:1") && e.contains("no slot <shadow>"), "{e}");
    }

    #[test]
    fn a_folder_shader_must_keep_the_built_in_entry_points() {
        // Valid WGSL, but the pipelines would find no `build_pattern` in it (wgpu errors).
        let src = ShaderSource::from_memory([
            ("tess_pattern.wgsl".to_string(), "#include \"a.wgsl\"\n".to_string()),
            ("a.wgsl".to_string(), "#include \"tess_pattern.wgsl\"\nfn a() {}\n".to_string()),
        ]);
        let err = format!("{:#}", src.load_validated("tess_pattern.wgsl").unwrap_err());
        assert!(err.contains("tess_pattern.wgsl") && err.contains("no entry point build_pattern"), "{err}");
        // The built-in files themselves, read as a folder, pass.
        let real = ShaderSource::from_memory(embedded().map(|(n, t)| (n.to_string(), t.to_string())));
        for name in entry_shaders() {
            for c in Composition::all() {
                real.load_composed(name, c).unwrap_or_else(|e| panic!("{name}: {e:#}"));
            }
        }
    }
}

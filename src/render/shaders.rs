//! WGSL sources: shared files are written once and pulled into each entry shader with
//! `#include "file.wgsl"`, resolved here before naga sees them. Sources are compiled into the
//! binary; with a shader folder set (`--shader-dir`), they are read from disk instead so that
//! edits reload while the viewer runs.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

/// Every WGSL file, by file name, as compiled in.
pub const EMBEDDED: &[(&str, &str)] = &[
    ("displace.wgsl", include_str!("../../shaders/displace.wgsl")),
    ("frame.wgsl", include_str!("../../shaders/frame.wgsl")),
    ("lighting.wgsl", include_str!("../../shaders/lighting.wgsl")),
    ("material_direct.wgsl", include_str!("../../shaders/material_direct.wgsl")),
    ("material_vt.wgsl", include_str!("../../shaders/material_vt.wgsl")),
    ("raw.wgsl", include_str!("../../shaders/raw.wgsl")),
    ("surface.wgsl", include_str!("../../shaders/surface.wgsl")),
    ("tess_common.wgsl", include_str!("../../shaders/tess_common.wgsl")),
    ("tess_pattern.wgsl", include_str!("../../shaders/tess_pattern.wgsl")),
    ("varyings.wgsl", include_str!("../../shaders/varyings.wgsl")),
];

/// The files that are shaders in their own right (the rest are only included).
pub const ENTRY_POINTS: &[&str] = &["surface.wgsl", "displace.wgsl", "tess_pattern.wgsl", "raw.wgsl"];

/// Which material module a surface shader is composed with: the same entry shader reads its
/// maps as textures or through the virtual texture, because both modules give one set of
/// functions (`material_texels`, `height_cross`, `height_exact`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MaterialVariant {
    Direct,
    Virtual,
}

impl MaterialVariant {
    pub const ALL: [MaterialVariant; 2] = [MaterialVariant::Direct, MaterialVariant::Virtual];
    const DIRECT_FILE: &str = "material_direct.wgsl";

    fn file(self) -> &'static str {
        match self {
            MaterialVariant::Direct => Self::DIRECT_FILE,
            MaterialVariant::Virtual => "material_vt.wgsl",
        }
    }
}

/// The entry shaders that include a material module, and so exist in both variants.
pub const MATERIAL_SHADERS: &[&str] = &["surface.wgsl", "displace.wgsl"];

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
}

impl ShaderSource {
    pub fn from_dir(dir: impl Into<PathBuf>) -> Self {
        Self { dir: Some(dir.into()), memory: None }
    }

    /// A shader folder's files given in memory, as (file name, text): what `--shader-dir`
    /// reads, composed and validated by the same code. A name given twice takes its first text.
    pub fn from_memory(files: impl IntoIterator<Item = (String, String)>) -> Self {
        Self { dir: None, memory: Some(std::sync::Arc::new(files.into_iter().collect())) }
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
            None => EMBEDDED
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, s)| s.to_string())
                .ok_or_else(|| anyhow!("{name}: no such embedded shader")),
        }
    }

    /// The newest modification time of the files `name` is built from, for reload checks.
    pub fn modified(&self, name: &str) -> Option<std::time::SystemTime> {
        let dir = self.dir.as_ref()?;
        let files: Vec<String> = MaterialVariant::ALL
            .iter()
            .filter_map(|v| self.compose_with_files(name, *v).ok())
            .flat_map(|(_, f)| f)
            .collect();
        files.iter().filter_map(|f| std::fs::metadata(dir.join(f)).ok()?.modified().ok()).max()
    }

    /// `name` with every `#include` replaced by the included file (each file at most once).
    pub fn compose(&self, name: &str) -> Result<String> {
        Ok(self.compose_with_files(name, MaterialVariant::Direct)?.0)
    }

    fn compose_with_files(&self, name: &str, variant: MaterialVariant) -> Result<(String, Vec<String>)> {
        let mut seen = HashSet::new();
        let mut files = Vec::new();
        let mut out = String::new();
        self.append(name, variant, 0, &mut seen, &mut files, &mut out)?;
        Ok((out, files))
    }

    fn append(
        &self,
        name: &str,
        variant: MaterialVariant,
        depth: usize,
        seen: &mut HashSet<String>,
        files: &mut Vec<String>,
        out: &mut String,
    ) -> Result<()> {
        let name = if name == MaterialVariant::DIRECT_FILE { variant.file() } else { name };
        if !seen.insert(name.to_string()) {
            return Ok(());
        }
        files.push(name.to_string());
        let text = self.read(name)?;
        for (i, line) in text.lines().enumerate() {
            match line.trim().strip_prefix("#include") {
                Some(rest) => {
                    let target = rest.trim().trim_matches('"');
                    if target.is_empty() || Path::new(target).components().count() != 1 {
                        bail!("{name}:{}: bad #include line: {line}", i + 1);
                    }
                    if depth >= MAX_INCLUDE_DEPTH {
                        bail!("{name}:{}: #include nested deeper than {MAX_INCLUDE_DEPTH} files", i + 1);
                    }
                    self.append(target, variant, depth + 1, seen, files, out)?;
                }
                None => {
                    out.push_str(line);
                    out.push('\n');
                }
            }
        }
        Ok(())
    }

    /// Composes and validates `name` with naga, so a broken edit is reported as text instead of
    /// becoming a wgpu validation error.
    pub fn load_validated(&self, name: &str) -> Result<String> {
        self.load_variant(name, MaterialVariant::Direct)
    }

    /// [`load_validated`](Self::load_validated) with the material module of `variant`.
    pub fn load_variant(&self, name: &str, variant: MaterialVariant) -> Result<String> {
        let source = self.compose_with_files(name, variant)?.0;
        let module = validate_wgsl(name, &source)?;
        if self.dir.is_some() || self.memory.is_some() {
            self.check_entry_points(name, variant, &module)?;
        }
        Ok(source)
    }

    /// A shader read from a folder must keep the entry points of its built-in copy, which the
    /// pipelines name: valid WGSL without one (an emptied file, an include cycle that leaves
    /// only helpers) would otherwise fail later, as wgpu errors at pipeline creation.
    fn check_entry_points(&self, name: &str, variant: MaterialVariant, module: &naga::Module) -> Result<()> {
        let Ok((builtin, _)) = ShaderSource::default().compose_with_files(name, variant) else {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_shader_composes_and_validates() {
        let src = ShaderSource::default();
        for name in ENTRY_POINTS {
            let text = src.load_validated(name).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(!text.contains("#include"));
        }
        for name in MATERIAL_SHADERS {
            let text = src.load_variant(name, MaterialVariant::Virtual).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(text.contains("fn fs_feedback") && !text.contains("var height_atlas"), "{name}");
        }
    }

    #[test]
    fn every_wgsl_file_on_disk_is_embedded_and_reached_from_an_entry_point() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let on_disk = src_files(&dir);
        let embedded: Vec<String> = EMBEDDED.iter().map(|(n, _)| n.to_string()).collect();
        assert_eq!(on_disk, {
            let mut e = embedded.clone();
            e.sort();
            e
        });
        let src = ShaderSource::from_dir(&dir);
        let mut reached = HashSet::new();
        for name in ENTRY_POINTS {
            for v in MaterialVariant::ALL {
                reached.extend(src.compose_with_files(name, v).unwrap().1);
            }
        }
        for f in &on_disk {
            assert!(reached.contains(f), "{f} is neither an entry point nor included by one");
        }
    }

    fn src_files(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl"))
            .collect();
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
    fn a_folder_shader_must_keep_the_built_in_entry_points() {
        // Valid WGSL, but the pipelines would find no `build_pattern` in it (wgpu errors).
        let src = ShaderSource::from_memory([
            ("tess_pattern.wgsl".to_string(), "#include \"a.wgsl\"\n".to_string()),
            ("a.wgsl".to_string(), "#include \"tess_pattern.wgsl\"\nfn a() {}\n".to_string()),
        ]);
        let err = format!("{:#}", src.load_validated("tess_pattern.wgsl").unwrap_err());
        assert!(err.contains("tess_pattern.wgsl") && err.contains("no entry point build_pattern"), "{err}");
        // The built-in files themselves, read as a folder, pass.
        let real = ShaderSource::from_memory(EMBEDDED.iter().map(|(n, t)| (n.to_string(), t.to_string())));
        for name in ENTRY_POINTS {
            for v in MaterialVariant::ALL {
                real.load_variant(name, v).unwrap_or_else(|e| panic!("{name}: {e:#}"));
            }
        }
    }
}

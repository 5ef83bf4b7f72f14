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

#[derive(Clone, Debug, Default)]
pub struct ShaderSource {
    /// `None`: the embedded sources.
    pub dir: Option<PathBuf>,
}

impl ShaderSource {
    pub fn from_dir(dir: impl Into<PathBuf>) -> Self {
        Self { dir: Some(dir.into()) }
    }

    fn read(&self, name: &str) -> Result<String> {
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
        self.append(name, variant, &mut seen, &mut files, &mut out)?;
        Ok((out, files))
    }

    fn append(
        &self,
        name: &str,
        variant: MaterialVariant,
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
                    self.append(target, variant, seen, files, out)?;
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
        validate_wgsl(name, &source)?;
        Ok(source)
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
}

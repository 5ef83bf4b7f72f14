//! The bundled models and materials: where they live, and the procedural generators that
//! wrote them (`tessera gen-assets` writes them again).

pub mod big_image;
pub mod materials;
pub mod models;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The folder holding `models/` and `materials/`: `$TESSERA_ASSETS` if set, else `assets/`
/// beside the running executable's project, else the source tree's `assets/`.
pub fn assets_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("TESSERA_ASSETS") {
        return PathBuf::from(dir);
    }
    let here = PathBuf::from("assets");
    if here.join("models").is_dir() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// The names of the folders under `assets/materials/`.
pub fn bundled_material_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(assets_dir().join("materials"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().is_dir())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Writes the bundled models and materials into `out`, refusing to replace existing files
/// unless `force` is set.
pub fn generate_all(out: &Path, size: u32, force: bool) -> Result<Vec<PathBuf>> {
    let mut planned: Vec<PathBuf> =
        models::BuiltinModel::ALL.iter().map(|m| out.join("models").join(format!("{}.obj", m.name()))).collect();
    for m in materials::BuiltinMaterial::ALL {
        for map in ["color", "normal", "specular", "height"] {
            planned.push(out.join("materials").join(m.name()).join(format!("{map}.png")));
        }
    }
    if !force {
        let existing: Vec<String> = planned.iter().filter(|p| p.exists()).map(|p| p.display().to_string()).collect();
        if !existing.is_empty() {
            bail!("{} already exists ({} files in all); pass --force to overwrite", existing[0], existing.len());
        }
    }
    std::fs::create_dir_all(out.join("models")).with_context(|| format!("{}: cannot create folder", out.display()))?;
    for m in models::BuiltinModel::ALL {
        let path = out.join("models").join(format!("{}.obj", m.name()));
        std::fs::write(&path, m.obj_text()).with_context(|| format!("{}: cannot write", path.display()))?;
        log::info!("wrote {} ({} triangles)", path.display(), m.triangle_count());
    }
    for m in materials::BuiltinMaterial::ALL {
        let dir = out.join("materials").join(m.name());
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create folder", dir.display()))?;
        let maps = materials::generate(m, size);
        materials::write_material_dir(&dir, &maps)
            .with_context(|| format!("{}: cannot write material", dir.display()))?;
        log::info!("wrote {} ({size}×{size})", dir.display());
    }
    Ok(planned)
}

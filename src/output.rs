//! Files tessera writes: nothing a user made is overwritten without `--force`, and an output
//! that cannot be written is refused before any work is done.

use std::path::Path;

use anyhow::{Result, bail};

/// Fails if `path` exists and `force` is off: nothing a user made is overwritten silently.
pub fn refuse_overwrite(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        bail!("{}: already exists; pass --force to overwrite it", path.display());
    }
    Ok(())
}

/// Fails when `path` names a folder or lies in a folder that does not exist: checked before
/// the scene loads and the GPU starts, so such an output is refused at once, not after the frame.
pub fn check_output_path(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{}: a folder, not a file to write", path.display());
    }
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !folder.is_dir() {
        bail!("{}: cannot write there: the folder {} does not exist", path.display(), folder.display());
    }
    Ok(())
}

//! The working copy of the shaders that the soak's broken edit lands in.

use super::*;

/// A temporary copy of the shaders for the broken edit, removed when dropped. Its files get
/// modification times an hour back, the broken edit one a minute later and the restored file
/// one two minutes later, so the renderer's reload check sees each change whatever the file
/// system's clock resolution.
pub(super) struct ShaderCopy {
    pub(super) dir: PathBuf,
    pub(super) base_time: SystemTime,
}

impl ShaderCopy {
    pub(super) fn new(from: Option<&Path>) -> Result<Self> {
        let base_time = SystemTime::now() - Duration::from_secs(3600);
        let dir = (0u32..)
            .map(|i| std::env::temp_dir().join(format!("tessera-soak-{}-{i}", std::process::id())))
            .find(|d| !d.exists())
            .expect("a free folder name");
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create the shader copy", dir.display()))?;
        let copy = Self { dir, base_time };
        for (name, embedded) in embedded() {
            let text = match from {
                Some(src) => {
                    let path = src.join(name);
                    std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read shader", path.display()))?
                }
                None => embedded.to_string(),
            };
            copy.write(name, &text, base_time)?;
        }
        Ok(copy)
    }

    pub(super) fn write(&self, name: &str, text: &str, modified: SystemTime) -> Result<()> {
        let path = self.dir.join(name);
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).with_context(|| format!("{}: cannot create", folder.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
        std::fs::File::options()
            .write(true)
            .open(&path)
            .and_then(|f| f.set_modified(modified))
            .with_context(|| format!("{}: cannot set its modification time", path.display()))
    }

    pub(super) fn read(&self, name: &str) -> Result<String> {
        let path = self.dir.join(name);
        std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))
    }
}

impl Drop for ShaderCopy {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Whether naga refuses some entry shader the reload builds, in either material variant.
pub(super) fn sources_invalid(dir: &Path) -> bool {
    let src = ShaderSource::from_dir(dir);
    super::reloaded_entries().any(|e| Composition::all().any(|c| src.load_composed(e, c).is_err()))
}

//! What a path dropped on the window, or typed into the panel, loads: a model (`.obj`) replaces
//! the model, a material folder or page file (`.tvt`) replaces the material, an image replaces
//! the colour map. The scene it makes is loaded as the panel's choices are, so a path that fails
//! to load leaves the scene as it was.

use std::path::Path;

use anyhow::{Result, bail};

use crate::scene::material::MapOverrides;
use crate::scene::{ModelChoice, SceneSpec};

/// What a path replaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Replaced {
    Model,
    Material,
    ColorMap,
}

impl Replaced {
    pub fn label(self) -> &'static str {
        match self {
            Replaced::Model => "model",
            Replaced::Material => "material",
            Replaced::ColorMap => "colour map",
        }
    }
}

const IMAGES: [&str; 3] = ["png", "jpg", "jpeg"];

/// The scene `current` becomes with `path` in it, and what the path replaced; an error naming
/// the path where it is none of the things tessera loads.
pub fn scene_with_path(current: &SceneSpec, path: &Path) -> Result<(SceneSpec, Replaced)> {
    let text = path.display().to_string();
    if !path.exists() {
        bail!("{text}: no such file or folder");
    }
    if path.is_dir() {
        let spec = SceneSpec { material: Some(text), overrides: MapOverrides::default(), ..current.clone() };
        return Ok((spec, Replaced::Material));
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "obj" => Ok((SceneSpec { model: ModelChoice::File(path.to_path_buf()), ..current.clone() }, Replaced::Model)),
        // A glTF brings its own materials: drawn in them, not in the one worn before.
        "gltf" | "glb" => {
            let model = ModelChoice::File(path.to_path_buf());
            Ok((SceneSpec { model, material: None, overrides: MapOverrides::default() }, Replaced::Model))
        }
        "tvt" => {
            let spec = SceneSpec { material: Some(text), overrides: MapOverrides::default(), ..current.clone() };
            Ok((spec, Replaced::Material))
        }
        e if IMAGES.contains(&e) => {
            // A generated or paged material has no maps to replace one by one: the image goes
            // onto the default material instead.
            let own_maps = current
                .material
                .as_deref()
                .is_some_and(|m| crate::vt::Generated::parse(m).is_none() && !m.to_ascii_lowercase().ends_with(".tvt"));
            let material = if own_maps { current.material.clone() } else { None };
            let overrides = MapOverrides { color: Some(path.to_path_buf()), ..current.overrides.clone() };
            Ok((SceneSpec { material, overrides, ..current.clone() }, Replaced::ColorMap))
        }
        _ => bail!(
            "{text}: not a model (.obj, .gltf, .glb), a material folder, a page file (.tvt) or an image (.png, .jpg)"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tessera-drop-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn each_kind_of_path_replaces_its_part_of_the_scene() {
        let dir = temp("kinds");
        let current =
            SceneSpec { model: ModelChoice::parse("cube"), material: Some("bricks".into()), ..Default::default() };
        let obj = dir.join("Thing.OBJ");
        std::fs::write(&obj, "v 0 0 0\n").unwrap();
        let (spec, what) = scene_with_path(&current, &obj).unwrap();
        assert_eq!(
            (what, spec.model, spec.material.as_deref()),
            (Replaced::Model, ModelChoice::File(obj), Some("bricks"))
        );

        let glb = dir.join("Thing.glb");
        std::fs::write(&glb, b"x").unwrap();
        let (spec, what) = scene_with_path(&current, &glb).unwrap();
        assert_eq!((what, spec.model, spec.material), (Replaced::Model, ModelChoice::File(glb), None));

        let (spec, what) = scene_with_path(&current, &dir).unwrap();
        assert_eq!((what, spec.material), (Replaced::Material, Some(dir.display().to_string())));

        let tvt = dir.join("rock.tvt");
        std::fs::write(&tvt, b"x").unwrap();
        let (spec, what) = scene_with_path(&current, &tvt).unwrap();
        assert_eq!((what, spec.material), (Replaced::Material, Some(tvt.display().to_string())));

        let image = dir.join("photo.jpg");
        std::fs::write(&image, b"x").unwrap();
        let (spec, what) = scene_with_path(&current, &image).unwrap();
        assert_eq!(
            (what, spec.material.as_deref(), spec.overrides.color.as_deref()),
            (Replaced::ColorMap, Some("bricks"), Some(image.as_path()))
        );
        // On a generated material, the image goes onto the default one.
        let terrain = SceneSpec { material: Some("terrain".into()), ..current.clone() };
        assert_eq!(scene_with_path(&terrain, &image).unwrap().0.material, None);
    }

    #[test]
    fn other_paths_are_one_error_naming_them() {
        let dir = temp("errors");
        let current = SceneSpec::default();
        for (name, says) in
            [("model.fbx", "not a model"), ("notes.txt", "not a model"), ("missing.obj", "no such file")]
        {
            let path = dir.join(name);
            if name != "missing.obj" {
                std::fs::write(&path, b"x").unwrap();
            }
            let e = format!("{:#}", scene_with_path(&current, &path).unwrap_err());
            assert!(e.contains(name) && e.contains(says), "{name}: {e}");
        }
    }
}

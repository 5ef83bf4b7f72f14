//! What is drawn, as plain CPU data: camera, meshes, materials and their textures, light. No
//! wgpu in here, so all of it is unit-tested without a GPU.

pub mod camera;
pub mod gltf_model;
pub mod material;
pub mod mesh;
pub mod path;
pub mod texture_set;

use std::path::PathBuf;

use anyhow::Result;

use crate::assets::models::BuiltinModel;
use crate::surface_detail::SurfaceDetail;
use material::{DEFAULT_MATERIAL, MapOverrides, Material, MaterialSpec};
use mesh::Mesh;

/// The material the bundled sphere wears by default with virtual textures on.
pub const DEFAULT_SCENE_MATERIAL: &str = "procedural";
/// The material the bundled terrain (the default scene) wears by default with virtual textures on.
pub const DEFAULT_TERRAIN_MATERIAL: &str = "terrain";
/// The model of the default scene.
pub const DEFAULT_MODEL: BuiltinModel = BuiltinModel::Terrain;

/// Which model to load: a bundled one by name, or any OBJ or glTF file.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelChoice {
    Builtin(BuiltinModel),
    File(PathBuf),
}

impl ModelChoice {
    /// `cube`, `cylinder`, `sphere`, `terrain`, or a path to an OBJ or glTF file.
    pub fn parse(s: &str) -> Self {
        BuiltinModel::from_name(s).map_or_else(|| ModelChoice::File(PathBuf::from(s)), ModelChoice::Builtin)
    }

    pub fn path(&self) -> PathBuf {
        match self {
            ModelChoice::Builtin(m) => crate::assets::assets_dir().join("models").join(format!("{}.obj", m.name())),
            ModelChoice::File(p) => p.clone(),
        }
    }

    pub fn label(&self) -> String {
        match self {
            ModelChoice::Builtin(m) => m.name().to_string(),
            ModelChoice::File(p) => p.display().to_string(),
        }
    }

    /// Where the model is first seen from, and the point looked at: the terrain from above
    /// its near edge, looking across it; any other model as `Camera::default()` shows it.
    pub fn default_view(&self) -> (glam::Vec3, glam::Vec3) {
        match self {
            ModelChoice::Builtin(BuiltinModel::Terrain) => {
                (glam::Vec3::new(0.0, 0.42, 1.3), glam::Vec3::new(0.0, 0.0, -0.35))
            }
            _ => (camera::Camera::default().position, glam::Vec3::ZERO),
        }
    }

    pub fn default_camera(&self) -> camera::Camera {
        let (position, target) = self.default_view();
        camera::Camera::looking_at(position, target, camera::Camera::default().fov_y)
    }

    /// The surface-detail technique the model is shown with unless the user picks one: the
    /// terrain is displaced (what it is for), the rest normal-mapped.
    pub fn default_detail(&self) -> SurfaceDetail {
        match self {
            ModelChoice::Builtin(BuiltinModel::Terrain) => SurfaceDetail::Displacement,
            _ => SurfaceDetail::NormalMap,
        }
    }

    /// The displace ratio the model is shown with unless the user picks one, where it has its
    /// own (`None`: the settings' default): the terrain's material is made for the terrain's.
    pub fn own_displace_ratio(&self) -> Option<f32> {
        match self {
            ModelChoice::Builtin(BuiltinModel::Terrain) => Some(crate::vt::procedural_terrain::DISPLACE_RATIO),
            _ => None,
        }
    }

    /// The material the model wears by default where virtual textures are on (`None`: its MTL
    /// maps where they exist, bricks elsewhere): the generated materials show what virtual
    /// texturing is for, textures far larger than memory.
    pub fn default_virtual_material(&self) -> Option<&'static str> {
        match self {
            ModelChoice::Builtin(BuiltinModel::Terrain) => Some(DEFAULT_TERRAIN_MATERIAL),
            ModelChoice::Builtin(BuiltinModel::Sphere) => Some(DEFAULT_SCENE_MATERIAL),
            _ => None,
        }
    }
}

/// Everything that picks a scene, as the CLI and the panel state it.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSpec {
    pub model: ModelChoice,
    /// A bundled material name or a material folder; `None` uses the OBJ's MTL maps where they
    /// exist and the default material elsewhere.
    pub material: Option<String>,
    pub overrides: MapOverrides,
}

impl Default for SceneSpec {
    fn default() -> Self {
        Self { model: ModelChoice::Builtin(BuiltinModel::Sphere), material: None, overrides: MapOverrides::default() }
    }
}

impl SceneSpec {
    /// What a part wears where the model names no material of its own: the spec's material,
    /// else the default, with the single-map overrides.
    fn material_for_unnamed_parts(&self) -> Result<MaterialSpec> {
        Ok(MaterialSpec::resolve(self.material.as_deref().unwrap_or(DEFAULT_MATERIAL))?.with_overrides(&self.overrides))
    }
}

/// A loaded scene: one mesh and a material for each of its parts.
pub struct Scene {
    pub spec: SceneSpec,
    pub mesh: Mesh,
    pub materials: Vec<Material>,
    /// For each `mesh.parts[i]`, an index into `materials`.
    pub part_materials: Vec<usize>,
}

impl Scene {
    /// What the user should know about this scene: the mesh's warnings, then each material's.
    pub fn notes(&self) -> Vec<String> {
        let materials = self.materials.iter().flat_map(|m| m.notes.iter().map(move |n| format!("{}: {n}", m.name)));
        self.mesh.warnings.iter().cloned().chain(materials).collect()
    }

    pub fn load(spec: &SceneSpec) -> Result<Self> {
        let path = spec.model.path();
        if gltf_model::is_gltf(&path) {
            return Self::with_gltf(spec, &path);
        }
        Self::with_mesh(spec, Mesh::load(&path)?)
    }

    /// A glTF model's scene: each part wears its glTF material (with the spec's single-map
    /// overrides) and a part without one the default material; or, where the spec names a
    /// material, every part wears that.
    fn with_gltf(spec: &SceneSpec, path: &std::path::Path) -> Result<Self> {
        if spec.material.is_some() {
            return Self::with_mesh(spec, gltf_model::load(path, None)?.mesh);
        }
        let gltf_model::GltfModel { mesh, mut materials } = gltf_model::load(path, Some(&spec.overrides))?;
        let mut default = None;
        let mut part_materials = Vec::with_capacity(mesh.parts.len());
        for part in &mesh.parts {
            let index = match (part.material, default) {
                (Some(i), _) => i,
                (None, Some(d)) => d,
                (None, None) => {
                    materials.push(spec.material_for_unnamed_parts()?.load()?);
                    *default.insert(materials.len() - 1)
                }
            };
            part_materials.push(index);
        }
        Ok(Self { spec: spec.clone(), mesh, materials, part_materials })
    }

    /// The scene of `spec` around a mesh already loaded (the spec's model is not read again):
    /// each part gets its MTL material or the spec's, and every material is decoded.
    pub fn with_mesh(spec: &SceneSpec, mesh: Mesh) -> Result<Self> {
        let mut specs: Vec<MaterialSpec> = Vec::new();
        let mut part_materials = Vec::with_capacity(mesh.parts.len());
        let default_spec = || spec.material_for_unnamed_parts();
        for part in &mesh.parts {
            let wanted = match (&spec.material, part.material) {
                (None, Some(m)) => {
                    let mtl = &mesh.materials[m];
                    if mtl.color.is_some() {
                        MaterialSpec {
                            name: mtl.name.clone(),
                            color: mtl.color.clone(),
                            normal: mtl.normal.clone(),
                            specular: mtl.specular.clone(),
                            height: mtl.height.clone(),
                            roughness: mtl.roughness.clone(),
                            ..Default::default()
                        }
                        .with_overrides(&spec.overrides)
                    } else {
                        log::warn!(
                            "{}: material {} has no usable colour map; using the default material",
                            mesh.source.display(),
                            mtl.name
                        );
                        default_spec()?
                    }
                }
                _ => default_spec()?,
            };
            let index = match specs.iter().position(|s| *s == wanted) {
                Some(i) => i,
                None => {
                    specs.push(wanted);
                    specs.len() - 1
                }
            };
            part_materials.push(index);
        }
        let materials = specs.iter().map(MaterialSpec::load).collect::<Result<Vec<_>>>()?;
        Ok(Self { spec: spec.clone(), mesh, materials, part_materials })
    }
}

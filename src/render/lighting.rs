//! The lighting models. Each is one WGSL file under `shaders/lighting/` that offers
//! `gpu_interface::LIGHTING_FUNCTIONS` (naga checks it), and one line in [`MODELS`]; the
//! composer puts the file chosen by `RenderSettings::lighting` into the `<lighting>` slot.

use crate::settings::LightingModel;

/// A lighting model: what the command line and the panel call it, and its WGSL.
#[derive(Debug)]
pub struct LightingInfo {
    /// The name `--lighting` takes.
    pub name: &'static str,
    /// What the panel shows.
    pub label: &'static str,
    /// The file's path under the shader folder.
    pub file: &'static str,
    /// The file as compiled in.
    pub source: &'static str,
}

macro_rules! lighting_model {
    ($name:literal, $label:literal, $file:literal) => {
        LightingInfo {
            name: $name,
            label: $label,
            file: concat!("lighting/", $file),
            source: include_str!(concat!("../../shaders/lighting/", $file)),
        }
    };
}

/// Every lighting model; the first is the default. To add one, write its WGSL file and add
/// its line here.
#[rustfmt::skip]
pub const MODELS: &[LightingInfo] = &[
    lighting_model!("blinn-phong", "Blinn-Phong (thesis 6.5)", "blinn_phong.wgsl"),
];

impl LightingInfo {
    pub fn of(model: LightingModel) -> &'static LightingInfo {
        &MODELS[model.index()]
    }
}

/// Every lighting model, as settings hold them.
pub fn all() -> impl Iterator<Item = LightingModel> {
    (0..MODELS.len()).map(LightingModel::from_index)
}

/// The model `--lighting NAME` names.
pub fn by_name(name: &str) -> Option<LightingModel> {
    MODELS.iter().position(|m| m.name == name).map(LightingModel::from_index)
}

//! `tessera bench --adaptive`'s flatness report: what the flatness rule saves (`--tess-flatness`),
//! per model and material, and what it costs in FLIP.

use anyhow::Result;
use serde::Serialize;

use super::Bencher;
use crate::assets::models::BuiltinModel;
use crate::quality::flip_over_model;
use crate::render::materials::virtual_texture::VtConfig;
use crate::scene::{ModelChoice, Scene, SceneSpec};
use crate::settings::{RenderSettings, SurfaceDetail, TessMode};

#[derive(Serialize, Debug, Clone)]
pub struct FlatnessRow {
    pub model: String,
    pub material: String,
    /// Triangles the visible patches want, before the budget lowers their levels.
    pub wanted_without: u64,
    pub wanted_with: u64,
    /// Triangles drawn (the budget's 2²¹ at the most).
    pub triangles_without: u64,
    pub triangles_with: u64,
    /// Triangles wanted that the rule saves, as a share of those without it.
    pub saved: f64,
    pub patches_flat: u32,
    /// Mean FLIP over the model's pixels of the frame with the rule against the frame without.
    pub flip: f32,
}

/// Adaptive mode at its defaults with the flatness rule off and on, one frame each at the
/// model's own camera: the bundled image materials on the thesis' sphere and cylinder and on
/// the terrain (plain textures), and the terrain in its own material (through the virtual
/// texture, settled first).
pub(super) fn flatness(bench: &mut Bencher) -> Result<Vec<FlatnessRow>> {
    let mut rows = Vec::new();
    let cases = [
        (BuiltinModel::Sphere, "bricks"),
        (BuiltinModel::Sphere, "cobblestone"),
        (BuiltinModel::Cylinder, "bricks"),
        (BuiltinModel::Cylinder, "cobblestone"),
        (BuiltinModel::Terrain, "bricks"),
        (BuiltinModel::Terrain, "cobblestone"),
        (BuiltinModel::Terrain, crate::scene::DEFAULT_TERRAIN_MATERIAL),
    ];
    for (model, material) in cases {
        rows.push(flatness_row(bench, model, material)?);
    }
    Ok(rows)
}

fn flatness_row(bench: &mut Bencher, model: BuiltinModel, material: &str) -> Result<FlatnessRow> {
    let gpu = bench.gpu;
    let choice = ModelChoice::Builtin(model);
    let spec = SceneSpec { model: choice.clone(), material: Some(material.into()), ..Default::default() };
    let scene = Scene::load(&spec)?;
    let mut on =
        RenderSettings { detail: SurfaceDetail::Displacement, tess_mode: TessMode::Adaptive, ..Default::default() };
    on.displace_ratio = choice.own_displace_ratio().unwrap_or(on.displace_ratio);
    let off = RenderSettings { adaptive: crate::settings::AdaptiveTess { flatness: false, ..on.adaptive }, ..on };
    let camera = choice.default_camera();
    let virtual_only = scene.materials.iter().any(|m| m.virtual_only);
    let mut gpu_scene = if virtual_only {
        bench.renderer.upload_scene_virtual(gpu, &scene, VtConfig::default())?
    } else {
        bench.renderer.upload_scene(gpu, &scene)
    };
    let mut frame = |settings: &RenderSettings| {
        if virtual_only {
            bench.offscreen.settle(gpu, &mut bench.renderer, &mut gpu_scene, &camera, settings, 64)?;
        }
        bench.offscreen.render(gpu, &mut bench.renderer, &mut gpu_scene, &camera, settings)
    };
    let (image_off, stats_off) = frame(&off)?;
    let (image_on, stats_on) = frame(&on)?;
    let background = image_off.pixel(0, 0);
    let flat = stats_on.adaptive.map_or(0, |a| a.patches_flat);
    let wanted = |s: &crate::render::FrameStats| s.adaptive.map_or(s.triangles, |a| a.wanted);
    let (wanted_without, wanted_with) = (wanted(&stats_off), wanted(&stats_on));
    eprintln!("  flatness on {} in {material}: {wanted_without} → {wanted_with} triangles wanted", model.name());
    Ok(FlatnessRow {
        model: model.name().into(),
        material: scene.materials[0].name.clone(),
        wanted_without,
        wanted_with,
        triangles_without: stats_off.triangles,
        triangles_with: stats_on.triangles,
        saved: 1.0 - wanted_with as f64 / wanted_without.max(1) as f64,
        patches_flat: flat,
        flip: flip_over_model(&image_off, &image_on, background),
    })
}

/// The flatness table as Markdown.
pub fn markdown(flatness: &[FlatnessRow]) -> String {
    let mut out = String::from(
        "\nThe flatness rule (`--tess-flatness`), adaptive at the default target, one frame each way at the model's own camera; \
         triangles wanted before the budget lowers the levels, and drawn:\n\n\
         | model | material | wanted without | wanted with | saved | drawn without | drawn with | patches drawn flat | FLIP with against without |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in flatness {
        out += &format!(
            "| {} | {} | {} | {} | {:.1} % | {} | {} | {} | {:.4} |\n",
            r.model,
            r.material,
            r.wanted_without,
            r.wanted_with,
            r.saved * 100.0,
            r.triangles_without,
            r.triangles_with,
            r.patches_flat,
            r.flip
        );
    }
    out
}

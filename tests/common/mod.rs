//! Shared by the GPU tests: a headless renderer on the default adapter (lavapipe in CI),
//! reference-image comparison by FLIP, and a check that no wgpu error went unnoticed.
#![allow(dead_code)]

pub mod bracket;
pub mod cracks;
pub mod tess_cases;

use std::path::{Path, PathBuf};

use tessera::gpu::{GpuContext, ReadbackImage};
use tessera::render::{Offscreen, Renderer, RendererConfig};
use tessera::scene::camera::Camera;
use tessera::scene::{Scene, SceneSpec};
use tessera::settings::RenderSettings;

/// Frame tests render this small: lavapipe is a CPU rasteriser.
pub const W: u32 = 160;
pub const H: u32 = 120;
/// Set to 1 to rewrite the reference PNGs under tests/references/ from this machine's renders;
/// the tests that wrote them then fail, and under `CI` the variable is refused.
pub const UPDATE_ENV: &str = "TESSERA_UPDATE_REFERENCES";
/// A shader folder every harness renders with in place of the embedded shaders: how
/// `scripts/mutations.py` runs the tests against a mutated shader without a rebuild.
pub const SHADER_DIR_ENV: &str = "TESSERA_TEST_SHADER_DIR";

pub struct Harness {
    pub gpu: GpuContext,
    pub renderer: Renderer,
}

impl Harness {
    pub fn new() -> Self {
        Self::with_config(|_| {})
    }

    pub fn with_config(edit: impl FnOnce(&mut RendererConfig)) -> Self {
        Self::on(tessera::gpu::Backend::Auto, edit)
    }

    /// A harness on `backend`'s adapter.
    pub fn on(backend: tessera::gpu::Backend, edit: impl FnOnce(&mut RendererConfig)) -> Self {
        let gpu = GpuContext::headless_on(backend)
            .unwrap_or_else(|e| panic!("a GPU adapter on {backend} (install mesa-vulkan-drivers for lavapipe): {e}"));
        let mut config = RendererConfig::new(wgpu::TextureFormat::Rgba8UnormSrgb);
        if let Some(dir) = std::env::var_os(SHADER_DIR_ENV) {
            config.shaders = tessera::render::ShaderSource::from_dir(dir);
        }
        edit(&mut config);
        let renderer = Renderer::new(&gpu, config).expect("renderer");
        Self { gpu, renderer }
    }

    pub fn render(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        settings: &RenderSettings,
        w: u32,
        h: u32,
    ) -> ReadbackImage {
        let mut gpu_scene = self.renderer.upload_scene(&self.gpu, scene);
        let off = Offscreen::new(&self.gpu, &self.renderer, w, h);
        let (image, _) = off.render(&self.gpu, &mut self.renderer, &mut gpu_scene, camera, settings).expect("render");
        self.assert_no_errors();
        image
    }

    /// Renders through virtual textures once they settle; returns the image and the frames
    /// settling took, and leaves the scene's virtual textures for inspection in `vt`.
    #[allow(dead_code)]
    pub fn render_virtual(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        settings: &RenderSettings,
        size: (u32, u32),
        config: tessera::render::materials::virtual_texture::VtConfig,
    ) -> (ReadbackImage, u32, Vec<tessera::render::materials::virtual_texture::VtStats>) {
        let mut gpu_scene = self.renderer.upload_scene_virtual(&self.gpu, scene, config).expect("virtual scene");
        let off = Offscreen::new(&self.gpu, &self.renderer, size.0, size.1);
        let frames = off.settle(&self.gpu, &mut self.renderer, &mut gpu_scene, camera, settings, 64).expect("settle");
        let (image, _) = off.render(&self.gpu, &mut self.renderer, &mut gpu_scene, camera, settings).expect("render");
        self.assert_no_errors();
        (image, frames, gpu_scene.virtual_materials.iter().map(|m| m.stats()).collect())
    }

    pub fn render_spec(&mut self, spec: &SceneSpec, settings: &RenderSettings) -> ReadbackImage {
        let scene = Scene::load(spec).expect("scene");
        self.render(&scene, &Camera::default(), settings, W, H)
    }

    /// Every GPU test ends here: any validation, out-of-memory or internal error fails it.
    pub fn assert_no_errors(&self) {
        let errors = self.gpu.take_errors();
        assert!(errors.is_empty(), "wgpu errors: {errors:#?}");
    }
}

/// Mean FLIP error over the pixels where `mask` is set.
pub fn flip_mean_masked(reference: &ReadbackImage, test: &ReadbackImage, mask: &[bool]) -> f64 {
    f64::from(tessera::quality::flip_mean_masked(reference, test, mask))
}

pub fn output_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn save(img: &ReadbackImage, path: &Path) {
    img.to_image().save(path).unwrap();
}

pub fn load_png(path: &Path) -> ReadbackImage {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8();
    ReadbackImage { width: img.width(), height: img.height(), rgba: img.into_raw() }
}

/// `tests/references/NAME.png`.
pub fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references").join(format!("{name}.png"))
}

/// The mean FLIP over the model's pixels (those that differ from `background` in either
/// image: the background is the same in both and would dilute the mean) of each `(name,
/// image)` against `tests/references/NAME.png`, for a bracket to judge. Renders are kept under
/// the target folder for a look. With `TESSERA_UPDATE_REFERENCES=1` the references are
/// rewritten and the test then fails, so a run that only rewrote references never passes;
/// under `CI` that is refused.
pub fn reference_errors(cases: &[(String, ReadbackImage)], background: [u8; 4]) -> Vec<(String, f64)> {
    for (name, img) in cases {
        save(img, &output_dir().join(format!("{name}.png")));
    }
    if std::env::var(UPDATE_ENV).is_ok_and(|v| v == "1") {
        assert!(
            std::env::var_os("CI").is_none(),
            "{UPDATE_ENV}=1 is refused under CI: references are reviewed and committed by hand"
        );
        for (name, img) in cases {
            save(img, &reference_path(name));
        }
        let names: Vec<&str> = cases.iter().map(|(n, _)| n.as_str()).collect();
        panic!("rewrote references {names:?}: review them, then run again without {UPDATE_ENV}");
    }
    let error = |(name, img): &(String, ReadbackImage)| {
        let reference = reference_path(name);
        assert!(reference.exists(), "{}: no reference; run with {UPDATE_ENV}=1 to create it", reference.display());
        (name.clone(), flip_over_model(&load_png(&reference), img, background))
    };
    cases.iter().map(error).collect()
}

/// Mean FLIP over the pixels that differ from `background` in either image.
pub fn flip_over_model(reference: &ReadbackImage, test: &ReadbackImage, background: [u8; 4]) -> f64 {
    assert!(
        reference.covered(background).iter().any(|m| *m) || test.covered(background).iter().any(|m| *m),
        "neither image shows the model"
    );
    f64::from(tessera::quality::flip_over_model(reference, test, background))
}

/// Pixels that differ from the clear colour.
pub fn covered(img: &ReadbackImage, background: [u8; 4]) -> Vec<bool> {
    img.covered(background)
}

/// The clear colour as it reads back from an sRGB target.
pub fn background(h: &mut Harness, settings: &RenderSettings) -> [u8; 4] {
    let scene = Scene::load(&SceneSpec::default()).unwrap();
    // A camera looking away from the model sees only the clear colour.
    let camera = Camera::looking_at(glam::Vec3::new(0.0, 0.0, 5.0), glam::Vec3::new(0.0, 0.0, 10.0), 0.5);
    h.render(&scene, &camera, settings, 8, 8).pixel(4, 4)
}

/// The embedded shaders with one edit, for a negative control's broken picture: `from`, which
/// must occur exactly once in `file`, replaced by `to`.
pub fn shaders_with_edit(file: &str, from: &str, to: &str) -> tessera::render::ShaderSource {
    shaders_with_edits(file, &[(from, to)])
}

/// The embedded shaders with several edits of one file, each as [`shaders_with_edit`] makes it.
pub fn shaders_with_edits(file: &str, edits: &[(&str, &str)]) -> tessera::render::ShaderSource {
    let files = tessera::render::pipelines::shaders::embedded().map(|(name, text)| {
        if name != file {
            return (name.to_string(), text.to_string());
        }
        let mut text = text.to_string();
        for (from, to) in edits {
            assert_eq!(text.matches(from).count(), 1, "{file}: the edit's text must occur once: {from}");
            text = text.replace(from, to);
        }
        (name.to_string(), text)
    });
    let files: Vec<_> = files.collect();
    assert!(files.iter().any(|(name, _)| name == file), "no shader {file}");
    tessera::render::ShaderSource::from_memory(files)
}

/// The virtual texture's trilinear lookup one mip coarser than its footprint asks: a broken
/// picture for the tests that hold the virtual texture to direct textures.
pub fn one_mip_too_coarse() -> tessera::render::ShaderSource {
    shaders_with_edit("material_vt.wgsl", "let m = clamp(g.lod, 0.0, last);", "let m = clamp(g.lod + 1.0, 0.0, last);")
}

/// Pixels where two frames differ.
pub fn differing_pixels(a: &ReadbackImage, b: &ReadbackImage) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height), "image sizes differ");
    a.rgba.chunks_exact(4).zip(b.rgba.chunks_exact(4)).filter(|(p, q)| p != q).count() as f64
}

//! An offscreen colour target and the headless frame driver on top of it: frames drawn,
//! waited for and read back, for `tessera render`, the benchmark, the soak, screenshots and
//! the tests.

use anyhow::Result;

use super::Renderer;
use super::record::compare::Split;
use super::record::frame::{Frame, FrameExtras};
use super::record::gpu_scene::GpuScene;
use super::record::stats::FrameStats;
use super::record::targets::{FrameTargets, check_frame_size};
use crate::gpu::{GpuContext, ReadbackImage, read_texture_rgba8};
use crate::scene::camera::Camera;
use crate::settings::RenderSettings;

/// A colour texture to render into and read back.
pub struct Offscreen {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub targets: FrameTargets,
}

impl Offscreen {
    /// [`new`](Self::new) after [`check_frame_size`] (with a readback): a size the adapter or
    /// the memory budget refuses is an error instead of a wgpu validation error or an
    /// allocation failure.
    pub fn try_new(gpu: &GpuContext, renderer: &Renderer, width: u32, height: u32) -> Result<Self> {
        check_frame_size(gpu, renderer.color_format, renderer.samples, width, height, true)?;
        Ok(Self::new(gpu, renderer, width, height))
    }

    pub fn new(gpu: &GpuContext, renderer: &Renderer, width: u32, height: u32) -> Self {
        // The plain twin of an sRGB format, for the viewer's panel, which blends in gamma space
        // (egui), where the adapter lets a texture be viewed in another format (GL does not).
        let plain = [renderer.color_format.remove_srgb_suffix()];
        let view_formats_ok =
            gpu.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::VIEW_FORMATS);
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: renderer.color_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: if view_formats_ok { &plain } else { &[] },
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let targets = renderer.frame_targets(&gpu.device, width, height);
        Self { texture, view, targets }
    }

    /// Renders frames of a virtual-textured scene until its feedback reports no missing page
    /// (at most `max_frames`), waiting each time for the feedback and briefly for pages.
    /// Returns the frames it took; the scene is then ready for [`render`](Self::render).
    pub fn settle(
        &self,
        gpu: &GpuContext,
        renderer: &mut Renderer,
        scene: &mut GpuScene,
        camera: &Camera,
        settings: &RenderSettings,
        max_frames: u32,
    ) -> Result<u32> {
        Frame { scene, camera, settings }.require_displacement()?;
        renderer.require_adaptive(gpu, scene, settings)?;
        if !scene.is_virtual() {
            return Ok(0);
        }
        for frame in 1..=max_frames {
            let extras = FrameExtras { wait: true, ..Default::default() };
            renderer.draw_frame(gpu, scene, (&self.targets, &self.view), (camera, settings), extras)?;
            if scene.virtual_textures_settled() {
                return Ok(frame);
            }
        }
        log::warn!("the virtual textures did not settle within {max_frames} frames");
        Ok(max_frames)
    }

    /// Draws one frame (which ends, as every frame does, with the virtual textures' update),
    /// waits for it and reads it back.
    pub fn render(
        &self,
        gpu: &GpuContext,
        renderer: &mut Renderer,
        scene: &mut GpuScene,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<(ReadbackImage, FrameStats)> {
        Frame { scene, camera, settings }.require_displacement()?;
        renderer.require_adaptive(gpu, scene, settings)?;
        let stats =
            renderer.draw_frame(gpu, scene, (&self.targets, &self.view), (camera, settings), FrameExtras::default())?;
        let image = read_texture_rgba8(&gpu.device, &gpu.queue, &self.texture)?;
        let mut stats = stats;
        if stats.tess_adaptive {
            // This frame's own counters, now that it has run.
            stats.adaptive = renderer.adaptive_stats(gpu, scene).or(stats.adaptive);
            stats.triangles = stats.adaptive.map_or(0, |a| a.triangles);
        }
        Ok((image, stats))
    }
}

impl Offscreen {
    /// [`settle`](Self::settle) for both sides of a split frame, then one split frame, waited
    /// for and read back, with each side's stats.
    pub fn render_split(
        &self,
        gpu: &GpuContext,
        renderer: &mut Renderer,
        scene: &mut GpuScene,
        camera: &Camera,
        split: Split,
        max_frames: u32,
    ) -> Result<(ReadbackImage, [FrameStats; 2])> {
        for side in [split.left, split.right] {
            self.settle(gpu, renderer, scene, camera, side, max_frames)?;
        }
        let extras = FrameExtras::default();
        let stats = renderer.draw_split(gpu, scene, (&self.targets, &self.view), camera, split, extras)?;
        Ok((read_texture_rgba8(&gpu.device, &gpu.queue, &self.texture)?, stats))
    }
}

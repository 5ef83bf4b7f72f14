//! The per-size attachments a frame needs (depth, MSAA colour), and an offscreen colour target
//! for headless frames, screenshots and tests.

use anyhow::Result;

use super::{DEPTH_FORMAT, Frame, FrameStats, Renderer};
use crate::gpu::{GpuContext, ReadbackImage, read_texture_rgba8};

pub struct FrameTargets {
    pub width: u32,
    pub height: u32,
    pub depth: wgpu::TextureView,
    /// The multisampled colour attachment, resolved into the frame's view; `None` without MSAA.
    pub msaa: Option<wgpu::TextureView>,
}

impl FrameTargets {
    pub fn new(device: &wgpu::Device, renderer: &Renderer, width: u32, height: u32) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let make = |label, format, usage| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: renderer.samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        let depth = make("depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let msaa = (renderer.samples > 1)
            .then(|| make("msaa colour", renderer.color_format, wgpu::TextureUsages::RENDER_ATTACHMENT));
        Self { width, height, depth, msaa }
    }
}

impl FrameTargets {
    /// A frame's main pass into `view`: colour cleared (into the MSAA attachment, resolved into
    /// `view`, when there is one) and depth cleared. The scene and the benchmark's raw draw both
    /// begin here, so they run under the same attachments.
    pub fn begin_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        label: &str,
        clear: wgpu::Color,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> wgpu::RenderPass<'e> {
        let (attachment, resolve_target) = match &self.msaa {
            Some(msaa) => (msaa, Some(view)),
            None => (view, None),
        };
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: attachment,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: if resolve_target.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}

/// A colour texture to render into and read back.
pub struct Offscreen {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub targets: FrameTargets,
}

impl Offscreen {
    pub fn new(gpu: &GpuContext, renderer: &Renderer, width: u32, height: u32) -> Self {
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
            // The plain twin of an sRGB format, for overlays that blend in gamma space (egui).
            view_formats: &[renderer.color_format.remove_srgb_suffix()],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let targets = FrameTargets::new(&gpu.device, renderer, width, height);
        Self { texture, view, targets }
    }

    /// Renders frames of a virtual-textured scene until its feedback reports no missing page
    /// (at most `max_frames`), waiting each time for the feedback and briefly for pages.
    /// Returns the frames it took; the scene is then ready for [`render`](Self::render).
    pub fn settle(
        &self,
        gpu: &GpuContext,
        renderer: &mut Renderer,
        scene: &mut super::GpuScene,
        camera: &crate::scene::camera::Camera,
        settings: &crate::settings::RenderSettings,
        max_frames: u32,
    ) -> Result<u32> {
        if !scene.is_virtual() {
            return Ok(0);
        }
        for frame in 1..=max_frames {
            let mut encoder =
                gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("settling frame") });
            renderer.render(gpu, &mut encoder, &Frame { scene, camera, settings }, &self.targets, &self.view);
            gpu.queue.submit([encoder.finish()]);
            renderer.end_frame(&gpu.queue);
            renderer.update_virtual_textures(gpu, scene, true)?;
            if scene.virtual_textures_settled() {
                return Ok(frame);
            }
        }
        log::warn!("the virtual textures did not settle within {max_frames} frames");
        Ok(max_frames)
    }

    /// Renders one frame, waits for it and reads it back.
    pub fn render(
        &self,
        gpu: &GpuContext,
        renderer: &mut Renderer,
        frame: &Frame,
    ) -> Result<(ReadbackImage, FrameStats)> {
        let mut encoder =
            gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("offscreen frame") });
        let stats = renderer.render(gpu, &mut encoder, frame, &self.targets, &self.view);
        gpu.queue.submit([encoder.finish()]);
        renderer.end_frame(&gpu.queue);
        let image = read_texture_rgba8(&gpu.device, &gpu.queue, &self.texture)?;
        Ok((image, stats))
    }
}

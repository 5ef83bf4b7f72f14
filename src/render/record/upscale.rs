//! The viewer's render scale (shaders/upscale.wgsl): the 3D view drawn into a target a
//! fraction of the window's size, then stretched over the window's frame with bilinear
//! filtering, so that a frame's fill cost falls with the square of the scale while the panel
//! stays at full resolution.

use super::targets::FrameTargets;
use crate::render::base::pipeline::{self, entry};

pub const UPSCALE_SHADER: &str = "upscale.wgsl";

/// The pipeline that stretches a scaled frame over a view.
pub struct UpscalePass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

/// A frame's targets at a scaled size, and the texture the stretch reads.
pub struct ScaledTarget {
    pub size: (u32, u32),
    pub view: wgpu::TextureView,
    pub targets: FrameTargets,
    group: wgpu::BindGroup,
}

impl UpscalePass {
    pub fn new(device: &wgpu::Device, source: &str, format: wgpu::TextureFormat) -> Self {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let filterable = wgpu::TextureSampleType::Float { filterable: true };
        let entries = [entry::texture_2d(0, fragment, filterable), entry::filtering_sampler(1, fragment)];
        let layout = pipeline::bind_group_layout(device, "upscale", &entries);
        let module = pipeline::shader_module(device, UPSCALE_SHADER, source);
        let pipeline_layout = pipeline::pipeline_layout(device, "upscale", &[&layout]);
        let target = pipeline::opaque_target(format);
        let pipeline =
            pipeline::overlay_pipeline(device, (&pipeline_layout, &module), ("vs_upscale", "fs_upscale"), &[], target);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("upscale"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self { pipeline, layout, sampler }
    }

    /// A target of `size` for frames of `format` at `samples`.
    pub fn target(
        &self,
        device: &wgpu::Device,
        (format, samples): (wgpu::TextureFormat, u32),
        size: (u32, u32),
    ) -> ScaledTarget {
        let (width, height) = (size.0.max(1), size.1.max(1));
        let view = pipeline::sampled_target(device, "scaled frame", (width, height), format);
        let resources = vec![wgpu::BindingResource::TextureView(&view), wgpu::BindingResource::Sampler(&self.sampler)];
        let group = pipeline::bind_group(device, "upscale", &self.layout, resources);
        let targets = FrameTargets::new(device, (format, samples), width, height);
        ScaledTarget { size: (width, height), view, targets, group }
    }

    /// `scaled` stretched over the whole of `view`.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scaled: &ScaledTarget, view: &wgpu::TextureView) {
        let mut pass = pipeline::begin_overlay_pass(encoder, view, "upscale");
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &scaled.group, &[]);
        pass.draw(0..3, 0..1);
    }
}

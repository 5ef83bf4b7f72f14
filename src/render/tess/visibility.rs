//! Displacement's visibility buffer (shaders/visibility.wgsl): the displaced draw writes, per
//! sample, which patch it sees and where in it, and one full-screen pass shades each distinct
//! surface point among a pixel's samples once. Here: the targets, the shading pass's bind
//! group and pipeline state, and which path a frame takes ([`VisibilityPass::choose`]).

use std::cell::Cell;

use crate::gpu::GpuContext;
use crate::render::base::pipeline;
use crate::settings::{AUTO_VISIBILITY_PIXELS, RenderSettings, Shading};

/// A sample's patch word (two halves) and its (u, v) in the patch, as 16-bit fractions.
pub const SURFACE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Uint;
/// A sample's height mip and tessellation level.
pub const DETAIL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;
/// The most samples a pixel may have (`VISIBLE_MAX_SAMPLES` in visibility.wgsl).
pub const MAX_SAMPLES: u32 = 8;
/// Bytes the two targets take per sample.
pub const SAMPLE_BYTES: u64 = 12;

pub const DRAW_VERTEX: &str = "vs_visible";
pub const DRAW_FRAGMENT: &str = "fs_visible";
const SHADE_VERTEX: &str = "vs_fullscreen";
const SHADE_FRAGMENT: &str = "fs_shade_visible";

/// Why a frame that asks for the visibility buffer is shaded forward instead.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The wireframe draws lines, which show no surface to shade.
    Wireframe,
    /// The targets are single-sampled, have more than [`MAX_SAMPLES`], or the adapter cannot
    /// multisample the visibility formats at this count.
    Samples(u32),
    /// The visibility targets of this frame size would pass the targets' memory budget.
    Memory,
    /// The backend's shader translator cannot read a depth texture's samples (naga's GLSL
    /// output has no `textureLoad` of depth), and the shading pass reads the depth target.
    DepthLoad,
}

impl Fallback {
    pub fn describe(self) -> String {
        match self {
            Fallback::Wireframe => "the wireframe has no surface to shade".to_string(),
            Fallback::Samples(1) => "it needs MSAA (--msaa 2 or more)".to_string(),
            Fallback::Samples(n) => format!("this adapter cannot draw its targets at {n}× MSAA"),
            Fallback::Memory => "its targets would pass the frame's memory budget".to_string(),
            Fallback::DepthLoad => "this backend's shaders cannot read the depth target's samples".to_string(),
        }
    }
}

/// Long-lived: the shading pass's group 3 layout, whether the adapter can draw the targets
/// at the renderer's sample count, and the fallback the log last said.
pub struct VisibilityPass {
    pub layout: wgpu::BindGroupLayout,
    samples: u32,
    samples_supported: bool,
    depth_load: bool,
    said: Cell<Option<Fallback>>,
}

impl VisibilityPass {
    pub fn new(gpu: &GpuContext, samples: u32) -> Self {
        let f = wgpu::ShaderStages::FRAGMENT;
        let texture = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: f,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: true,
            },
            count: None,
        };
        let entries = [
            texture(12, wgpu::TextureSampleType::Uint),
            texture(13, wgpu::TextureSampleType::Float { filterable: false }),
            texture(14, wgpu::TextureSampleType::Depth),
        ];
        let layout = pipeline::bind_group_layout(&gpu.device, "visibility buffer", &entries);
        let multisampled =
            |format| gpu.adapter.get_texture_format_features(format).flags.sample_count_supported(samples);
        let samples_supported =
            (2..=MAX_SAMPLES).contains(&samples) && multisampled(SURFACE_FORMAT) && multisampled(DETAIL_FORMAT);
        let depth_load = reads_depth(&gpu.device);
        Self { layout, samples, samples_supported, depth_load, said: Cell::new(None) }
    }

    /// The sample count the visibility targets are made at (the renderer's).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Whether a displaced frame of `settings` on `size` is shaded through the visibility
    /// buffer; `uniform_triangles` is uniform mode's count (`None` in adaptive mode), and the
    /// visibility targets may take half of `budget` bytes. Where the frame asks for it and
    /// cannot have it, the log says why once (until the reason changes) and the reason comes
    /// back with `false`.
    pub fn choose(
        &self,
        settings: &RenderSettings,
        uniform_triangles: Option<u64>,
        ((width, height), budget): ((u32, u32), u64),
    ) -> (bool, Option<Fallback>) {
        let pixels = u64::from(width) * u64::from(height);
        let wanted = match settings.shading {
            Shading::Forward => false,
            Shading::Visibility => true,
            Shading::Auto => small_triangles(settings, uniform_triangles, pixels),
        };
        if !wanted {
            return (false, None);
        }
        let fallback = if settings.wireframe {
            Some(Fallback::Wireframe)
        } else if !self.depth_load {
            Some(Fallback::DepthLoad)
        } else if !self.samples_supported {
            Some(Fallback::Samples(self.samples))
        } else if pixels * u64::from(self.samples) * SAMPLE_BYTES > budget / 2 {
            Some(Fallback::Memory)
        } else {
            None
        };
        if fallback != self.said.get() {
            if let Some(f) = fallback {
                log::warn!("visibility buffer: {}; shading forward", f.describe());
            }
            self.said.set(fallback);
        }
        (fallback.is_none(), fallback)
    }
}

/// Whether the shading pass can read the depth target on `device`'s backend. Where it cannot
/// (GL), the depth target is not made sampleable either: wgpu's GL backend leaves a frame
/// buffer with a multisampled depth texture (rather than a renderbuffer) incomplete, and the
/// frame blank.
pub fn reads_depth(device: &wgpu::Device) -> bool {
    device.adapter_info().backend != wgpu::Backend::Gl
}

/// Whether the frame's triangles would each cover [`AUTO_VISIBILITY_PIXELS`] or fewer were
/// they all on screen: in adaptive mode a target of s pixels a segment makes triangles of about
/// s²/2 pixels; in uniform mode, the frame's pixels over its triangles.
pub fn small_triangles(settings: &RenderSettings, uniform_triangles: Option<u64>, pixels: u64) -> bool {
    let area = match uniform_triangles {
        None => settings.adaptive.pixels * settings.adaptive.pixels / 2.0,
        Some(triangles) => pixels as f32 / triangles.max(1) as f32,
    };
    area <= AUTO_VISIBILITY_PIXELS
}

/// One frame size's visibility targets and the shading pass's group that reads them with
/// the frame's depth.
pub struct VisibilityTargets {
    pub surface: wgpu::TextureView,
    pub detail: wgpu::TextureView,
    pub group: wgpu::BindGroup,
}

impl VisibilityTargets {
    /// The targets `surface` ([`SURFACE_FORMAT`]) and `detail` ([`DETAIL_FORMAT`]), which the
    /// caller made at [`VisibilityPass::samples`], with the shading pass's group over them and
    /// `depth`.
    pub fn new(
        device: &wgpu::Device,
        pass: &VisibilityPass,
        (surface, detail): (wgpu::TextureView, wgpu::TextureView),
        depth: &wgpu::TextureView,
    ) -> Self {
        let resources = [&surface, &detail, depth].map(wgpu::BindingResource::TextureView);
        let entries: Vec<wgpu::BindGroupEntry> = resources
            .into_iter()
            .zip(12..)
            .map(|(resource, binding)| wgpu::BindGroupEntry { binding, resource })
            .collect();
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("visibility buffer"),
            layout: &pass.layout,
            entries: &entries,
        });
        Self { surface, detail, group }
    }
}

/// The visibility draw's two colour targets, written whole.
pub fn draw_targets() -> [Option<wgpu::ColorTargetState>; 2] {
    [Some(pipeline::opaque_target(SURFACE_FORMAT)), Some(pipeline::opaque_target(DETAIL_FORMAT))]
}

/// The shading pass: a full-screen triangle over the single-sampled frame, each part's share
/// added to what the parts before it wrote; the fragment stage takes `constants`.
pub fn shade_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    constants: &[(&str, f64)],
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let add = wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    };
    let blend = Some(wgpu::BlendState { color: add, alpha: add });
    let target = wgpu::ColorTargetState { format, blend, write_mask: wgpu::ColorWrites::ALL };
    pipeline::overlay_pipeline(device, (layout, module), (SHADE_VERTEX, SHADE_FRAGMENT), constants, target)
}

/// The shading pass into `view`, cleared: the parts' draws add up from black.
pub fn begin_shade_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("visibility shading"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::{AdaptiveTess, TessMode};

    #[test]
    fn auto_takes_the_visibility_buffer_where_triangles_are_small() {
        let adaptive = |pixels| RenderSettings {
            tess_mode: TessMode::Adaptive,
            adaptive: AdaptiveTess { pixels, ..Default::default() },
            ..Default::default()
        };
        assert!(small_triangles(&adaptive(1.0), None, 640 * 360));
        assert!(small_triangles(&adaptive(2.0), None, 640 * 360));
        assert!(!small_triangles(&adaptive(3.0), None, 640 * 360));
        let uniform = RenderSettings::default();
        assert!(small_triangles(&uniform, Some(31_457_280), 640 * 360));
        assert!(!small_triangles(&uniform, Some(7680), 640 * 360));
    }
}

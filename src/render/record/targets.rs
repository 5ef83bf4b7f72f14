//! The per-size attachments a frame needs (depth, MSAA colour, the visibility buffer), and the
//! checks that refuse a frame size before any of them exists.

use anyhow::{Result, bail};

use crate::gpu::GpuContext;
use crate::render::base::formats::DEPTH_FORMAT;
use crate::render::base::pipeline::attachment;
use crate::render::tess::visibility::{self, VisibilityPass, VisibilityTargets};

/// The most bytes one frame's targets may take together: the colour target, the MSAA colour
/// attachment and the depth buffer (both at the sample count), and for a frame that is read
/// back, the readback buffer and its copy on the CPU. 4 GiB lets a 16384² frame through
/// without MSAA (exactly 4 GiB with its readback), and 8192² with 4× MSAA (2.75 GiB).
pub const MAX_TARGET_BYTES: u64 = 4 << 30;

/// The bytes of a `width` × `height` frame's targets at `samples`, as [`MAX_TARGET_BYTES`]
/// counts them.
pub fn target_bytes(color_format: wgpu::TextureFormat, samples: u32, width: u32, height: u32, readback: bool) -> u64 {
    let texels = u64::from(width) * u64::from(height);
    let colour = u64::from(color_format.block_copy_size(None).unwrap_or(4));
    let depth = u64::from(DEPTH_FORMAT.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)).unwrap_or(4));
    let samples = u64::from(samples);
    let msaa = if samples > 1 { colour * samples } else { 0 };
    let read = if readback { readback_bytes(width, height) + texels * 4 } else { 0 };
    texels * (colour + msaa + depth * samples) + read
}

/// The readback buffer of an RGBA8 frame: rows padded as copies need them.
fn readback_bytes(width: u32, height: u32) -> u64 {
    let align = u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    (u64::from(width) * 4).div_ceil(align) * align * u64::from(height)
}

/// Refuses, before any target exists, a frame the adapter cannot make (a side longer than its
/// `max_texture_dimension_2d`, a readback buffer larger than its `max_buffer_size`) or whose
/// targets would exceed [`MAX_TARGET_BYTES`]. `msaa` is the sample count asked for; the check
/// uses the count the renderer will take (the largest supported up to it).
pub fn check_frame_size(
    gpu: &GpuContext,
    color_format: wgpu::TextureFormat,
    msaa: u32,
    width: u32,
    height: u32,
    readback: bool,
) -> Result<()> {
    let samples = gpu.supported_samples(color_format, DEPTH_FORMAT, msaa);
    let limits = gpu.device.limits();
    let side = limits.max_texture_dimension_2d;
    if width > side || height > side {
        bail!("a {width}×{height} frame is larger than this GPU adapter's textures ({side} texels a side)");
    }
    let msaa_note = if samples == msaa {
        format!("{samples}× MSAA")
    } else {
        format!("{samples}× MSAA (--msaa {msaa} on this adapter)")
    };
    let need = target_bytes(color_format, samples, width, height, readback);
    if need > MAX_TARGET_BYTES {
        bail!(
            "a {width}×{height} frame with {msaa_note} needs {:.1} GiB of render targets, more than the {} GiB \
             this tessera allows; lower --width/--height or --msaa",
            need as f64 / f64::from(1u32 << 30),
            MAX_TARGET_BYTES >> 30
        );
    }
    if readback && readback_bytes(width, height) > limits.max_buffer_size {
        bail!(
            "a {width}×{height} frame needs a readback buffer of {} bytes, \
             larger than this GPU adapter's buffers ({} bytes)",
            readback_bytes(width, height),
            limits.max_buffer_size
        );
    }
    Ok(())
}

pub struct FrameTargets {
    pub width: u32,
    pub height: u32,
    pub depth: wgpu::TextureView,
    /// The multisampled colour attachment, resolved into the frame's view; `None` without MSAA.
    pub msaa: Option<wgpu::TextureView>,
    visibility: std::cell::OnceCell<VisibilityTargets>,
}

impl FrameTargets {
    /// Targets of `width` × `height` for frames of `color_format` at `samples`.
    pub fn new(
        device: &wgpu::Device,
        (color_format, samples): (wgpu::TextureFormat, u32),
        width: u32,
        height: u32,
    ) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let size = (width, height, samples);
        let make = |label, format, usage| attachment(device, label, size, format, usage);
        // The visibility buffer's shading pass reads the depth, where the backend lets it.
        let readable = if visibility::reads_depth(device) {
            wgpu::TextureUsages::TEXTURE_BINDING
        } else {
            wgpu::TextureUsages::empty()
        };
        let depth = make("depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | readable);
        let msaa = (samples > 1).then(|| make("msaa colour", color_format, wgpu::TextureUsages::RENDER_ATTACHMENT));
        Self { width, height, depth, msaa, visibility: std::cell::OnceCell::new() }
    }

    /// The visibility buffer's targets at this size, made when a frame first shades through it.
    pub fn visibility(&self, device: &wgpu::Device, pass: &VisibilityPass) -> &VisibilityTargets {
        self.visibility.get_or_init(|| {
            let size = (self.width, self.height, pass.samples());
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            let make = |label, format| attachment(device, label, size, format, usage);
            let surface = make("visibility surface", visibility::SURFACE_FORMAT);
            let detail = make("visibility detail", visibility::DETAIL_FORMAT);
            VisibilityTargets::new(device, pass, (surface, detail), &self.depth)
        })
    }

    /// One of the visibility draw's passes in turns: the first clears the targets and depth
    /// (the surface word to 0, no patch), every one keeps them for the shading pass.
    pub fn begin_visible_part<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        vis: &VisibilityTargets,
        part: PassPart,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> wgpu::RenderPass<'e> {
        fn ops<T>(first: bool, clear: T) -> wgpu::Operations<T> {
            let load = if first { wgpu::LoadOp::Clear(clear) } else { wgpu::LoadOp::Load };
            wgpu::Operations { load, store: wgpu::StoreOp::Store }
        }
        let attachment = |view| {
            let ops = ops(part.first, wgpu::Color::TRANSPARENT);
            Some(wgpu::RenderPassColorAttachment { view, depth_slice: None, resolve_target: None, ops })
        };
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("visibility draw"),
            color_attachments: &[attachment(&vis.surface), attachment(&vis.detail)],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(ops(part.first, 1.0)),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        })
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
        self.begin_pass_part(encoder, (view, label), PassPart::WHOLE, clear, timestamp_writes)
    }

    /// One of several passes that draw a frame in turns: the first clears, each after it
    /// loads what the one before stored, and the last resolves the samples into `view`.
    pub fn begin_pass_part<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        (view, label): (&wgpu::TextureView, &str),
        part: PassPart,
        clear: wgpu::Color,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> wgpu::RenderPass<'e> {
        let (attachment, resolve_target) = match &self.msaa {
            Some(msaa) => (msaa, part.last.then_some(view)),
            None => (view, None),
        };
        let keep = |last_discards: bool| match last_discards && part.last {
            true => wgpu::StoreOp::Discard,
            false => wgpu::StoreOp::Store,
        };
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: attachment,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: if part.first { wgpu::LoadOp::Clear(clear) } else { wgpu::LoadOp::Load },
                    store: keep(self.msaa.is_some()),
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: if part.first { wgpu::LoadOp::Clear(1.0) } else { wgpu::LoadOp::Load },
                    store: keep(true),
                }),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}

/// Where a render pass stands among those that draw one frame in turns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassPart {
    pub first: bool,
    pub last: bool,
}

impl PassPart {
    /// The only pass of its frame.
    pub const WHOLE: PassPart = PassPart { first: true, last: true };

    /// Pass `i` of `n`.
    pub fn of(i: usize, n: usize) -> Self {
        Self { first: i == 0, last: i + 1 == n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_bytes_count_every_attachment() {
        let f = wgpu::TextureFormat::Rgba8UnormSrgb;
        // 16384² without MSAA: colour, depth, readback buffer and its CPU copy, 1 GiB each.
        assert_eq!(target_bytes(f, 1, 16384, 16384, true), 4 << 30);
        assert!(target_bytes(f, 1, 16384, 16384, true) <= MAX_TARGET_BYTES);
        // With 4× MSAA the colour and depth attachments are 4 GiB each: refused.
        assert_eq!(target_bytes(f, 4, 16384, 16384, true), 11 << 30);
        assert!(target_bytes(f, 4, 8192, 8192, true) <= MAX_TARGET_BYTES);
        // Readback rows are padded to 256 bytes.
        assert_eq!(target_bytes(f, 1, 1, 1, true), 4 + 4 + 256 + 4);
    }
}

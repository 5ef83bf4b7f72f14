//! Compare mode: one frame split by a divider, each side its own lighting model × surface
//! detail, one camera (the viewer's compare mode, `tessera render --compare`). The left side is
//! drawn into the frame's view as any frame is, the right side into a texture of the same
//! size, and a pass lays that texture over the view from the divider on
//! (shaders/compare.wgsl). Both sides are whole frames of the one renderer, so each side is
//! exactly what that choice draws alone.

use crate::render::base::pipeline::{self, entry};
use crate::settings::{LightingModel, RenderSettings, SurfaceDetail};

/// One side's choice: a lighting model and a surface-detail technique.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Side {
    pub lighting: LightingModel,
    pub detail: SurfaceDetail,
}

impl Side {
    /// `settings` with this side's choice.
    pub fn apply(&self, settings: &RenderSettings) -> RenderSettings {
        RenderSettings { lighting: self.lighting, detail: self.detail, ..*settings }
    }

    /// `lighting:technique`, as `--compare` takes it.
    pub fn name(&self) -> String {
        let lighting = crate::render::pipelines::lighting::LightingInfo::of(self.lighting).name;
        format!("{lighting}:{}", crate::render::pipelines::techniques::info(self.detail).name)
    }
}

crate::gpu_struct! {
    /// Where the divider is (`CompareParams` in compare.wgsl).
    pub struct CompareParams {
        /// The first column of the right side, in pixels.
        pub divider_x: u32,
        /// Columns the divider covers on either side of `divider_x`.
        pub divider_half_width: u32,
    }
}

/// The divider's half width in pixels.
pub const DIVIDER_HALF_WIDTH: u32 = 1;

/// A split frame's right side and divider, as a front end starts with them (the left side is
/// the frame's own settings).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitChoice {
    pub right: Side,
    /// A fraction of the width, 0..=1.
    pub divider: f32,
}

/// The two sides of a split frame.
#[derive(Clone, Copy, Debug)]
pub struct Split<'a> {
    pub left: &'a RenderSettings,
    pub right: &'a RenderSettings,
    /// Where the divider stands, as a fraction of the width (0..=1).
    pub divider: f32,
}

impl Split<'_> {
    /// The divider's column in a frame `width` pixels wide.
    pub fn divider_x(&self, width: u32) -> u32 {
        (self.divider.clamp(0.0, 1.0) * width as f32).round() as u32
    }
}

/// The right side's texture, the overlay pipeline and its uniforms.
pub struct ComparePass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    side: Option<SideTarget>,
}

/// The right side's texture at one size, and the bind group that reads it.
struct SideTarget {
    size: (u32, u32),
    view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

impl ComparePass {
    pub fn new(device: &wgpu::Device, source: &str, format: wgpu::TextureFormat) -> Self {
        let layout = pipeline::bind_group_layout(
            device,
            "compare",
            &[
                entry::uniform(0, wgpu::ShaderStages::FRAGMENT),
                entry::texture_2d(
                    1,
                    wgpu::ShaderStages::FRAGMENT,
                    wgpu::TextureSampleType::Float { filterable: false },
                ),
            ],
        );
        let module = pipeline::shader_module(device, "compare.wgsl", source);
        let pipeline_layout = pipeline::pipeline_layout(device, "compare", &[&layout]);
        let entries = ("vs_compare", "fs_compare");
        let target = pipeline::opaque_target(format);
        let pipeline = pipeline::overlay_pipeline(device, (&pipeline_layout, &module), entries, &[], target);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("compare params"),
            size: std::mem::size_of::<CompareParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { pipeline, layout, params, side: None }
    }

    /// The right side's view at `size`, made again when the size changes.
    pub(in crate::render) fn side_view(
        &mut self,
        device: &wgpu::Device,
        size: (u32, u32),
        format: wgpu::TextureFormat,
    ) -> wgpu::TextureView {
        if self.side.as_ref().is_none_or(|s| s.size != size) {
            let view = pipeline::sampled_target(device, "compare right side", size, format);
            let resources = vec![self.params.as_entire_binding(), wgpu::BindingResource::TextureView(&view)];
            let group = pipeline::bind_group(device, "compare", &self.layout, resources);
            self.side = Some(SideTarget { size, view: view.clone(), group });
        }
        self.side.as_ref().expect("made above").view.clone()
    }

    /// The right side over `view` from column `divider_x` on, and the divider.
    pub(in crate::render) fn record(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        divider_x: u32,
    ) {
        let params = CompareParams { divider_x, divider_half_width: DIVIDER_HALF_WIDTH };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let Some(side) = &self.side else { return };
        let (width, height) = side.size;
        let from = divider_x.saturating_sub(DIVIDER_HALF_WIDTH).min(width);
        if from == width {
            return;
        }
        let mut pass = pipeline::begin_overlay_pass(encoder, view, "compare");
        pass.set_scissor_rect(from, 0, width - from, height);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &side.group, &[]);
        pass.draw(0..3, 0..1);
    }
}

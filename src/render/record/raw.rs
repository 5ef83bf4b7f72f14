//! The benchmark's yardstick (shaders/raw.wgsl): N flat-shaded triangles straight from the
//! vertex index, to compare the displaced draw with the adapter's raw triangle rate.

use wgpu::util::DeviceExt;

use super::targets::FrameTargets;
use crate::render::base::pipeline::{self, RenderPipelineSpec, entry};

crate::gpu_struct! {
    /// The raw grid: `columns` × `rows` cells of two triangles over a square of `half_size`
    /// (clip units) about the view's centre.
    pub struct RawParams {
        pub columns: u32,
        pub rows: u32,
        pub half_size: f32,
    }
}

pub struct RawPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl RawPass {
    pub fn new(device: &wgpu::Device, source: &str, format: wgpu::TextureFormat, samples: u32) -> Self {
        let layout = pipeline::bind_group_layout(device, "raw", &[entry::uniform(0, wgpu::ShaderStages::VERTEX)]);
        let module = pipeline::shader_module(device, "raw.wgsl", source);
        let pipeline = RenderPipelineSpec {
            layout: &pipeline::pipeline_layout(device, "raw", &[&layout]),
            module: &module,
            vertex: "vs_raw",
            buffers: &[],
            fragment: "fs_raw",
            constants: &[],
            primitive: pipeline::primitive_state(false, true, false),
            targets: &[Some(pipeline::opaque_target(format))],
            samples,
        }
        .build(device);
        Self { pipeline, layout }
    }

    /// The draw of `triangles` small triangles tiling a square of `half_size` (clip units) about
    /// the centre of the view; made once, so that the benchmark's timed loop only records.
    pub fn prepare(&self, device: &wgpu::Device, triangles: u64, half_size: f32) -> RawDraw {
        let cells = triangles.div_ceil(2);
        let columns = (cells as f64).sqrt().ceil() as u32;
        let rows = (cells.div_ceil(u64::from(columns))) as u32;
        let params = RawParams { columns, rows, half_size };
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("raw params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = pipeline::bind_group(device, "raw", &self.layout, vec![buffer.as_entire_binding()]);
        RawDraw { group, triangles }
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        view: &wgpu::TextureView,
        draw: &RawDraw,
    ) {
        let mut pass = targets.begin_pass(encoder, view, "raw triangles", wgpu::Color::BLACK, None);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &draw.group, &[]);
        // Draws of at most 2^30 vertices each keep vertex indices far from overflow.
        let mut left = draw.triangles * 3;
        let mut first = 0u64;
        while left > 0 {
            let n = left.min(1 << 30);
            pass.draw(first as u32..(first + n) as u32, 0..1);
            first += n;
            left -= n;
        }
    }
}

pub struct RawDraw {
    group: wgpu::BindGroup,
    triangles: u64,
}

//! The one way the renderer makes bind-group layouts, shader modules and pipelines: every pass
//! and technique describes what differs (entries, entry points, rasteriser state) and this
//! module fills in what they all share (the depth test, the descriptor's boilerplate).

use super::formats::DEPTH_FORMAT;

/// Entries of a bind-group layout, by what they bind.
pub mod entry {
    use wgpu::{BindGroupLayoutEntry, BindingType, ShaderStages};

    fn entry(binding: u32, visibility: ShaderStages, ty: BindingType) -> BindGroupLayoutEntry {
        BindGroupLayoutEntry { binding, visibility, ty, count: None }
    }

    fn buffer(
        binding: u32,
        visibility: ShaderStages,
        ty: wgpu::BufferBindingType,
        dynamic: bool,
    ) -> BindGroupLayoutEntry {
        entry(binding, visibility, BindingType::Buffer { ty, has_dynamic_offset: dynamic, min_binding_size: None })
    }

    pub fn uniform(binding: u32, visibility: ShaderStages) -> BindGroupLayoutEntry {
        buffer(binding, visibility, wgpu::BufferBindingType::Uniform, false)
    }

    /// A uniform buffer bound at an offset given with each `set_bind_group`.
    pub fn uniform_dynamic(binding: u32, visibility: ShaderStages) -> BindGroupLayoutEntry {
        buffer(binding, visibility, wgpu::BufferBindingType::Uniform, true)
    }

    pub fn storage(binding: u32, visibility: ShaderStages, read_only: bool) -> BindGroupLayoutEntry {
        buffer(binding, visibility, wgpu::BufferBindingType::Storage { read_only }, false)
    }

    /// A 2D texture; `sample_type` is filterable float unless the texture holds integers.
    pub fn texture_2d(
        binding: u32,
        visibility: ShaderStages,
        sample_type: wgpu::TextureSampleType,
    ) -> BindGroupLayoutEntry {
        let ty =
            BindingType::Texture { sample_type, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false };
        entry(binding, visibility, ty)
    }

    pub fn filtering_sampler(binding: u32, visibility: ShaderStages) -> BindGroupLayoutEntry {
        entry(binding, visibility, BindingType::Sampler(wgpu::SamplerBindingType::Filtering))
    }

    /// Filterable float, what the material maps are.
    pub const FLOAT: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: true };
}

pub fn bind_group_layout(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
}

/// A bind group whose entry `i` binds `resources[i]`, as the layouts above number them.
pub fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: Vec<wgpu::BindingResource<'_>>,
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = resources
        .into_iter()
        .enumerate()
        .map(|(i, resource)| wgpu::BindGroupEntry { binding: i as u32, resource })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

pub fn pipeline_layout(device: &wgpu::Device, label: &str, groups: &[&wgpu::BindGroupLayout]) -> wgpu::PipelineLayout {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().copied().map(Some).collect();
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    })
}

/// A module from WGSL that has already been composed and validated (`render::pipelines::shaders`).
pub fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// Rasteriser state shared by every surface pipeline: counter-clockwise front faces, back
/// faces culled when `cull` (a line list has no faces to cull), and a wireframe drawn as
/// polygon lines unless it is a line list.
pub fn primitive_state(wireframe: bool, cull: bool, line_list: bool) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: if line_list { wgpu::PrimitiveTopology::LineList } else { wgpu::PrimitiveTopology::TriangleList },
        front_face: wgpu::FrontFace::Ccw,
        cull_mode: (cull && !line_list).then_some(wgpu::Face::Back),
        polygon_mode: if wireframe && !line_list { wgpu::PolygonMode::Line } else { wgpu::PolygonMode::Fill },
        ..Default::default()
    }
}

/// How a pipeline rasterises, for its label: fill or wireframe, culled or not.
fn primitive_label(p: &wgpu::PrimitiveState) -> String {
    let fill = match (p.topology, p.polygon_mode) {
        (wgpu::PrimitiveTopology::LineList, _) => "line list",
        (_, wgpu::PolygonMode::Line) => "wireframe",
        _ => "filled",
    };
    format!("{fill}, {}", if p.cull_mode.is_some() { "culled" } else { "unculled" })
}

/// A colour target written whole, without blending.
pub fn opaque_target(format: wgpu::TextureFormat) -> wgpu::ColorTargetState {
    wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL }
}

/// What differs between the renderer's render pipelines. Every one of them tests and writes
/// depth ([`DEPTH_FORMAT`], nearer wins).
pub struct RenderPipelineSpec<'a> {
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    pub vertex: &'a str,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub fragment: &'a str,
    /// The fragment stage's pipeline-overridable constants.
    pub constants: &'a [(&'a str, f64)],
    pub primitive: wgpu::PrimitiveState,
    pub targets: &'a [Option<wgpu::ColorTargetState>],
    pub samples: u32,
}

impl RenderPipelineSpec<'_> {
    /// The pipeline, labelled by its fragment entry point and rasteriser state so that no two
    /// of the renderer's pipelines share a label.
    pub fn build(&self, device: &wgpu::Device) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("{} {}", self.fragment, primitive_label(&self.primitive))),
            layout: Some(self.layout),
            vertex: wgpu::VertexState {
                module: self.module,
                entry_point: Some(self.vertex),
                compilation_options: Default::default(),
                buffers: self.buffers,
            },
            primitive: self.primitive,
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: self.samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: self.module,
                entry_point: Some(self.fragment),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: self.constants,
                    ..Default::default()
                },
                targets: self.targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// A pass drawn over a single-sampled frame (compare mode's right side, the visibility
/// buffer's shading): no depth, no vertex buffers; the vertex and fragment entry points, the
/// fragment stage's constants, and how it writes `target`.
pub fn overlay_pipeline(
    device: &wgpu::Device,
    (layout, module): (&wgpu::PipelineLayout, &wgpu::ShaderModule),
    (vertex, fragment): (&str, &str),
    constants: &[(&str, f64)],
    target: wgpu::ColorTargetState,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            targets: &[Some(target)],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// One view of a new single-level texture of `width` × `height` at `samples`.
pub fn attachment(
    device: &wgpu::Device,
    label: &str,
    (width, height, samples): (u32, u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// The view of a new single-sampled texture that one pass renders into and a later one
/// samples (compare mode's right side, the viewer's scaled frame).
pub fn sampled_target(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
) -> wgpu::TextureView {
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    attachment(device, label, (width, height, 1), format, usage)
}

/// A render pass over a finished, single-sampled frame in `view`: it keeps what is there and
/// draws over it, with no depth (compare mode's right side, the panel).
pub fn begin_overlay_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    label: &str,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A compute pipeline of one bind group.
pub fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    group: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    entry_point: &str,
) -> wgpu::ComputePipeline {
    compute_pipeline_in(device, label, &pipeline_layout(device, label, &[group]), module, entry_point)
}

/// A compute pipeline with a layout of several groups.
pub fn compute_pipeline_in(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry_point: &str,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        module,
        entry_point: Some(entry_point),
        compilation_options: Default::default(),
        cache: None,
    })
}

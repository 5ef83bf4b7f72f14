//! The one renderer behind the window, `tessera render`, the benchmark and the tests. It owns
//! the long-lived GPU state (layouts, pipelines for every technique, samplers); a [`GpuScene`]
//! holds one scene's buffers and textures; [`Renderer::render`] records one frame into any
//! texture view of the configured format.

pub mod material_gpu;
pub mod mesh_gpu;
pub mod shaders;
pub mod targets;
pub mod uniforms;

use std::collections::HashMap;

use anyhow::Result;
use glam::Mat4;

use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::scene::camera::Camera;
use crate::settings::{RenderSettings, Technique};
use material_gpu::GpuMaterial;
use mesh_gpu::GpuMesh;
pub use shaders::ShaderSource;
pub use targets::{FrameTargets, Offscreen};
use uniforms::FrameUniforms;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const SURFACE_SHADER: &str = "surface.wgsl";

#[derive(Clone, Debug)]
pub struct RendererConfig {
    /// The format of the views `render` draws into.
    pub color_format: wgpu::TextureFormat,
    /// MSAA samples wanted; the renderer takes the largest supported count up to this.
    pub msaa: u32,
    pub shaders: ShaderSource,
    /// Draw wireframes as line lists even where POLYGON_MODE_LINE exists (to test the fallback).
    pub force_line_list_wireframe: bool,
}

impl RendererConfig {
    pub fn new(color_format: wgpu::TextureFormat) -> Self {
        Self { color_format, msaa: 4, shaders: ShaderSource::default(), force_line_list_wireframe: false }
    }
}

/// How wireframes are drawn on this adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireframeMode {
    /// `PolygonMode::Line` on the triangle list.
    PolygonLine,
    /// A line list of every triangle edge, for adapters without POLYGON_MODE_LINE.
    LineList,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    technique: Technique,
    wireframe: bool,
    cull: bool,
}

/// What one frame drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Triangles submitted for rasterisation (for a line-list wireframe: the triangles whose
    /// edges were drawn).
    pub triangles: u64,
    pub draw_calls: u32,
}

/// What one frame draws: the scene, from where, and how.
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    pub scene: &'a GpuScene,
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
}

/// One scene's GPU resources.
pub struct GpuScene {
    pub mesh: GpuMesh,
    pub materials: Vec<GpuMaterial>,
}

impl GpuScene {
    pub fn texture_bytes(&self) -> u64 {
        self.materials.iter().map(|m| m.bytes).sum()
    }
}

pub struct Renderer {
    pub color_format: wgpu::TextureFormat,
    pub samples: u32,
    pub wireframe_mode: WireframeMode,
    shaders: ShaderSource,
    shader_stamp: Option<std::time::SystemTime>,
    material_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    has_16bit_norm: bool,
}

impl Renderer {
    pub fn new(gpu: &GpuContext, config: RendererConfig) -> Result<Self> {
        let device = &gpu.device;
        let samples = gpu.supported_samples(config.color_format, DEPTH_FORMAT, config.msaa);
        let wireframe_mode = if gpu.has_feature(wgpu::Features::POLYGON_MODE_LINE) && !config.force_line_list_wireframe
        {
            WireframeMode::PolygonLine
        } else {
            WireframeMode::LineList
        };
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let material_layout = material_gpu::bind_group_layout(device);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("surface"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Trilinear with 8× anisotropy: tiling materials are seen at grazing angles.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("material"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            anisotropy_clamp: 8,
            ..Default::default()
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &frame_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
            ],
        });
        let mut renderer = Self {
            color_format: config.color_format,
            samples,
            wireframe_mode,
            shaders: config.shaders,
            shader_stamp: None,
            material_layout,
            pipeline_layout,
            frame_buffer,
            frame_bind_group,
            pipelines: HashMap::new(),
            has_16bit_norm: gpu.has_feature(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM),
        };
        renderer.shader_stamp = renderer.shaders.modified(SURFACE_SHADER);
        renderer.pipelines = renderer.build_pipelines(gpu)?;
        log::info!("renderer: {:?}, {}× MSAA, wireframe by {:?}", renderer.color_format, samples, wireframe_mode);
        Ok(renderer)
    }

    /// Every technique's pipelines, compiled up front so that switching is instant (thesis 6.6).
    fn build_pipelines(&self, gpu: &GpuContext) -> Result<HashMap<PipelineKey, wgpu::RenderPipeline>> {
        let source = self.shaders.load_validated(SURFACE_SHADER)?;
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(SURFACE_SHADER),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let mut pipelines = HashMap::new();
        for technique in Technique::ALL {
            for wireframe in [false, true] {
                for cull in [true, false] {
                    let key = PipelineKey { technique, wireframe, cull };
                    pipelines.insert(key, self.build_pipeline(&gpu.device, &module, key));
                }
            }
        }
        Ok(pipelines)
    }

    fn build_pipeline(
        &self,
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        key: PipelineKey,
    ) -> wgpu::RenderPipeline {
        let fragment = match key.technique {
            Technique::BlinnPhong => "fs_blinn_phong",
            Technique::NormalMap => "fs_normal_map",
        };
        let line_list = key.wireframe && self.wireframe_mode == WireframeMode::LineList;
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("{} wire={} cull={}", key.technique.name(), key.wireframe, key.cull)),
            layout: Some(&self.pipeline_layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(mesh_gpu::VERTEX_LAYOUT)],
            },
            primitive: wgpu::PrimitiveState {
                topology: if line_list {
                    wgpu::PrimitiveTopology::LineList
                } else {
                    wgpu::PrimitiveTopology::TriangleList
                },
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: (key.cull && !line_list).then_some(wgpu::Face::Back),
                polygon_mode: if key.wireframe && !line_list {
                    wgpu::PolygonMode::Line
                } else {
                    wgpu::PolygonMode::Fill
                },
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: self.samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(fragment),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.color_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Rebuilds the pipelines if the shader files changed on disk (with `--shader-dir`). A
    /// broken edit is logged and the old pipelines stay. Returns whether anything reloaded.
    pub fn reload_shaders_if_changed(&mut self, gpu: &GpuContext) -> bool {
        let stamp = self.shaders.modified(SURFACE_SHADER);
        if stamp.is_none() || stamp == self.shader_stamp {
            return false;
        }
        self.shader_stamp = stamp;
        match self.build_pipelines(gpu) {
            Ok(p) => {
                self.pipelines = p;
                log::info!("shaders reloaded");
                true
            }
            Err(e) => {
                log::error!("shader reload failed, keeping the previous shaders: {e:#}");
                false
            }
        }
    }

    pub fn upload_scene(&self, gpu: &GpuContext, scene: &Scene) -> GpuScene {
        let mesh = GpuMesh::new(
            &gpu.device,
            &scene.mesh,
            &scene.part_materials,
            self.wireframe_mode == WireframeMode::LineList,
        );
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial::new(&gpu.device, &gpu.queue, &self.material_layout, m, self.has_16bit_norm))
            .collect();
        GpuScene { mesh, materials }
    }

    /// Records one frame into `view` (which must have `color_format` and the targets' size).
    /// Uniforms are written through the queue, so submit each frame before recording the next.
    pub fn render(
        &mut self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        frame: &Frame,
        targets: &FrameTargets,
        view: &wgpu::TextureView,
    ) -> FrameStats {
        let Frame { scene, camera, settings } = *frame;
        let aspect = targets.width as f32 / targets.height.max(1) as f32;
        let uniforms = FrameUniforms::new(camera, settings, Mat4::IDENTITY, aspect, self.color_format.is_srgb());
        gpu.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniforms));

        let [r, g, b, a] = settings.clear_color;
        let (attachment, resolve_target) = match &targets.msaa {
            Some(msaa) => (msaa, Some(view)),
            None => (view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("surface"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: attachment,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store: if resolve_target.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let key = PipelineKey {
            technique: settings.technique,
            wireframe: settings.wireframe,
            cull: settings.cull_back_faces,
        };
        pass.set_pipeline(&self.pipelines[&key]);
        pass.set_bind_group(0, &self.frame_bind_group, &[]);
        pass.set_vertex_buffer(0, scene.mesh.vertices.slice(..));
        let mut stats = FrameStats::default();
        let line_list = settings.wireframe && self.wireframe_mode == WireframeMode::LineList;
        match (&scene.mesh.line_indices, line_list) {
            (Some((lines, ranges)), true) => {
                pass.set_index_buffer(lines.slice(..), wgpu::IndexFormat::Uint32);
                for ((tri_range, material), range) in scene.mesh.parts.iter().zip(ranges) {
                    pass.set_bind_group(1, &scene.materials[*material].bind_group, &[]);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(tri_range.end - tri_range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
            _ => {
                pass.set_index_buffer(scene.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                for (range, material) in &scene.mesh.parts {
                    pass.set_bind_group(1, &scene.materials[*material].bind_group, &[]);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                    stats.triangles += u64::from(range.end - range.start) / 3;
                    stats.draw_calls += 1;
                }
            }
        }
        stats
    }
}

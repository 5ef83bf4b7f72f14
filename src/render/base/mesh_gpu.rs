//! A mesh's GPU buffers.

use std::collections::HashSet;
use std::ops::Range;

use wgpu::util::DeviceExt;

use crate::scene::mesh::{Mesh, Vertex};

pub const VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<Vertex>() as wgpu::BufferAddress,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4],
};

pub struct GpuMesh {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    /// Each part's index range in `indices`, with its material.
    pub parts: Vec<(Range<u32>, usize)>,
    /// Each part's range in `line_indices`: the wireframe for adapters without
    /// POLYGON_MODE_LINE, every triangle edge once.
    pub line_indices: Option<(wgpu::Buffer, Vec<Range<u32>>)>,
    pub triangles: u64,
    /// Mean world length per uv unit (`tess::patches::world_per_uv`), for bump mapping.
    pub world_per_uv: f32,
}

impl GpuMesh {
    pub fn new(device: &wgpu::Device, mesh: &Mesh, part_materials: &[usize], with_lines: bool) -> Self {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
        });
        let parts = mesh.parts.iter().zip(part_materials).map(|(p, &m)| (p.indices.clone(), m)).collect();
        let line_indices = with_lines.then(|| {
            let mut lines = Vec::new();
            let mut ranges = Vec::new();
            for part in &mesh.parts {
                let start = lines.len() as u32;
                let mut seen = HashSet::new();
                for t in mesh.indices[part.indices.start as usize..part.indices.end as usize].chunks_exact(3) {
                    for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                        if seen.insert((a.min(b), a.max(b))) {
                            lines.extend([a, b]);
                        }
                    }
                }
                ranges.push(start..lines.len() as u32);
            }
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh wireframe lines"),
                contents: bytemuck::cast_slice(&lines),
                usage: wgpu::BufferUsages::INDEX,
            });
            (buffer, ranges)
        });
        let world_per_uv = crate::tess::patches::world_per_uv(mesh);
        Self { vertices, indices, parts, line_indices, triangles: mesh.triangle_count() as u64, world_per_uv }
    }
}

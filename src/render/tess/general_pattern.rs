//! OpenGL's general triangle tessellator on the GPU (shaders/tess_general.wgsl): one compute
//! invocation per patch builds that patch's pattern from its own levels, in the same fixed
//! point as the CPU reference (`tess::general`), so the two agree to the bit. Each patch owns a
//! slice of the point and triangle buffers sized for the largest pattern.

use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

use crate::gpu::GpuContext;
use crate::gpu::read_buffer;
use crate::render::base::pipeline::{self, entry};
use crate::tess::general::{GeneralPattern, Spacing, TessLevels, point_from_fixed};

const WORKGROUP: u32 = 64;

/// The most points one patch has: all levels 64 (the outer ring's 192 and the inner rings').
pub const MAX_PATCH_POINTS: u32 = 3169;
/// The most triangles: a triangulated disc of V points, B of them on its boundary, has
/// 2V − B − 2, and B ≥ 3.
pub const MAX_PATCH_TRIANGLES: u32 = 2 * MAX_PATCH_POINTS - 5;

crate::gpu_struct! {
    /// One dispatch: how many patches, their spacing, and each patch's room.
    pub struct GeneralParams {
        pub patches: u32,
        /// `SPACING_*` below.
        pub spacing: u32,
        pub points_per_patch: u32,
        pub triangles_per_patch: u32,
    }
}

crate::gpu_struct! {
    /// A patch's levels as the shader reads them.
    pub struct PatchLevels {
        pub outer: [f32; 3],
        pub inner: f32,
    }
}

crate::gpu_struct! {
    /// What the shader made of a patch (counted past its room, so an overflow shows), and
    /// what its `pattern_counts` says it has (the adaptive draw allocates by that).
    pub struct PatchCounts {
        pub points: u32,
        pub triangles: u32,
        pub counted_points: u32,
        pub counted_triangles: u32,
    }
}

/// `params.spacing`'s values (`SPACING_*` in tess_general.wgsl).
pub const SPACING_EQUAL: u32 = 0;
pub const SPACING_FRACTIONAL_ODD: u32 = 1;
pub const SPACING_FRACTIONAL_EVEN: u32 = 2;

pub fn spacing_code(spacing: Spacing) -> u32 {
    match spacing {
        Spacing::Equal => SPACING_EQUAL,
        Spacing::FractionalOdd => SPACING_FRACTIONAL_ODD,
        Spacing::FractionalEven => SPACING_FRACTIONAL_EVEN,
    }
}

pub struct GeneralPatternPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl GeneralPatternPass {
    pub fn new(device: &wgpu::Device, source: &str) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let entries = [
            entry::uniform(0, c),
            entry::storage(1, c, true),
            entry::storage(2, c, false),
            entry::storage(3, c, false),
            entry::storage(4, c, false),
        ];
        let layout = pipeline::bind_group_layout(device, "general tessellation", &entries);
        let module = pipeline::shader_module(device, "tess_general.wgsl", source);
        let pipeline = pipeline::compute_pipeline(device, "general tessellation", &layout, &module, "build_general");
        Self { pipeline, layout }
    }

    /// Every patch's pattern in `spacing`, built on the GPU and read back (for tools and
    /// tests: it waits for the GPU).
    pub fn tessellate(
        &self,
        gpu: &GpuContext,
        spacing: Spacing,
        patches: &[TessLevels],
    ) -> Result<Vec<GeneralPattern>> {
        let device = &gpu.device;
        let n = patches.len() as u64;
        let storage = |label, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(4),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let points = storage("general points", n * u64::from(MAX_PATCH_POINTS) * 8);
        let triangles = storage("general triangles", n * u64::from(MAX_PATCH_TRIANGLES) * 12);
        let counts = storage("general counts", n * std::mem::size_of::<PatchCounts>() as u64);
        let levels: Vec<PatchLevels> = patches.iter().map(|l| PatchLevels { outer: l.outer, inner: l.inner }).collect();
        let params = GeneralParams {
            patches: patches.len() as u32,
            spacing: spacing_code(spacing),
            points_per_patch: MAX_PATCH_POINTS,
            triangles_per_patch: MAX_PATCH_TRIANGLES,
        };
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let params = init("general params", bytemuck::bytes_of(&params), wgpu::BufferUsages::UNIFORM);
        let levels_bytes: &[u8] = if levels.is_empty() { &[0; 16] } else { bytemuck::cast_slice(&levels) };
        let levels = init("general levels", levels_bytes, wgpu::BufferUsages::STORAGE);
        let resources = [&params, &levels, &points, &triangles, &counts].map(|b| b.as_entire_binding()).to_vec();
        let group = pipeline::bind_group(device, "general tessellation", &self.layout, resources);
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups((patches.len() as u32).div_ceil(WORKGROUP), 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        let read = |b: &wgpu::Buffer| read_buffer(device, &gpu.queue, b, b.size());
        let (counts, points, triangles) = (read(&counts)?, read(&points)?, read(&triangles)?);
        let counts: &[PatchCounts] = bytemuck::cast_slice(&counts);
        let (points, triangles): (&[[u32; 2]], &[[u32; 3]]) =
            (bytemuck::cast_slice(&points), bytemuck::cast_slice(&triangles));
        (0..patches.len()).map(|p| unpack(p, counts[p], points, triangles)).collect()
    }
}

/// Patch `p`'s pattern out of the dispatch's buffers.
fn unpack(p: usize, count: PatchCounts, points: &[[u32; 2]], triangles: &[[u32; 3]]) -> Result<GeneralPattern> {
    if count.points > MAX_PATCH_POINTS || count.triangles > MAX_PATCH_TRIANGLES {
        bail!("patch {p}: {} points and {} triangles, more than a patch's room", count.points, count.triangles);
    }
    if (count.counted_points, count.counted_triangles) != (count.points, count.triangles) {
        bail!(
            "patch {p}: pattern_counts says {} points and {} triangles, the tessellator made {} and {}",
            count.counted_points,
            count.counted_triangles,
            count.points,
            count.triangles
        );
    }
    let (pb, tb) = (p * MAX_PATCH_POINTS as usize, p * MAX_PATCH_TRIANGLES as usize);
    Ok(GeneralPattern {
        points: points[pb..pb + count.points as usize].iter().map(|&[u, v]| point_from_fixed(u, v)).collect(),
        triangles: triangles[tb..tb + count.triangles as usize].to_vec(),
    })
}

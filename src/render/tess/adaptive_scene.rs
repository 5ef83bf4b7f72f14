//! One scene's half of adaptive tessellation: the edges' levels, the counters, the emitted
//! lists and the draws, sized for a `Capacity`, and the ring that brings the counters back
//! without a wait.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use wgpu::util::DeviceExt;

use super::adaptive::*;
use super::displaced_points::DisplacedPoint;
use super::general_pattern::spacing_code;
use crate::gpu::GpuContext;
use crate::render::base::pipeline;
use crate::settings::AdaptiveTess;
use crate::tess::flatness::HeightRanges;
use crate::tess::patches::CanonicalEdge;

/// One scene's half: the edges' levels, the emitted lists and the draws.
pub struct AdaptiveScene {
    pub capacity: Capacity,
    edges: u32,
    patches: u32,
    /// (first patch, patches) of each part.
    parts: Vec<(u32, u32)>,
    buffers: Buffers,
    compute_group: wgpu::BindGroup,
    /// The domain pass's group 3, one per window of the displaced points.
    domain_groups: Vec<wgpu::BindGroup>,
    readback: CounterReadback,
}

/// The records a scene's adaptive buffers start from.
struct Records<'a> {
    edges: &'a [AdaptiveEdge],
    patches: &'a [AdaptivePatch],
}

/// One scene's buffers for adaptive mode: the edges' levels, the counters and draws, and the
/// emitted lists sized for a capacity.
struct Buffers {
    edges: wgpu::Buffer,
    patches: wgpu::Buffer,
    params: wgpu::Buffer,
    state: wgpu::Buffer,
    args: wgpu::Buffer,
    points: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// The domain pass's output, which the draws fetch: one `DisplacedPoint` per emitted point.
    displaced: wgpu::Buffer,
    /// Each (part, window)'s `DomainWindow`, `params_stride` apart.
    windows: wgpu::Buffer,
}

impl Buffers {
    fn new(device: &wgpu::Device, pass: &AdaptivePass, records: Records, parts: usize, c: Capacity) -> Self {
        let storage = |label, bytes: &[u8], size: usize| {
            let zeros = vec![0; size];
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() { &zeros } else { bytes },
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let edges = storage("adaptive edges", bytemuck::cast_slice(records.edges), size_of::<AdaptiveEdge>());
        let patches = storage("adaptive patches", bytemuck::cast_slice(records.patches), size_of::<AdaptivePatch>());
        let buffer = |label, size: u64, usage| {
            let size = size.max(16);
            device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
        };
        use wgpu::BufferUsages as U;
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        let args_bytes = parts as u64 * ARGS_STRIDE;
        let point_bytes = u64::from(c.point_room) * std::mem::size_of::<EmittedPoint>() as u64;
        let index_bytes = u64::from(c.triangle_room) * u64::from(c.indices_per_triangle) * 4;
        let displaced_bytes = u64::from(c.point_room) * std::mem::size_of::<DisplacedPoint>() as u64;
        let window_bytes = windows(c, pass.window_room).len().max(1) as u64 * pass.params_stride;
        Self {
            edges,
            patches,
            params: buffer("adaptive params", pass.params_stride * parts.max(1) as u64, U::UNIFORM | U::COPY_DST),
            state: buffer("adaptive state", counters + args_bytes, U::STORAGE | U::COPY_SRC | U::COPY_DST),
            args: buffer("adaptive draws", args_bytes, U::INDIRECT | U::STORAGE | U::COPY_DST),
            points: buffer("emitted points", point_bytes, U::STORAGE),
            indices: buffer("emitted indices", index_bytes, U::STORAGE | U::INDEX),
            displaced: buffer("adaptive displaced points", displaced_bytes, U::STORAGE | U::VERTEX),
            windows: buffer("adaptive domain windows", window_bytes, U::UNIFORM | U::COPY_DST),
        }
    }

    /// The compute passes' group 1, and the domain pass's group 3 for each window.
    fn bind_groups(
        &self,
        device: &wgpu::Device,
        pass: &AdaptivePass,
        mesh: MeshBuffers,
        windows: &[(u64, u64)],
    ) -> (wgpu::BindGroup, Vec<wgpu::BindGroup>) {
        let params = wgpu::BufferBinding {
            buffer: &self.params,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<AdaptiveParams>() as u64),
        };
        let resources = vec![
            wgpu::BindingResource::Buffer(params),
            mesh.vertices.as_entire_binding(),
            mesh.indices.as_entire_binding(),
            mesh.weld.as_entire_binding(),
            mesh.patches.as_entire_binding(),
            self.edges.as_entire_binding(),
            self.state.as_entire_binding(),
            self.points.as_entire_binding(),
            self.indices.as_entire_binding(),
            self.patches.as_entire_binding(),
        ];
        let compute = pipeline::bind_group(device, "adaptive tessellation", &pass.compute_layout, resources);
        let point_bytes = std::mem::size_of::<DisplacedPoint>() as u64;
        let window = |&(first, points): &(u64, u64)| {
            let slice = wgpu::BufferBinding {
                buffer: &self.displaced,
                offset: first * point_bytes,
                size: wgpu::BufferSize::new(points * point_bytes),
            };
            let uniform = wgpu::BufferBinding {
                buffer: &self.windows,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<DomainWindow>() as u64),
            };
            let entries = [
                (0, self.edges.as_entire_binding()),
                (1, self.points.as_entire_binding()),
                (2, self.patches.as_entire_binding()),
                (9, wgpu::BindingResource::Buffer(slice)),
                (11, wgpu::BindingResource::Buffer(uniform)),
            ]
            .map(|(binding, resource)| wgpu::BindGroupEntry { binding, resource });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("adaptive domain pass"),
                layout: &pass.domain_layout,
                entries: &entries,
            })
        };
        (compute, windows.iter().map(window).collect())
    }
}

/// The windows of the displaced points that one storage binding each can hold, as (first
/// point, points): one, unless the emitted lists have room for more points than `room`.
fn windows(c: Capacity, room: u64) -> Vec<(u64, u64)> {
    let total = u64::from(c.point_room);
    (0..total.div_ceil(room).max(1)).map(|w| (w * room, room.min(total - w * room))).collect()
}

impl AdaptiveScene {
    /// `ranges`: the heights each edge and patch can be displaced by (`tess::flatness`).
    pub fn new(
        gpu: &GpuContext,
        pass: &AdaptivePass,
        (mesh, canonical, ranges): (MeshBuffers, &[CanonicalEdge], &HeightRanges),
        parts: Vec<(u32, u32)>,
        capacity: Capacity,
    ) -> Self {
        let edges: Vec<AdaptiveEdge> = canonical
            .iter()
            .zip(&ranges.edges)
            .map(|(e, &[height_min, height_max])| AdaptiveEdge {
                start: e.start,
                end: e.end,
                level: 1.0,
                screen: 1.0,
                height_min,
                height_max,
            })
            .collect();
        let patches: Vec<AdaptivePatch> = ranges
            .patches
            .iter()
            .map(|&[height_min, height_max]| AdaptivePatch {
                height_min,
                height_max,
                inner: 1.0,
                first_point: 0,
                points: 0,
            })
            .collect();
        let records = Records { edges: &edges, patches: &patches };
        let buffers = Buffers::new(&gpu.device, pass, records, parts.len(), capacity);
        let windows = windows(capacity, pass.window_room);
        for (w, &(first, points)) in windows.iter().enumerate() {
            let u = DomainWindow { first_point: first as u32, points: points as u32 };
            gpu.queue.write_buffer(&buffers.windows, w as u64 * pass.params_stride, bytemuck::bytes_of(&u));
        }
        let (compute_group, domain_groups) = buffers.bind_groups(&gpu.device, pass, mesh, &windows);
        Self {
            capacity,
            edges: edges.len() as u32,
            patches: parts.iter().map(|p| p.1).sum(),
            parts,
            buffers,
            compute_group,
            domain_groups,
            readback: CounterReadback::default(),
        }
    }

    /// Writes the frame's parameters and resets the counters, through the queue (before the
    /// passes are submitted).
    pub fn write_params(
        &self,
        gpu: &GpuContext,
        adaptive: &AdaptivePass,
        tess: &AdaptiveTess,
        (cull_back, watertight): (bool, bool),
    ) {
        let c = self.capacity;
        for (i, &(first_patch, part_patches)) in self.parts.iter().enumerate() {
            let params = AdaptiveParams {
                first_patch,
                part_patches,
                part: i as u32,
                patches: self.patches,
                edges: self.edges,
                spacing: spacing_code(tess.spacing),
                cull_back: u32::from(cull_back),
                indices_per_triangle: c.indices_per_triangle,
                budget: c.budget,
                triangle_room: c.triangle_room,
                point_room: c.point_room,
                watertight: u32::from(watertight),
                cull_patches: u32::from(tess.cull_patches),
                inner_rule: inner_rule_code(tess.inner),
            };
            gpu.queue.write_buffer(
                &self.buffers.params,
                i as u64 * adaptive.params_stride,
                bytemuck::bytes_of(&params),
            );
        }
        gpu.queue.write_buffer(&self.buffers.state, 0, bytemuck::bytes_of(&AdaptiveCounters::reset()));
    }

    fn dispatch(
        &self,
        adaptive: &AdaptivePass,
        pass: &mut wgpu::ComputePass<'_>,
        (pipeline, part, invocations): (&wgpu::ComputePipeline, usize, u32),
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(1, &self.compute_group, &[(part as u64 * adaptive.params_stride) as u32]);
        pass.dispatch_workgroups(invocations.div_ceil(WORKGROUP), 1, 1);
    }

    /// The level pass: every edge's level, fitted to the budget.
    pub fn record_levels(&self, adaptive: &AdaptivePass, pass: &mut wgpu::ComputePass<'_>) {
        let p = adaptive.pipelines();
        self.dispatch(adaptive, pass, (&p.measure_edges, 0, self.edges));
        for _ in 0..BUDGET_ROUNDS {
            self.dispatch(adaptive, pass, (&p.count_patches, 0, self.patches));
            self.dispatch(adaptive, pass, (&p.fit_budget, 0, 1));
        }
        self.dispatch(adaptive, pass, (&p.scale_edges, 0, self.edges));
    }

    /// The pattern pass: each part's visible patches tessellated into the emitted lists, and
    /// its draw's arguments.
    pub fn record_patterns(&self, adaptive: &AdaptivePass, pass: &mut wgpu::ComputePass<'_>) {
        let p = adaptive.pipelines();
        for (i, &(_, n)) in self.parts.iter().enumerate() {
            self.dispatch(adaptive, pass, (&p.emit_patches, i, n));
            self.dispatch(adaptive, pass, (&p.close_part, i, 1));
        }
    }

    /// After the compute pass and before the draws: the draws' arguments into the indirect
    /// buffer.
    pub fn copy_args(&self, encoder: &mut wgpu::CommandEncoder) {
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        let (state, args) = (&self.buffers.state, &self.buffers.args);
        encoder.copy_buffer_to_buffer(state, counters, args, 0, args.size().min(state.size() - counters));
    }

    /// The counters into a readback slot, when one is free.
    pub fn copy_counters(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let counters = std::mem::size_of::<AdaptiveCounters>() as u64;
        self.readback.copy(device, encoder, &self.buffers.state, counters);
    }

    pub fn after_submit(&mut self) {
        self.readback.after_submit();
    }

    /// The newest counters that have come back, as stats (`wait`: wait for the GPU first).
    pub fn stats(&mut self, device: &wgpu::Device, wait: bool) -> Option<AdaptiveStats> {
        if wait && self.readback.pending() {
            let _ = device.poll(wgpu::PollType::wait_indefinitely());
        }
        self.readback.take().map(|c| AdaptiveStats::of(&c, self.capacity.triangle_room))
    }

    /// Records each part's domain pass, an indirect dispatch a window of the displaced points
    /// (the caller has set the pipeline and group 0; `bind_part` binds the part's material and
    /// draw groups, with the part's index).
    pub fn record_domain(
        &self,
        adaptive: &AdaptivePass,
        pass: &mut wgpu::ComputePass<'_>,
        mut bind_part: impl FnMut(&mut wgpu::ComputePass<'_>, usize),
    ) {
        for i in 0..self.parts.len() {
            bind_part(pass, i);
            for (w, group) in self.domain_groups.iter().enumerate() {
                let offset = (w as u64 * adaptive.params_stride) as u32;
                pass.set_bind_group(3, group, &[offset]);
                pass.dispatch_workgroups_indirect(&self.buffers.args, i as u64 * ARGS_STRIDE + DISPATCH_OFFSET);
            }
        }
    }

    /// Records each part's indirect draw of the displaced points (materials are bound by
    /// `bind_material`, with the part's index).
    pub fn record_draws(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        mut bind_material: impl FnMut(&mut wgpu::RenderPass<'_>, usize),
    ) {
        pass.set_vertex_buffer(0, self.buffers.displaced.slice(..));
        pass.set_index_buffer(self.buffers.indices.slice(..), wgpu::IndexFormat::Uint32);
        for i in 0..self.parts.len() {
            bind_material(pass, i);
            pass.draw_indexed_indirect(&self.buffers.args, i as u64 * ARGS_STRIDE);
        }
    }
}

const IDLE: u8 = 0;
const COPIED: u8 = 1;
const MAPPING: u8 = 2;
const READY: u8 = 3;
const RING: usize = 3;

/// A ring of small mappable buffers the counters are copied into, mapped asynchronously.
#[derive(Default)]
struct CounterReadback {
    slots: Vec<(wgpu::Buffer, Arc<AtomicU8>, u64)>,
    copies: u64,
}

impl CounterReadback {
    fn copy(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, state: &wgpu::Buffer, bytes: u64) {
        let idle = self.slots.iter().position(|s| s.1.load(Ordering::Acquire) == IDLE);
        let index = match idle {
            Some(i) => i,
            None if self.slots.len() < RING => {
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("adaptive counters readback"),
                    size: bytes,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                self.slots.push((buffer, Arc::new(AtomicU8::new(IDLE)), 0));
                self.slots.len() - 1
            }
            None => return,
        };
        self.copies += 1;
        let slot = &mut self.slots[index];
        encoder.copy_buffer_to_buffer(state, 0, &slot.0, 0, bytes);
        slot.2 = self.copies;
        slot.1.store(COPIED, Ordering::Release);
    }

    fn after_submit(&mut self) {
        for (buffer, state, _) in &self.slots {
            if state.load(Ordering::Acquire) == COPIED {
                state.store(MAPPING, Ordering::Release);
                let state = state.clone();
                buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
                });
            }
        }
    }

    fn pending(&self) -> bool {
        self.slots.iter().any(|s| matches!(s.1.load(Ordering::Acquire), COPIED | MAPPING))
    }

    /// The newest counters that arrived; older arrivals are dropped.
    fn take(&mut self) -> Option<AdaptiveCounters> {
        let ready = |s: &(wgpu::Buffer, Arc<AtomicU8>, u64)| s.1.load(Ordering::Acquire) == READY;
        let newest = self.slots.iter().filter(|s| ready(s)).map(|s| s.2).max()?;
        let mut out = None;
        for (buffer, state, copy) in self.slots.iter().filter(|s| ready(s)) {
            if *copy == newest {
                out = buffer.slice(..).get_mapped_range().ok().map(|d| bytemuck::pod_read_unaligned(&d[..]));
            }
            buffer.unmap();
            state.store(IDLE, Ordering::Release);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_windows_cover_the_room_in_order_each_within_a_binding() {
        let capacity = |point_room| Capacity { budget: 0, triangle_room: 0, point_room, indices_per_triangle: 3 };
        for (room, window, count) in [(2_107_392, 2_097_152, 2), (2_097_152, 2_097_152, 1), (100, 16, 7), (3, 4, 1)] {
            let w = windows(capacity(room), window);
            assert_eq!(w.len(), count, "{room} in {window}");
            let mut next = 0;
            for &(first, points) in &w {
                assert_eq!(first, next);
                assert!(points > 0 && points <= window);
                next += points;
            }
            assert_eq!(next, u64::from(room));
        }
    }
}

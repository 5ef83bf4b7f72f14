//! Group 0 of every surface shader: the frame uniforms, the material samplers and the main
//! pass's page-request buffer.

use crate::render::base::pipeline::{self, entry};
use crate::render::base::uniforms::FrameUniforms;
use crate::render::materials::feedback::{self, FeedbackSource};

/// Group 0 of every surface shader: the frame uniforms, the material samplers and, where the
/// main pass writes the virtual textures' page requests, their buffer; once for the main pass
/// and once for the separate feedback pass (whose LOD offset differs).
pub(in crate::render) struct FrameBindings {
    pub layout: wgpu::BindGroupLayout,
    pub buffer: wgpu::Buffer,
    pub group: wgpu::BindGroup,
    pub feedback_buffer: wgpu::Buffer,
    pub feedback_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    probe_sampler: wgpu::Sampler,
    /// The main pass's page requests (binding 3), with `FeedbackSource::MainPass`.
    pub requests: Option<wgpu::Buffer>,
}

impl FrameBindings {
    pub fn new(device: &wgpu::Device, anisotropy: u16, source: FeedbackSource) -> Self {
        let all = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let mut entries =
            vec![entry::uniform(0, all), entry::filtering_sampler(1, all), entry::filtering_sampler(2, all)];
        if source == FeedbackSource::MainPass {
            entries.push(entry::storage(3, wgpu::ShaderStages::FRAGMENT, false));
        }
        let layout = pipeline::bind_group_layout(device, "frame", &entries);
        // Trilinear and anisotropic (8× by default): tiling materials are seen at grazing angles.
        // The probe sampler is trilinear only: its lookups filter anisotropically themselves.
        let sampler = material_sampler(device, "material", anisotropy.clamp(1, 16));
        let probe_sampler = material_sampler(device, "material probes", 1);
        let uniforms = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let (buffer, feedback_buffer) = (uniforms("frame uniforms"), uniforms("feedback frame uniforms"));
        let requests = (source == FeedbackSource::MainPass).then(|| request_buffer(device, 1));
        let samplers = [&sampler, &probe_sampler];
        let group = frame_group(device, &layout, (&buffer, samplers, requests.as_ref()));
        let feedback_group = frame_group(device, &layout, (&feedback_buffer, samplers, requests.as_ref()));
        Self { layout, buffer, group, feedback_buffer, feedback_group, sampler, probe_sampler, requests }
    }

    /// The page-request buffer, with room for `slots` requests (remade, and the groups with
    /// it, where it has less); `None` without `FeedbackSource::MainPass`.
    pub fn requests_for(&mut self, device: &wgpu::Device, slots: u64) -> Option<wgpu::Buffer> {
        let old = self.requests.as_ref()?;
        if old.size() < slots * u64::from(feedback::REQUEST_BYTES) {
            let requests = request_buffer(device, slots);
            let samplers = [&self.sampler, &self.probe_sampler];
            self.group = frame_group(device, &self.layout, (&self.buffer, samplers, Some(&requests)));
            self.feedback_group = frame_group(device, &self.layout, (&self.feedback_buffer, samplers, Some(&requests)));
            self.requests = Some(requests);
        }
        self.requests.clone()
    }
}

/// A repeating, trilinear sampler of the material maps, anisotropic up to `anisotropy`.
fn material_sampler(device: &wgpu::Device, label: &str, anisotropy: u16) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        anisotropy_clamp: anisotropy,
        ..Default::default()
    })
}

fn request_buffer(device: &wgpu::Device, slots: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("vt page requests"),
        size: slots.max(1) * u64::from(feedback::REQUEST_BYTES),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn frame_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    (uniforms, [sampler, probe_sampler], requests): (&wgpu::Buffer, [&wgpu::Sampler; 2], Option<&wgpu::Buffer>),
) -> wgpu::BindGroup {
    let mut resources = vec![
        uniforms.as_entire_binding(),
        wgpu::BindingResource::Sampler(sampler),
        wgpu::BindingResource::Sampler(probe_sampler),
    ];
    resources.extend(requests.map(wgpu::Buffer::as_entire_binding));
    pipeline::bind_group(device, "frame", layout, resources)
}

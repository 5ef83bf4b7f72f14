//! A material's textures on the GPU and the bind group that exposes them to the shaders.

use std::borrow::Cow;

use wgpu::util::DeviceExt;

use crate::render::base::pipeline::{self, entry};
use crate::render::tess::height_atlas::AtlasLayout;

use crate::render::base::uniforms::{MaterialUniforms, SPECULAR_COLOR};
use crate::scene::material::Material;
use crate::texture::{MapKind, TextureData};

pub fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let all = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
    let map = |binding| entry::texture_2d(binding, all, entry::FLOAT);
    pipeline::bind_group_layout(device, "material", &[entry::uniform(0, all), map(1), map(2), map(3), map(4), map(5)])
}

/// The GPU format of a map. Height keeps 16 bits where the adapter can filter R16Unorm, and
/// falls back to R16Float (11 significant bits) where it cannot.
pub fn map_format(kind: MapKind, has_16bit_norm: bool) -> wgpu::TextureFormat {
    match kind {
        MapKind::Color => wgpu::TextureFormat::Rgba8UnormSrgb,
        MapKind::Normal | MapKind::Specular => wgpu::TextureFormat::Rgba8Unorm,
        MapKind::Height if has_16bit_norm => wgpu::TextureFormat::R16Unorm,
        MapKind::Height => wgpu::TextureFormat::R16Float,
    }
}

/// f32 to IEEE half, rounding to nearest; heights are in 0..=1, so no infinities or NaNs.
fn f16_bits(v: f32) -> u16 {
    let bits = v.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exp = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mant = bits & 0x7f_ffff;
    if exp <= 0 {
        if exp < -10 {
            return sign;
        }
        let m = (mant | 0x80_0000) >> (1 - exp);
        return sign | ((m + 0x1000) >> 13) as u16;
    }
    sign | (((exp as u32) << 10) + ((mant + 0x1000) >> 13)) as u16
}

pub struct GpuTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

/// A level's bytes in the GPU format: R16Float heights are converted from the 16-bit data.
pub(super) fn gpu_bytes(format: wgpu::TextureFormat, bytes: &[u8]) -> Cow<'_, [u8]> {
    if format == wgpu::TextureFormat::R16Float {
        bytes
            .chunks_exact(2)
            .flat_map(|b| f16_bits(f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0).to_le_bytes())
            .collect::<Vec<u8>>()
            .into()
    } else {
        bytes.into()
    }
}

fn write_level(
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    data: &TextureData,
    level: usize,
    target: (u32, wgpu::Origin3d),
) {
    let (w, h) = data.mip_size(level);
    queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture, mip_level: target.0, origin: target.1, aspect: wgpu::TextureAspect::All },
        &gpu_bytes(texture.format(), &data.mips[level]),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w * data.bytes_per_texel()),
            rows_per_image: Some(h),
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
}

fn create_texture(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    levels: u32,
    format: wgpu::TextureFormat,
) -> GpuTexture {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    GpuTexture { texture, view }
}

pub fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &TextureData,
    has_16bit_norm: bool,
    label: &str,
) -> GpuTexture {
    let format = map_format(data.kind, has_16bit_norm);
    let gpu = create_texture(device, label, (data.width, data.height), data.mips.len() as u32, format);
    for level in 0..data.mips.len() {
        write_level(queue, &gpu.texture, data, level, (level as u32, wgpu::Origin3d::ZERO));
    }
    gpu
}

/// The height pyramid as one single-level atlas (see `height_atlas`), and where its levels are.
fn upload_height_atlas(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &TextureData,
    has_16bit_norm: bool,
    label: &str,
) -> (GpuTexture, AtlasLayout) {
    let levels = data.mips.len() as u32;
    let layout = AtlasLayout::new(data.width, data.height, levels, device.limits().max_texture_dimension_2d);
    let format = map_format(data.kind, has_16bit_norm);
    let gpu = create_texture(device, label, (layout.width, layout.height), 1, format);
    for (i, &(x, y)) in layout.origins.iter().enumerate() {
        let level = layout.first_level as usize + i;
        write_level(queue, &gpu.texture, data, level, (0, wgpu::Origin3d { x, y, z: 0 }));
    }
    (gpu, layout)
}

pub struct GpuMaterial {
    pub name: String,
    pub maps: [GpuTexture; 4],
    /// The height pyramid in one level, for the displaced draw's vertex stage.
    pub height_atlas: GpuTexture,
    pub bind_group: wgpu::BindGroup,
    /// Bytes of texture memory the maps hold, mips included.
    pub bytes: u64,
}

impl GpuMaterial {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        material: &Material,
        has_16bit_norm: bool,
    ) -> Self {
        let maps = [&material.color, &material.normal, &material.specular, &material.height].map(|t| {
            upload_texture(device, queue, t, has_16bit_norm, &format!("{} {}", material.name, t.kind.label()))
        });
        let label = format!("{} height atlas", material.name);
        let (height_atlas, atlas) = upload_height_atlas(device, queue, &material.height, has_16bit_norm, &label);
        let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material uniforms"),
            contents: bytemuck::bytes_of(&MaterialUniforms {
                specular_color: SPECULAR_COLOR,
                height_first_level: atlas.first_level,
                height_size: [material.height.width, material.height.height],
                height_levels: atlas.levels,
                _pad: 0,
            }),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let mut resources = vec![uniforms.as_entire_binding()];
        resources
            .extend(maps.iter().map(|m| &m.view).chain([&height_atlas.view]).map(wgpu::BindingResource::TextureView));
        let bind_group = pipeline::bind_group(device, &material.name, layout, resources);
        let atlas_bytes =
            u64::from(atlas.width) * u64::from(atlas.height) * u64::from(material.height.bytes_per_texel());
        let bytes = [&material.color, &material.normal, &material.specular, &material.height]
            .iter()
            .map(|t| t.mips.iter().map(|m| m.len() as u64).sum::<u64>())
            .sum::<u64>()
            + atlas_bytes;
        Self { name: material.name.clone(), maps, height_atlas, bind_group, bytes }
    }
}

#[cfg(test)]
mod tests {
    use super::f16_bits;

    #[test]
    fn half_conversion_matches_known_values() {
        assert_eq!(f16_bits(0.0), 0);
        assert_eq!(f16_bits(1.0), 0x3c00);
        assert_eq!(f16_bits(0.5), 0x3800);
        assert_eq!(f16_bits(0.333_333_34), 0x3555);
        // Smallest normal and a subnormal.
        assert_eq!(f16_bits(6.103_515_6e-5), 0x0400);
        assert_eq!(f16_bits(5.960_464_5e-8), 0x0001);
    }
}

//! Copying a rendered texture back to the CPU, for PNG output, screenshots and frame tests.

use anyhow::{Result, anyhow, bail};

/// Tightly packed 8-bit RGBA pixels, rows top to bottom.
pub struct ReadbackImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl ReadbackImage {
    pub fn to_image(&self) -> image::RgbaImage {
        image::RgbaImage::from_raw(self.width, self.height, self.rgba.clone())
            .expect("readback holds width * height * 4 bytes")
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }
}

/// Reads mip 0 of an RGBA8 or BGRA8 texture (either colour space: the bytes are returned as
/// stored) and waits for the copy. BGRA is swizzled to RGBA so callers see one layout.
pub fn read_texture_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<ReadbackImage> {
    let format = texture.format();
    let swizzle = match format {
        wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => false,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => true,
        other => bail!("cannot read back a {other:?} texture as RGBA8"),
    };
    let (width, height) = (texture.width(), texture.height());
    let unpadded = width * 4;
    let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);

    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("waiting for the GPU failed: {e}"))?;
    rx.recv()
        .map_err(|_| anyhow!("readback callback never ran"))?
        .map_err(|e| anyhow!("mapping the readback buffer failed: {e}"))?;

    let mut rgba = Vec::with_capacity((unpadded * height) as usize);
    {
        let data = slice.get_mapped_range().map_err(|e| anyhow!("reading the readback buffer failed: {e:?}"))?;
        for row in data.chunks_exact(padded as usize) {
            rgba.extend_from_slice(&row[..unpadded as usize]);
        }
    }
    buffer.unmap();
    if swizzle {
        for px in rgba.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    Ok(ReadbackImage { width, height, rgba })
}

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

    /// Box-filtered to half the size (each output pixel the rounded mean of four, in the stored
    /// bytes): a reference rendered at twice the size, with its aliasing averaged out.
    pub fn half(&self) -> ReadbackImage {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                for c in 0..4 {
                    let at = |dx: u32, dy: u32| u32::from(self.pixel(2 * x + dx, 2 * y + dy)[c]);
                    rgba.push(((at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1) + 2) / 4) as u8);
                }
            }
        }
        ReadbackImage { width: w, height: h, rgba }
    }

    /// Pixels that differ from `background`.
    pub fn covered(&self, background: [u8; 4]) -> Vec<bool> {
        self.rgba.chunks_exact(4).map(|p| p != background).collect()
    }
}

/// Reads mip 0 of an RGBA8 or BGRA8 texture (either colour space: the bytes are returned as
/// stored) and waits for the copy. BGRA is swizzled to RGBA so callers see one layout.
pub fn read_texture_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<ReadbackImage> {
    let readback = PendingReadback::new(device, texture)?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    readback.record(&mut encoder, texture);
    queue.submit([encoder.finish()]);
    readback.finish(device)
}

/// A texture's copy on its way to the CPU: recorded into some encoder (a frame's, so that a
/// window's frame is copied before it is presented), read once that is submitted.
pub struct PendingReadback {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
    swizzle: bool,
}

impl PendingReadback {
    /// The buffer for mip 0 of `texture`, an RGBA8 or BGRA8 texture of either colour space.
    pub fn new(device: &wgpu::Device, texture: &wgpu::Texture) -> Result<Self> {
        let swizzle = match texture.format() {
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => false,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => true,
            other => bail!("cannot read back a {other:?} texture as RGBA8"),
        };
        let (width, height) = (texture.width(), texture.height());
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self { buffer, width, height, padded_row, swizzle })
    }

    /// Records the copy of `texture` (the one given to [`new`](Self::new)).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
    }

    /// After the copy was submitted: waits for it and returns the pixels, rows unpadded and
    /// BGRA swizzled to RGBA.
    pub fn finish(self, device: &wgpu::Device) -> Result<ReadbackImage> {
        let slice = self.buffer.slice(..);
        map_and_wait(device, &slice)?;
        let unpadded = (self.width * 4) as usize;
        let mut rgba = Vec::with_capacity(unpadded * self.height as usize);
        {
            let data = slice.get_mapped_range().map_err(|e| anyhow!("reading the readback buffer failed: {e:?}"))?;
            for row in data.chunks_exact(self.padded_row as usize) {
                rgba.extend_from_slice(&row[..unpadded]);
            }
        }
        self.buffer.unmap();
        if self.swizzle {
            for px in rgba.chunks_exact_mut(4) {
                px.swap(0, 2);
            }
        }
        Ok(ReadbackImage { width: self.width, height: self.height, rgba })
    }
}

/// The first `bytes` of `buffer` (which must allow COPY_SRC), copied out and waited for: for
/// tools and tests, never on a frame's path.
pub fn read_buffer(device: &wgpu::Device, queue: &wgpu::Queue, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("buffer readback"),
        size: bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
    queue.submit([encoder.finish()]);
    let slice = staging.slice(..);
    map_and_wait(device, &slice)?;
    let data = slice.get_mapped_range().map_err(|e| anyhow!("reading the readback buffer failed: {e:?}"))?.to_vec();
    staging.unmap();
    Ok(data)
}

/// Maps `slice` for reading, after its copy was submitted, and waits until it is.
fn map_and_wait(device: &wgpu::Device, slice: &wgpu::BufferSlice<'_>) -> Result<()> {
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("waiting for the GPU failed: {e}"))?;
    rx.recv()
        .map_err(|_| anyhow!("readback callback never ran"))?
        .map_err(|e| anyhow!("mapping the readback buffer failed: {e}"))
}

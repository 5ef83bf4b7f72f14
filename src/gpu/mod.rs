//! The GPU context: instance, adapter, device and queue, with every uncaptured wgpu error
//! recorded so that tests (and the CLI) can fail on it instead of only logging it.

mod backend;
pub mod layout;
mod readback;

pub use backend::Backend;
pub use readback::{PendingReadback, ReadbackImage, read_buffer, read_texture_rgba8};

use std::sync::{Arc, Mutex};

use anyhow::{Result, anyhow, bail};

/// Optional features tessera uses when the adapter has them; everything works without them.
const WANTED_FEATURES: wgpu::Features = wgpu::Features::POLYGON_MODE_LINE
    .union(wgpu::Features::TIMESTAMP_QUERY)
    .union(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM)
    .union(wgpu::Features::SHADER_EARLY_DEPTH_TEST);

pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    errors: Arc<Mutex<Vec<String>>>,
}

impl GpuContext {
    /// A context without a surface, for `render`, `bench` and the tests, on the backend
    /// [`Backend::Auto`] finds.
    pub fn headless() -> Result<Self> {
        Self::headless_on(Backend::Auto)
    }

    /// A context without a surface on `backend`.
    pub fn headless_on(backend: Backend) -> Result<Self> {
        Self::first_that_serves(backend, |backends| Self::with_instance(Self::instance(backends, None), None))
    }

    /// The first of `backend`'s tries that `open` makes a context of, or the last one's error.
    pub fn first_that_serves<T>(backend: Backend, mut open: impl FnMut(wgpu::Backends) -> Result<T>) -> Result<T> {
        let mut last = None;
        for backends in backend.tries() {
            match open(backends) {
                Ok(t) => return Ok(t),
                Err(e) => last = Some(e),
            }
        }
        Err(last.unwrap_or_else(|| anyhow!("no backend to try")))
    }

    /// An instance on `backends`, with `WGPU_*` flags from the environment; `display` is the
    /// window system's connection, which GL needs in order to present.
    pub fn instance(
        backends: wgpu::Backends,
        display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>,
    ) -> wgpu::Instance {
        let mut desc = match display {
            Some(display) => wgpu::InstanceDescriptor::new_with_display_handle_from_env(display),
            None => wgpu::InstanceDescriptor::new_without_display_handle_from_env(),
        };
        desc.backends = backends;
        wgpu::Instance::new(desc)
    }

    /// A context whose adapter can present to `surface`, created from `instance`.
    pub fn with_instance(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<Self> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| {
            anyhow!(
                "no usable GPU adapter ({e}); on a Linux machine without a GPU install Mesa's \
                 lavapipe (Debian: mesa-vulkan-drivers)"
            )
        })?;
        if let Some(what) = backend::missing(&adapter.get_downlevel_capabilities()) {
            let info = adapter.get_info();
            bail!("the GPU adapter {} ({:?}) lacks {what}", info.name, info.backend);
        }
        let features = adapter.features() & WANTED_FEATURES;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tessera"),
            required_features: features,
            // The adapter's own limits: tessellation and virtual texturing need large storage
            // buffers, and asking for less than the adapter has only hides what it can do.
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| anyhow!("the GPU adapter {} refused a device: {e}", adapter.get_info().name))?;

        let errors: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            log::error!("wgpu: {error}");
            sink.lock().unwrap_or_else(|p| p.into_inner()).push(error.to_string());
        }));
        let info = adapter.get_info();
        log::info!("GPU adapter: {} ({:?}, {:?})", info.name, info.backend, info.device_type);
        Ok(Self { instance, adapter, device, queue, errors })
    }

    /// A short description of the adapter for stats and logs, such as `llvmpipe (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    pub fn has_feature(&self, feature: wgpu::Features) -> bool {
        self.device.features().contains(feature)
    }

    /// Waits for all submitted work and returns the wgpu errors raised since the last call.
    pub fn take_errors(&self) -> Vec<String> {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
        std::mem::take(&mut *self.errors.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Fails with every wgpu error raised since the last check, so no validation error goes
    /// unnoticed in `render`, `bench` or a test.
    pub fn check_errors(&self) -> Result<()> {
        let errors = self.take_errors();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(anyhow!("wgpu reported {} error(s): {}", errors.len(), errors.join(" | ")))
        }
    }

    /// The largest MSAA sample count (up to `wanted`) that both formats support.
    pub fn supported_samples(&self, color: wgpu::TextureFormat, depth: wgpu::TextureFormat, wanted: u32) -> u32 {
        let c = self.adapter.get_texture_format_features(color).flags;
        let d = self.adapter.get_texture_format_features(depth).flags;
        [16, 8, 4, 2]
            .into_iter()
            .find(|&n| n <= wanted && c.sample_count_supported(n) && d.sample_count_supported(n))
            .unwrap_or(1)
    }
}

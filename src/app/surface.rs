//! The window's surface: its format, its configuration, and what to do when it goes out of
//! date or is lost.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use winit::window::Window;

use crate::gpu::GpuContext;

/// The environment variable that injects surface faults (`outdated@5,lost@10`: at the given
/// frame the viewer acts as if the surface had reported the fault; `uncopyable`: as if its
/// textures could not be copied from). X servers do not lose surfaces on request, and
/// lavapipe's can be copied from, so this is how the window test drives those paths.
pub const FAULTS_VAR: &str = "TESSERA_SURFACE_FAULTS";

/// A fault the surface can report instead of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceFault {
    Outdated,
    Lost,
}

/// What `FAULTS_VAR` injects.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SurfaceFaults {
    /// Faults and the frames they are injected at.
    pub at: Vec<(u64, SurfaceFault)>,
    /// Screenshots take the path of a surface that cannot be copied from.
    pub uncopyable: bool,
    /// Frames are presented no sooner than this (`TESSERA_SLOW_FRAMES`).
    pub slow: super::slow::SlowFrames,
}

/// `outdated@5,lost@10,uncopyable` → the faults.
pub fn parse_faults(text: &str) -> Result<SurfaceFaults> {
    let fault = |item: &str| -> Option<(u64, SurfaceFault)> {
        let (name, frame) = item.trim().split_once('@')?;
        let fault = match name {
            "outdated" => SurfaceFault::Outdated,
            "lost" => SurfaceFault::Lost,
            _ => return None,
        };
        Some((frame.parse().ok()?, fault))
    };
    let mut faults = SurfaceFaults::default();
    for item in text.split(',').filter(|item| !item.trim().is_empty()) {
        if item.trim() == "uncopyable" {
            faults.uncopyable = true;
            continue;
        }
        let f = fault(item)
            .ok_or_else(|| anyhow!("{FAULTS_VAR}: {item:?} is not outdated@FRAME, lost@FRAME or uncopyable"))?;
        faults.at.push(f);
    }
    Ok(faults)
}

/// What to do with the result of asking the surface for the next frame.
enum SurfaceAction {
    /// Draw into the texture.
    Draw(wgpu::SurfaceTexture),
    /// Draw into it, then configure the surface again (it no longer matches the window).
    DrawThenReconfigure(wgpu::SurfaceTexture),
    /// Configure the surface again and skip this frame.
    Reconfigure,
    /// Create the surface anew, configure it, and skip this frame.
    Recreate,
    /// Skip this frame and try again with the next.
    Skip(&'static str),
}

impl SurfaceAction {
    fn of(result: wgpu::CurrentSurfaceTexture) -> Self {
        use wgpu::CurrentSurfaceTexture as C;
        match result {
            C::Success(f) => SurfaceAction::Draw(f),
            C::Suboptimal(f) => SurfaceAction::DrawThenReconfigure(f),
            C::Outdated => SurfaceAction::Reconfigure,
            C::Lost => SurfaceAction::Recreate,
            C::Timeout => SurfaceAction::Skip("timeout"),
            C::Occluded => SurfaceAction::Skip("occluded"),
            C::Validation => SurfaceAction::Skip("validation"),
        }
    }

    fn of_fault(fault: SurfaceFault) -> Self {
        match fault {
            SurfaceFault::Outdated => SurfaceAction::Reconfigure,
            SurfaceFault::Lost => SurfaceAction::Recreate,
        }
    }
}

/// The window's surface, kept configured to the window's size.
pub struct WindowSurface {
    /// The frame submitted and not yet presented. First, so that it is dropped before the
    /// surface it came from, which refuses to go while a texture of its is held.
    in_flight: Option<InFlight>,
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    pub config: wgpu::SurfaceConfiguration,
    /// The format the scene is drawn in: the surface's format seen through an sRGB view
    /// where the adapter allows it.
    pub scene_format: wgpu::TextureFormat,
    /// Its textures can be copied from, so a screenshot copies the frame the window shows.
    pub copyable: bool,
    /// What the surface does for want of a feature, in words, for the panel.
    pub workaround: Option<String>,
    /// The surface no longer matches the window: configure it after this frame's present.
    reconfigure_after_present: bool,
    /// Faults still to inject, by frame (`FAULTS_VAR`).
    faults: Vec<(u64, SurfaceFault)>,
    /// The size of the last frame presented, logged when it changes: the window shows a frame
    /// of its new size only from then on (the window test waits for it).
    presented: (u32, u32),
    /// How slow frames are made on purpose.
    slow: super::slow::SlowFrames,
}

/// A frame whose work was submitted, presented once the work is done (and not before its
/// time, where frames are slowed on purpose). Until then the event loop goes on, so input is
/// taken as it comes however slow the frame: a software adapter's present would otherwise
/// wait for the frame's work on the event loop's thread.
struct InFlight {
    frame: wgpu::SurfaceTexture,
    done: Arc<AtomicBool>,
    not_before: Instant,
}

impl WindowSurface {
    /// Picks the formats, checks that a frame of the window's size fits the adapter, and
    /// configures the surface.
    pub fn new(
        window: Arc<Window>,
        surface: wgpu::Surface<'static>,
        gpu: &GpuContext,
        msaa: u32,
        faults: SurfaceFaults,
    ) -> Result<Self> {
        let caps = surface.get_capabilities(&gpu.adapter);
        // The scene is shaded in linear light and wants the hardware's sRGB encoding; egui
        // blends in gamma space, as it is designed to. So the swapchain is a plain format seen
        // through an sRGB view for the scene, where the adapter allows surface view formats.
        let view_formats_ok =
            gpu.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::SURFACE_VIEW_FORMATS);
        let plain = caps.formats.iter().copied().find(|f| !f.is_srgb() && f.add_srgb_suffix() != *f);
        let (format, scene_format) = match plain {
            Some(f) if view_formats_ok => (f, f.add_srgb_suffix()),
            _ => {
                let f = caps
                    .formats
                    .iter()
                    .copied()
                    .find(wgpu::TextureFormat::is_srgb)
                    .or_else(|| caps.formats.first().copied())
                    .ok_or_else(|| anyhow!("the window surface supports no format on {}", gpu.adapter_name()))?;
                (f, f)
            }
        };
        let workaround = (scene_format == format).then(|| {
            let w = if format.is_srgb() {
                format!("no surface view formats: the panel blends in {format:?}, not in gamma space")
            } else {
                format!("no sRGB surface format: the scene is written to {format:?} without sRGB encoding")
            };
            log::warn!("on {}: {w}", gpu.adapter_name());
            w
        });
        let size = window.inner_size();
        let copyable = caps.usages.contains(wgpu::TextureUsages::COPY_SRC) && !faults.uncopyable;
        let copy = if copyable { wgpu::TextureUsages::COPY_SRC } else { wgpu::TextureUsages::empty() };
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | copy,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: if scene_format != format { vec![scene_format] } else { vec![] },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        // A window larger than the adapter's textures or the target budget is one error line.
        crate::render::record::targets::check_frame_size(gpu, scene_format, msaa, config.width, config.height, false)?;
        surface.configure(&gpu.device, &config);
        Ok(Self {
            window,
            surface,
            config,
            scene_format,
            copyable,
            workaround,
            reconfigure_after_present: false,
            faults: faults.at,
            presented: (0, 0),
            in_flight: None,
            slow: faults.slow,
        })
    }

    /// Configures the surface for a new window size; false when nothing changed. Minimised
    /// windows report 0×0: the old configuration stays until they come back.
    pub fn resize(&mut self, gpu: &GpuContext, width: u32, height: u32) -> bool {
        if width == 0 || height == 0 || (width, height) == (self.config.width, self.config.height) {
            return false;
        }
        self.finish(gpu);
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&gpu.device, &self.config);
        true
    }

    /// The surface's next texture, or `None` for a frame to skip, after mending the surface
    /// where it has gone out of date or been lost.
    pub fn acquire(&mut self, gpu: &GpuContext, frame: u64) -> Result<Option<wgpu::SurfaceTexture>> {
        self.finish(gpu);
        let action = match self.faults.iter().position(|&(at, _)| at <= frame) {
            Some(i) => {
                let (_, fault) = self.faults.remove(i);
                log::info!("injected surface fault at frame {frame}: {fault:?}");
                SurfaceAction::of_fault(fault)
            }
            None => SurfaceAction::of(self.surface.get_current_texture()),
        };
        Ok(match action {
            SurfaceAction::Draw(f) => Some(f),
            SurfaceAction::DrawThenReconfigure(f) => {
                self.reconfigure_after_present = true;
                Some(f)
            }
            SurfaceAction::Reconfigure => {
                log::info!("surface out of date: configured again");
                self.surface.configure(&gpu.device, &self.config);
                None
            }
            SurfaceAction::Recreate => {
                log::warn!("surface lost: created again");
                self.surface = gpu
                    .instance
                    .create_surface(self.window.clone())
                    .context("cannot create the window's surface again")?;
                self.surface.configure(&gpu.device, &self.config);
                None
            }
            SurfaceAction::Skip(why) => {
                log::debug!("no frame this time: {why}");
                None
            }
        })
    }

    /// Presents `frame`, begun at `started` and drawing `triangles`, once the work submitted
    /// so far is done (and, where frames are slowed, their time has passed since `started`);
    /// [`try_present`](Self::try_present) looks.
    pub fn present_when_done(
        &mut self,
        gpu: &GpuContext,
        frame: wgpu::SurfaceTexture,
        (started, triangles): (Instant, u64),
    ) {
        self.finish(gpu);
        let not_before = started + self.slow.least(triangles);
        let done = Arc::new(AtomicBool::new(false));
        let flag = done.clone();
        gpu.queue.on_submitted_work_done(move || flag.store(true, Ordering::Release));
        self.in_flight = Some(InFlight { frame, done, not_before });
        self.try_present(gpu);
    }

    /// Presents the frame in flight if its work is done and its time has come; whether no
    /// frame is left in flight.
    pub fn try_present(&mut self, gpu: &GpuContext) -> bool {
        let Some(f) = &self.in_flight else { return true };
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        if !f.done.load(Ordering::Acquire) || Instant::now() < f.not_before {
            return false;
        }
        let f = self.in_flight.take().expect("looked at above");
        self.present(gpu, f.frame);
        true
    }

    /// Waits for the frame in flight and presents it: before the surface is configured again
    /// or asked for another frame, which a frame still held would refuse.
    pub fn finish(&mut self, gpu: &GpuContext) {
        let Some(f) = self.in_flight.take() else { return };
        let _ = gpu.device.poll(wgpu::PollType::wait_indefinitely());
        std::thread::sleep(f.not_before.saturating_duration_since(Instant::now()));
        self.present(gpu, f.frame);
    }

    /// Presents `frame`, and configures the surface again where it no longer matched.
    fn present(&mut self, gpu: &GpuContext, frame: wgpu::SurfaceTexture) {
        self.window.pre_present_notify();
        let size = (frame.texture.width(), frame.texture.height());
        gpu.queue.present(frame);
        if size != std::mem::replace(&mut self.presented, size) {
            log::debug!("presented a frame at {}×{}", size.0, size.1);
        }
        if std::mem::take(&mut self.reconfigure_after_present) {
            self.surface.configure(&gpu.device, &self.config);
        }
    }
}

/// The faults `FAULTS_VAR` asks for; none when it is not set.
pub fn faults_from_env() -> Result<SurfaceFaults> {
    let faults = match std::env::var(FAULTS_VAR) {
        Ok(text) => parse_faults(&text)?,
        Err(std::env::VarError::NotPresent) => SurfaceFaults::default(),
        Err(e) => bail!("{FAULTS_VAR}: {e}"),
    };
    Ok(SurfaceFaults { slow: super::slow::from_env()?, ..faults })
}

#[cfg(test)]
mod tests {
    use super::{SurfaceAction, SurfaceFault, parse_faults};
    use wgpu::CurrentSurfaceTexture as C;

    #[test]
    fn a_surface_out_of_date_is_configured_and_a_lost_one_created_again() {
        assert!(matches!(SurfaceAction::of(C::Outdated), SurfaceAction::Reconfigure));
        assert!(matches!(SurfaceAction::of(C::Lost), SurfaceAction::Recreate));
        for skipped in [C::Timeout, C::Occluded, C::Validation] {
            assert!(matches!(SurfaceAction::of(skipped), SurfaceAction::Skip(_)));
        }
        assert!(matches!(SurfaceAction::of_fault(SurfaceFault::Lost), SurfaceAction::Recreate));
        assert!(matches!(SurfaceAction::of_fault(SurfaceFault::Outdated), SurfaceAction::Reconfigure));
    }

    #[test]
    fn injected_faults_are_read_and_bad_ones_refused() {
        let faults = parse_faults("outdated@5, lost@10,").unwrap();
        assert_eq!(faults.at, vec![(5, SurfaceFault::Outdated), (10, SurfaceFault::Lost)]);
        assert!(!faults.uncopyable && parse_faults("uncopyable").unwrap().uncopyable);
        for bad in ["lost", "gone@3", "lost@x", "lost@-1"] {
            let e = parse_faults(bad).unwrap_err().to_string();
            assert!(e.contains("TESSERA_SURFACE_FAULTS") && e.contains(bad), "{e}");
        }
    }
}

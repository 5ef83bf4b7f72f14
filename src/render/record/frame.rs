//! What one frame is before it is recorded: the scene, camera and settings ([`Frame`]), what
//! the renderer decided for it ([`PreparedFrame`]), what the caller adds around its passes
//! ([`FrameExtras`]), and the labels of its timed passes.

use anyhow::Result;

use super::gpu_scene::GpuScene;
use crate::render::materials::feedback;
use crate::render::pipelines::pipeline_set::FeedbackHeights;
use crate::render::tess::displacement::DisplaceScene;
use crate::scene::camera::Camera;
use crate::settings::{RenderSettings, TessMode};

/// The timed compute passes' labels.
pub(super) const PRE_PASS: &str = "tessellation pre-pass";
/// Uniform mode's domain passes, each before the draw of its chunk.
pub(super) const DOMAIN_PASS: &str = "tessellation domain pass";
pub(super) const LEVEL_PASS: &str = "adaptive level pass";
pub(super) const PATTERN_PASS: &str = "adaptive pattern pass";
/// The separate feedback pass's label, under which it is timed too.
pub(super) const FEEDBACK_PASS: &str = "vt feedback";
/// The visibility buffer's shading pass.
pub(super) const SHADE_PASS: &str = "visibility shading";

/// What one frame draws: the scene, from where, and how.
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    pub scene: &'a GpuScene,
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
}

impl Frame<'_> {
    /// Fails where displacement is asked of a mesh that cannot have it. The window falls back
    /// to normal mapping and says so in the panel; a headless frame (a test, `tessera render`)
    /// must not pass off the fallback as displacement.
    pub fn require_displacement(&self) -> Result<()> {
        match &self.scene.displace {
            Err(why) if self.tessellated() => Err(anyhow::anyhow!("displacement is unavailable: {why}")),
            _ => Ok(()),
        }
    }

    /// Whether its technique tessellates (`Geometry::Tessellated` in the registry).
    pub(super) fn tessellated(&self) -> bool {
        tessellated(self.settings)
    }
}

fn tessellated(settings: &RenderSettings) -> bool {
    crate::render::pipelines::techniques::info(settings.detail).geometry
        == crate::render::pipelines::techniques::Geometry::Tessellated
}

/// Whether `settings` ask for adaptive tessellation (a tessellated technique in adaptive mode).
pub(super) fn adaptive_asked(settings: &RenderSettings) -> bool {
    settings.tess_mode == TessMode::Adaptive && tessellated(settings)
}

/// A frame with what the renderer decided for it before recording: whether it displaces, and
/// at which tessellation level (the requested one, lowered where the mesh would exceed the
/// triangle budget). Made by [`Renderer::prepare`]; the recording reads these, never the stats.
#[derive(Clone, Copy)]
pub struct PreparedFrame<'a> {
    pub frame: Frame<'a>,
    pub(super) displaced: Option<&'a DisplaceScene>,
    /// The level the pre-pass builds and the draw uses; 0 without displacement.
    pub tess_level: u32,
    /// `tess_level` is below the requested level because of the triangle budget.
    pub tess_clamped: bool,
    /// Displacement was asked for but this mesh cannot have it: normal mapping instead.
    pub displacement_unavailable: bool,
    /// Adaptive tessellation was asked for but this adapter cannot hold its budget: uniform
    /// levels instead.
    pub adaptive_unavailable: bool,
    /// The wireframe is drawn as a line list (no POLYGON_MODE_LINE).
    pub(super) line_list: bool,
    /// Levels from the screen (`TessMode::Adaptive`), where the scene's adaptive half exists.
    pub adaptive: bool,
    /// Shaded through the visibility buffer (set by [`Renderer::choose_shading`]).
    pub visibility: bool,
}

impl<'a> PreparedFrame<'a> {
    /// The displacement this frame draws, if it draws one.
    pub fn displaced(&self) -> Option<&'a DisplaceScene> {
        self.displaced
    }

    /// Whether its wireframe is drawn as a line list.
    pub fn line_list(&self) -> bool {
        self.line_list
    }
}

/// What a frame's caller adds around the renderer's passes.
#[derive(Default)]
pub struct FrameExtras<'a> {
    /// Command buffers submitted before the frame's own (the panel's buffer uploads).
    pub before: Vec<wgpu::CommandBuffer>,
    /// Recorded after the renderer's passes, into the frame's encoder (the panel, a
    /// screenshot's copy of the frame).
    pub after: Option<&'a mut dyn FnMut(&mut wgpu::CommandEncoder)>,
    /// Wait for the feedback, and briefly for pages (headless settling); the window never
    /// waits.
    pub wait: bool,
}

/// The main pass's page requests this frame: `tiles` slots in `buffer`, each for a square
/// of `tile` pixels a side.
pub(super) struct Requests {
    pub(super) buffer: wgpu::Buffer,
    pub(super) tiles: (u32, u32),
    pub(super) tile: u32,
}

impl Requests {
    pub(super) fn bytes(&self) -> u64 {
        u64::from(self.tiles.0) * u64::from(self.tiles.1) * u64::from(feedback::REQUEST_BYTES)
    }
}

/// Which pass a draw is recorded for.
#[derive(Clone, Copy)]
pub(super) enum PassKind<'a> {
    Main,
    /// The virtual textures' feedback, with the displacement whose heights it also asks for.
    Feedback(Option<&'a DisplaceScene>, FeedbackHeights),
}

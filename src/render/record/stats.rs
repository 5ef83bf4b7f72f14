//! What one frame reports: what it drew, and how long its parts took on the GPU.

use crate::render::tess::{adaptive, visibility};

/// What one frame drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Triangles submitted for rasterisation: for displacement, the triangles the tessellator
    /// generated (for a line-list wireframe: the triangles whose edges were drawn).
    pub triangles: u64,
    pub draw_calls: u32,
    /// The tessellation level used (0 when the technique has none); below the requested level
    /// when the triangle budget clamped it.
    pub tess_level: u32,
    pub tess_clamped: bool,
    /// Displacement was asked for but this mesh cannot have it (see `GpuScene::displace`), so
    /// the frame fell back to normal mapping.
    pub displacement_unavailable: bool,
    /// Adaptive tessellation was asked for but this adapter cannot hold its triangle budget,
    /// so the frame drew uniform levels.
    pub adaptive_unavailable: bool,
    /// The frame tessellated adaptively (`TessMode::Adaptive` on a displaced mesh).
    pub tess_adaptive: bool,
    /// Adaptive tessellation's counters: this frame's where the frame waited for the GPU
    /// (headless), otherwise the newest that have come back.
    pub adaptive: Option<adaptive::AdaptiveStats>,
    /// Displacement was shaded through the visibility buffer (`settings::Shading`).
    pub visibility: bool,
    /// The visibility buffer was asked for (or chosen by `Auto`) but the frame was shaded
    /// forward, for this reason.
    pub visibility_fallback: Option<visibility::Fallback>,
}

/// GPU time of the parts of a frame, in milliseconds, from timestamp queries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuTimes {
    /// Uniform mode's tessellation pre-pass (compute).
    pub prepass_ms: Option<f64>,
    /// Uniform mode's domain passes (compute), summed over the frame's chunks.
    pub domain_ms: Option<f64>,
    /// Adaptive mode's level pass (edge levels, culling, the budget) and pattern pass (the
    /// patches tessellated into the emitted lists).
    pub levels_ms: Option<f64>,
    pub patterns_ms: Option<f64>,
    /// The main render pass (summed over uniform mode's chunks); with the visibility buffer,
    /// its draw.
    pub draw_ms: Option<f64>,
    /// The visibility buffer's shading pass.
    pub shade_ms: Option<f64>,
    /// The separate feedback pass (where the virtual textures' page requests come from it).
    pub feedback_ms: Option<f64>,
}

impl GpuTimes {
    /// The frame's GPU time: every pass timed, summed; `None` when none was.
    pub fn total_ms(&self) -> Option<f64> {
        let parts = [
            self.prepass_ms,
            self.domain_ms,
            self.levels_ms,
            self.patterns_ms,
            self.draw_ms,
            self.shade_ms,
            self.feedback_ms,
        ];
        parts.iter().flatten().copied().reduce(|a, b| a + b)
    }

    /// The timed passes in words, for a log line ("draw 81.900 ms, shading 219.000 ms").
    pub fn describe(&self) -> String {
        let parts = [
            ("pre-pass", self.prepass_ms),
            ("levels", self.levels_ms),
            ("patterns", self.patterns_ms),
            ("domain", self.domain_ms),
            ("draw", self.draw_ms),
            ("shading", self.shade_ms),
            ("feedback", self.feedback_ms),
        ];
        let timed: Vec<String> = parts.iter().filter_map(|(name, t)| Some(format!("{name} {:.3} ms", (*t)?))).collect();
        if timed.is_empty() { "no GPU timers".to_string() } else { timed.join(", ") }
    }
}

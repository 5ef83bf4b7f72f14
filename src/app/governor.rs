//! The frame-time governor (`view --frame-target-ms`): keeps the viewer's frame time near a
//! target by coarsening what costs the most, in a fixed order: adaptive tessellation's pixels a
//! segment (up to [`MAX_PIXELS`]), then its triangle budget where the frame fills it (down to
//! [`MIN_BUDGET_SHARE`] of the user's), then the 3D view's render scale (down to
//! [`MIN_SCALE`]; the panel stays at full resolution). A frame over [`SLOW`] × the target
//! coarsens at once, by the step its time calls for (for the segments, as far as the last
//! step's frame showed the time to answer their length); only [`FAST_FRAMES`] frames in a
//! row under [`FAST`] × the target refine, one small step in the reverse order, so that a
//! step never undoes the one before (the refining step costs less than the gap between the
//! two bounds).
//! The user's own settings are the finest it goes back to.

use crate::settings::RenderSettings;

/// The coarsest target it sets: a segment of 16 pixels.
pub const MAX_PIXELS: f32 = 16.0;
/// The least share of the user's triangle budget it leaves.
pub const MIN_BUDGET_SHARE: f32 = 1.0 / 16.0;
/// The smallest render scale of the 3D view, on each side.
pub const MIN_SCALE: f32 = 0.25;
/// A frame over this many times the target coarsens.
pub const SLOW: f32 = 1.25;
/// Frames under this many times the target, `FAST_FRAMES` in a row, refine.
pub const FAST: f32 = 0.6;
pub const FAST_FRAMES: u32 = 5;
/// A refining step: pixels a segment divided by this (its triangles, and so about its cost,
/// times its square, 1.56, under `SLOW / FAST`).
const REFINE: f32 = 1.25;

/// What the governor has chosen, over the user's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// Target pixels a segment, at least the user's.
    pub pixels: f32,
    /// The share of the user's triangle budget.
    pub budget_share: f32,
    /// The 3D view's size over the window's, on each side.
    pub scale: f32,
}

/// What the governor knows of the frame it judges, besides its time.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameKind {
    /// It tessellated adaptively: pixels a segment and the budget change what it draws.
    pub adaptive: bool,
    /// Its triangles filled the budget.
    pub budget_full: bool,
}

#[derive(Clone, Debug)]
pub struct Governor {
    pub target_ms: f32,
    /// Keep the choice as it is (the panel's switch).
    pub hold: bool,
    /// `None` until the first frame, which starts from the user's settings.
    choice: Option<Choice>,
    fast_frames: u32,
    /// Frames still to pass before one is judged: the first after a change pays for what the
    /// change rebuilt.
    skip: u32,
    /// How the frame time answers a segment's length: time ∝ pixels^-response. Twice for
    /// triangles that fill the view (their count goes with the square); less where many
    /// patches sit at their least level, as the next frame after a coarsening measures.
    response: f32,
    /// The last coarsening of the segments: the frame's time over the target before it, and
    /// its step; the next judged frame measures `response` from it.
    last_coarsening: Option<(f32, f32)>,
}

/// The least and most `response` a frame may measure: noise is not taken for a scene whose
/// time ignores its triangles, or one that falls faster than their count.
const RESPONSE: (f32, f32) = (0.75, 2.0);

impl Governor {
    /// A governor for `target_ms` a frame; `None` for 0 (off).
    pub fn new(target_ms: f32) -> Option<Self> {
        (target_ms > 0.0).then_some(Self {
            target_ms,
            hold: false,
            choice: None,
            fast_frames: 0,
            skip: 1,
            response: RESPONSE.1,
            last_coarsening: None,
        })
    }

    fn choice_or_user(&self, user: &RenderSettings) -> Choice {
        self.choice.unwrap_or(Choice { pixels: user.adaptive.pixels, budget_share: 1.0, scale: 1.0 })
    }

    /// The governor's choice over `user`'s settings; theirs where it has coarsened nothing.
    pub fn choice(&self, user: &RenderSettings) -> Choice {
        let c = self.choice_or_user(user);
        Choice { pixels: c.pixels.max(user.adaptive.pixels), ..c }
    }

    /// The settings a frame draws with: `user`'s, coarsened by the choice.
    pub fn apply(&self, user: &RenderSettings) -> RenderSettings {
        let c = self.choice(user);
        let mut s = *user;
        s.adaptive.pixels = c.pixels;
        s.adaptive.budget = ((user.adaptive.budget as f32 * c.budget_share) as u32).max(1);
        s
    }

    /// Takes the time of a frame drawn with [`apply`](Self::apply)'s settings, and what kind
    /// of frame it was. Returns whether the choice changed.
    pub fn observe(&mut self, frame_ms: f32, user: &RenderSettings, kind: FrameKind) -> bool {
        if self.hold || !frame_ms.is_finite() {
            return false;
        }
        if self.skip > 0 {
            self.skip -= 1;
            return false;
        }
        let ratio = frame_ms / self.target_ms;
        if let Some((before, step)) = self.last_coarsening.take()
            && ratio > 0.0
        {
            self.response = ((before / ratio).ln() / step.ln()).clamp(RESPONSE.0, RESPONSE.1);
        }
        let mut c = self.choice(user);
        let before = c;
        if ratio > SLOW {
            self.fast_frames = 0;
            // Triangles go with the square of a segment's length, and the frame with them.
            let step = ratio.sqrt().clamp(1.15, 2.0);
            if kind.adaptive && c.pixels < MAX_PIXELS {
                // The step that brings the frame to the target, as the last step answered.
                let step = ratio.powf(1.0 / self.response).clamp(1.15, 2.0);
                let pixels = (c.pixels * step).min(MAX_PIXELS);
                self.last_coarsening = (pixels > c.pixels * 1.01).then_some((ratio, pixels / c.pixels));
                c.pixels = pixels;
            } else if kind.adaptive && kind.budget_full && c.budget_share > MIN_BUDGET_SHARE {
                c.budget_share = (c.budget_share / (step * step)).max(MIN_BUDGET_SHARE);
            } else {
                // The fill cost goes with the scale's square.
                c.scale = (c.scale / step).max(MIN_SCALE);
            }
        } else if ratio < FAST {
            self.fast_frames += 1;
            if self.fast_frames >= FAST_FRAMES {
                self.fast_frames = 0;
                if c.scale < 1.0 {
                    c.scale = (c.scale * REFINE).min(1.0);
                } else if c.budget_share < 1.0 {
                    c.budget_share = (c.budget_share * REFINE * REFINE).min(1.0);
                } else {
                    c.pixels = (c.pixels / REFINE).max(user.adaptive.pixels);
                }
            }
        } else {
            self.fast_frames = 0;
        }
        self.choice = Some(c);
        let changed = c != before;
        if changed {
            self.skip = 1;
        }
        changed
    }

    /// Whether it has coarsened anything of `user`'s.
    pub fn coarsened(&self, user: &RenderSettings) -> bool {
        let c = self.choice(user);
        c.pixels != user.adaptive.pixels || c.budget_share != 1.0 || c.scale != 1.0
    }

    /// The choice in words, for the panel and the log: what it coarsened, or that it has not.
    pub fn describe(&self, user: &RenderSettings) -> String {
        let c = self.choice(user);
        let hold = if self.hold { ", held" } else { "" };
        if !self.coarsened(user) {
            return format!("full quality (target {} ms{hold})", self.target_ms);
        }
        let mut parts = Vec::new();
        if c.pixels != user.adaptive.pixels {
            parts.push(format!("adaptive {:.1} px a segment", c.pixels));
        }
        if c.budget_share < 1.0 {
            parts.push(format!("budget {:.0} %", c.budget_share * 100.0));
        }
        if c.scale < 1.0 {
            parts.push(format!("scale {:.2}", c.scale));
        }
        format!("{} (target {} ms{hold})", parts.join(", "), self.target_ms)
    }
}

#[cfg(test)]
mod tests;

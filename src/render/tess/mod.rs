//! Tessellation's GPU side: uniform mode's pre-pass and domain passes (`displacement`),
//! adaptive mode (`adaptive`), the general pattern, the height atlas both modes' domain passes
//! filter from, the displaced points they write, and the visibility buffer that shades them.

pub mod adaptive;
pub mod adaptive_scene;
pub mod displaced_points;
pub mod displacement;
pub mod general_pattern;
pub mod height_atlas;
pub mod visibility;

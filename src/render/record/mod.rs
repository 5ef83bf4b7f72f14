//! One frame recorded: its bindings and the order of its passes (`frame`), the draws of one
//! pass, the per-size targets, compare mode's overlay and the benchmark's raw draw, with the
//! scene's GPU data a frame reads and the stats it reports.

pub mod bindings;
pub mod compare;
pub mod draw;
pub mod frame;
pub mod gpu_scene;
pub mod passes;
pub mod raw;
pub mod stats;
pub mod targets;
pub mod upscale;

//! The one renderer behind the window, `tessera render`, the benchmark and the tests, in rooms
//! that import one way: shared leaves (`base`), tessellation's and the materials' GPU sides
//! (`tess`, `materials`), the pipelines (`pipelines`), one frame recorded (`record`), and this
//! front: the long-lived [`Renderer`], the path from a scene to the GPU (`load`) and the
//! headless driver (`offscreen`). [`Renderer::draw_frame`] records one frame into any texture
//! view of the configured format.

pub mod base;
pub mod load;
pub mod materials;
pub mod offscreen;
pub mod pipelines;
pub mod record;
pub mod renderer;
pub mod tess;

pub use base::formats::{DEPTH_FORMAT, HEADLESS_FORMAT};
pub use load::{check_scene_fits, load_scene, upload_scene};
pub use materials::feedback::FeedbackFault;
pub use materials::upload::MIN_MATERIAL_SLOTS;
pub use offscreen::Offscreen;
pub use pipelines::pipeline_set::WireframeMode;
pub use pipelines::shaders::{Composition, MaterialVariant, ShaderSource};
pub use record::frame::{Frame, FrameExtras, PreparedFrame};
pub use record::gpu_scene::GpuScene;
pub use record::stats::{FrameStats, GpuTimes};
pub use record::targets::FrameTargets;
pub use renderer::{Renderer, RendererConfig};

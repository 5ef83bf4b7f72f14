//! Software virtual texturing: wgpu has no sparse textures, so a material's maps live in pages
//! (`layout`), come from a source (`source`: memory, a `.tvt` page file, a generator), and are
//! placed in a fixed set of cache slots whose page table `cache` keeps; `policy` decides, frame
//! by frame, what to ask for and what to keep, and hands the GPU side an upload plan.

pub mod cache;
pub mod layout;
pub mod page_file;
pub mod policy;
pub mod procedural;
pub mod source;
pub mod streamer;

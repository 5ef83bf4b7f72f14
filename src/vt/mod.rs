//! Software virtual texturing: wgpu has no sparse textures, so a material's maps live in pages
//! (`layout`), come from a source (`source`: memory, a `.tvt` page file, a generator), and are
//! placed in a fixed set of cache slots whose page table `cache` keeps; `policy` decides, frame
//! by frame, what to ask for and what to keep, and hands the GPU side an upload plan. `bounds`
//! is a height map's min/max pyramid, which a source offers for adaptive tessellation.

pub mod bounds;
pub mod cache;
pub mod layout;
pub mod noise;
pub mod page_file;
pub mod policy;
pub mod procedural;
pub mod procedural_terrain;
pub mod source;
pub mod streamer;

use std::sync::Arc;

use anyhow::{Result, bail};

/// A material a generator makes page by page: the rock (`procedural[:SIZE]`) or the terrain
/// (`terrain[:SIZE]`), SIZE² texels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Generated {
    Rock(u32),
    Terrain(u32),
}

impl Generated {
    /// `procedural`, `terrain`, either with `:SIZE`; `None` for any other name. A name that
    /// starts like one but is neither, and is no file or folder either, is a misspelling.
    pub fn parse(name: &str) -> Option<Result<Self>> {
        let (kind, rest, prefix, default): (fn(u32) -> Self, &str, &str, u32) =
            if let Some(rest) = name.strip_prefix("procedural") {
                (Self::Rock, rest, "procedural", procedural::DEFAULT_SIZE)
            } else if let Some(rest) = name.strip_prefix("terrain") {
                (Self::Terrain, rest, "terrain", procedural_terrain::DEFAULT_SIZE)
            } else {
                return None;
            };
        let size = match rest.strip_prefix(':') {
            None if rest.is_empty() => Ok(default),
            None if std::path::Path::new(name).exists() => return None,
            None => {
                return Some(Err(anyhow::anyhow!("{name}: unknown material; did you mean {prefix} or {prefix}:SIZE?")));
            }
            Some(n) => n.parse().ok().filter(|s: &u32| s.is_power_of_two() && *s >= 128).ok_or(()),
        };
        Some(match size {
            Ok(size) => Ok(kind(size)),
            Err(()) => {
                Err(anyhow::anyhow!("{name}: a generated material's size must be a power of two of at least 128"))
            }
        })
    }

    pub fn size(self) -> u32 {
        match self {
            Self::Rock(s) | Self::Terrain(s) => s,
        }
    }

    /// What the log and the panel call it.
    pub fn label(self) -> String {
        match self {
            Self::Rock(s) => format!("procedural rock {s}²"),
            Self::Terrain(s) => format!("procedural terrain {s}²"),
        }
    }

    pub fn source(self) -> Result<Arc<dyn source::PageSource>> {
        Ok(match self {
            Self::Rock(s) => Arc::new(procedural::ProceduralRock::new(s, 1)?),
            Self::Terrain(s) => Arc::new(procedural_terrain::ProceduralTerrain::new(s, 1)?),
        })
    }

    /// Its source for `tessera bake`, which needs a tiling layout.
    pub fn bake_source(self, wrap: layout::Wrap) -> Result<Box<dyn source::PageSource>> {
        if wrap != layout::Wrap::Repeat {
            bail!("{}: generated materials tile, so they bake with --wrap repeat only", self.label());
        }
        Ok(match self {
            Self::Rock(s) => Box::new(procedural::ProceduralRock::new(s, 1)?),
            Self::Terrain(s) => Box::new(procedural_terrain::ProceduralTerrain::new(s, 1)?),
        })
    }
}

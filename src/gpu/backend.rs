//! Which of wgpu's backends tessera draws with (`--backend`), and what an adapter must offer
//! for any frame to be drawn at all.

use std::fmt;

/// The backend asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// `WGPU_BACKEND` where it is set; otherwise the primary backends (Vulkan, Metal, DX12),
    /// then OpenGL where none of them has an adapter.
    #[default]
    Auto,
    Vulkan,
    Gl,
}

impl Backend {
    pub const NAMES: [&'static str; 3] = ["auto", "vulkan", "gl"];

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "auto" => Some(Self::Auto),
            "vulkan" => Some(Self::Vulkan),
            "gl" => Some(Self::Gl),
            _ => None,
        }
    }

    /// The instances to try, in order. GL comes last in `Auto` because probing EGL prints
    /// driver noise on machines that have Vulkan.
    pub fn tries(self) -> Vec<wgpu::Backends> {
        match self {
            Self::Vulkan => vec![wgpu::Backends::VULKAN],
            Self::Gl => vec![wgpu::Backends::GL],
            Self::Auto => match wgpu::Backends::from_env() {
                Some(backends) => vec![backends],
                None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL],
            },
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Vulkan => "vulkan",
            Self::Gl => "gl",
        })
    }
}

/// What every frame needs, with what needs it; an adapter without one of them cannot serve,
/// where the optional features have fallbacks (the renderer names those when it takes them).
const REQUIRED: [(wgpu::DownlevelFlags, &str); 3] = [
    (wgpu::DownlevelFlags::COMPUTE_SHADERS, "compute shaders, which tessellate and page the virtual texture"),
    (wgpu::DownlevelFlags::VERTEX_STORAGE, "storage buffers in vertex shaders, which the displaced draw reads"),
    (wgpu::DownlevelFlags::INDIRECT_EXECUTION, "indirect draws, which adaptive tessellation issues"),
];

/// The first required capability `caps` lacks, in words.
pub fn missing(caps: &wgpu::DownlevelCapabilities) -> Option<&'static str> {
    REQUIRED.iter().find(|(flag, _)| !caps.flags.contains(*flag)).map(|(_, what)| *what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_each_backend_tries_only_itself() {
        for name in Backend::NAMES {
            assert_eq!(Backend::parse(name).map(|b| b.to_string()).as_deref(), Some(name));
        }
        assert_eq!(Backend::parse("metal"), None);
        assert_eq!(Backend::Gl.tries(), vec![wgpu::Backends::GL]);
        assert_eq!(Backend::Vulkan.tries(), vec![wgpu::Backends::VULKAN]);
    }

    #[test]
    fn an_adapter_without_compute_or_vertex_storage_is_named_for_what_it_lacks() {
        let full = wgpu::DownlevelCapabilities::default();
        assert_eq!(missing(&full), None);
        let mut caps = wgpu::DownlevelCapabilities::default();
        caps.flags.remove(wgpu::DownlevelFlags::VERTEX_STORAGE);
        assert_eq!(missing(&caps), Some(REQUIRED[1].1));
        caps.flags.remove(wgpu::DownlevelFlags::COMPUTE_SHADERS);
        assert_eq!(missing(&caps), Some(REQUIRED[0].1));
    }
}

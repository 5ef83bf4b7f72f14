//! The viewer's frame count, its `--frames` limit and its screenshots: F12's, each under the
//! first free name, and `--screenshot`'s, of the last frame.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::gpu::ReadbackImage;

pub struct Schedule {
    frames: u64,
    limit: Option<u64>,
    at_exit: Option<PathBuf>,
    /// F12 was pressed: the next frame is saved.
    next: bool,
}

impl Schedule {
    pub fn new(limit: Option<u64>, at_exit: Option<PathBuf>) -> Self {
        Self { frames: 0, limit, at_exit, next: false }
    }

    /// Frames drawn so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    pub fn request_screenshot(&mut self) {
        self.next = true;
    }

    /// Whether the frame about to be drawn is the last one `--frames` allows.
    pub fn is_last(&self) -> bool {
        self.limit.is_some_and(|n| self.frames + 1 >= n)
    }

    /// Whether the frame about to be drawn is to be saved.
    pub fn wants_capture(&self) -> bool {
        self.next || (self.is_last() && self.at_exit.is_some())
    }

    /// Counts a drawn frame and saves its image, when it was captured, where it belongs.
    pub fn frame_done(&mut self, image: Option<ReadbackImage>) -> Result<()> {
        let last = self.is_last();
        self.frames += 1;
        let Some(image) = image else { return Ok(()) };
        let path = match (last, &self.at_exit) {
            (true, Some(p)) => p.clone(),
            _ => next_screenshot_path(Path::new(".")),
        };
        image
            .to_image()
            .save_with_format(&path, image::ImageFormat::Png)
            .with_context(|| format!("{}: cannot write screenshot", path.display()))?;
        log::info!("screenshot: {}", path.display());
        self.next = false;
        Ok(())
    }
}

/// `tessera-0001.png`, `tessera-0002.png`, ...: the first name not taken, so F12 never
/// overwrites an earlier screenshot.
pub fn next_screenshot_path(dir: &Path) -> PathBuf {
    (1..)
        .map(|i| dir.join(format!("tessera-{i:04}.png")))
        .find(|p| !p.exists())
        .expect("some screenshot number is free")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_frame_is_the_limit_and_is_captured_only_with_a_path() {
        let mut s = Schedule::new(Some(2), None);
        assert!(!s.is_last() && !s.wants_capture());
        s.frame_done(None).unwrap();
        assert!(s.is_last() && !s.wants_capture());
        s.request_screenshot();
        assert!(s.wants_capture());
        let s = Schedule::new(Some(1), Some(PathBuf::from("x.png")));
        assert!(s.is_last() && s.wants_capture());
        assert!(!Schedule::new(None, None).is_last());
    }
}

//! The height map's mip pyramid laid out side by side in one single-level texture, for the
//! displaced draw's vertex stage.
//!
//! Neighbouring patches evaluate a shared boundary point in different invocations, and the
//! point only stays put if both read bit-identical heights. A mip level that differs from lane
//! to lane breaks that on llvmpipe: its texture fetches take one level for several lanes, so a
//! point's height depends on which points it shares a SIMD vector with, and the mesh opens
//! single-pixel cracks. In the atlas every level is a region of level 0, so the shader filters
//! by hand from texel loads at level 0 and every invocation computes the same bits. (This is
//! also how a virtual texture's physical cache is read: one level, the mip chosen by address.)
//!
//! Layout, mirrored by `height_atlas_origin` in `shaders/material_direct.wgsl`: the first stored level
//! at (0, 0); the following levels in a row along the first level's longer side, next to it
//! (below a wide level, right of a tall one). Along the longer side the levels halve without
//! reaching 1 before the chain ends, so the row is never longer than the first level.

/// Which mips of a `width` × `height` pyramid with `levels` levels the atlas holds, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AtlasLayout {
    /// The finest level stored: 0 unless the whole pyramid would exceed the device's texture
    /// size, in which case the vertex stage reads no finer than this.
    pub first_level: u32,
    pub levels: u32,
    pub width: u32,
    pub height: u32,
    /// Texel origin of each stored level, `first_level` first.
    pub origins: Vec<(u32, u32)>,
}

pub fn mip_size(width: u32, height: u32, level: u32) -> (u32, u32) {
    ((width >> level).max(1), (height >> level).max(1))
}

impl AtlasLayout {
    pub fn new(width: u32, height: u32, levels: u32, max_dimension: u32) -> Self {
        let mut first_level = 0;
        loop {
            let layout = Self::from_level(width, height, levels, first_level);
            if (layout.width <= max_dimension && layout.height <= max_dimension) || first_level + 1 >= levels {
                return layout;
            }
            first_level += 1;
        }
    }

    fn from_level(width: u32, height: u32, levels: u32, first_level: u32) -> Self {
        let (w, h) = mip_size(width, height, first_level);
        let wide = w >= h;
        let mut origins = vec![(0, 0)];
        let mut along = 0;
        for level in first_level + 1..levels {
            origins.push(if wide { (along, h) } else { (w, along) });
            let (lw, lh) = mip_size(width, height, level);
            along += if wide { lw } else { lh };
        }
        let (aw, ah) = match (levels > first_level + 1, wide) {
            (false, _) => (w, h),
            (true, true) => (w, h + mip_size(width, height, first_level + 1).1),
            (true, false) => (w + mip_size(width, height, first_level + 1).0, h),
        };
        Self { first_level, levels, width: aw, height: ah, origins }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rects(width: u32, height: u32, l: &AtlasLayout) -> Vec<(u32, u32, u32, u32)> {
        l.origins
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                let (w, h) = mip_size(width, height, l.first_level + i as u32);
                (x, y, w, h)
            })
            .collect()
    }

    #[test]
    fn levels_fit_the_atlas_and_never_overlap() {
        for (w, h) in [(1u32, 1u32), (1024, 1024), (1024, 4), (4, 1024), (1000, 600), (3, 7), (4096, 1), (640, 2048)] {
            let levels = 32 - w.max(h).leading_zeros();
            let l = AtlasLayout::new(w, h, levels, 16384);
            assert_eq!(l.first_level, 0);
            let r = rects(w, h, &l);
            assert_eq!(r.len(), levels as usize);
            for (i, a) in r.iter().enumerate() {
                assert!(a.0 + a.2 <= l.width && a.1 + a.3 <= l.height, "{w}x{h}: level {i} {a:?} outside {l:?}");
                for b in &r[i + 1..] {
                    let apart = a.0 + a.2 <= b.0 || b.0 + b.2 <= a.0 || a.1 + a.3 <= b.1 || b.1 + b.3 <= a.1;
                    assert!(apart, "{w}x{h}: {a:?} overlaps {b:?}");
                }
            }
            // At most half as much again as level 0 along one side.
            assert!(l.width * l.height <= w * h + w.max(h) * (w.min(h) / 2).max(1), "{w}x{h}: {l:?}");
        }
    }

    #[test]
    fn a_pyramid_too_large_for_the_device_drops_its_finest_levels() {
        let l = AtlasLayout::new(16384, 16384, 15, 16384);
        assert_eq!(l.first_level, 1);
        assert_eq!((l.width, l.height), (8192, 8192 + 4096));
        assert_eq!(l.origins.len(), 14);
    }
}

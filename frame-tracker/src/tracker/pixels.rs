//! A frame's pixels as the tracker takes them, and boxes in the (x, y, w, h) form that patches
//! and overlaps are cut by.

use crate::boosting::Patch;
use crate::detection::Detection;

/// A frame's pixels: packed RGB, row-major.
#[derive(Clone, Copy)]
pub struct Pixels<'a> {
    /// The packed RGB bytes, `width * height * 3` of them.
    pub rgb: &'a [u8],
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl Pixels<'_> {
    /// The classifier's patch of box `b` (x, y, w, h).
    pub(super) fn patch(&self, b: [f32; 4]) -> Patch {
        Patch::from_rgb(self.rgb, self.width, self.height, b)
    }
}

/// A detection's box as (x, y, w, h).
pub(super) fn box_of(d: &Detection) -> [f32; 4] {
    [d.x, d.y, d.w, d.h]
}

//! A detection in the image: a box and the detector's score. The library's own f32 type (the
//! particle filter works in f32), free of the pipeline's message types; it converts from the
//! shared [`BBox`].

use crowdtrack_shared::geometry::BBox;

/// A detected person: box (top-left x, y, width, height, pixels) and score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
    pub score: f32,
}

impl Detection {
    /// A detection of box `b` with `score`.
    pub fn from_bbox(b: &BBox, score: f32) -> Detection {
        Detection {
            x: b.x as f32,
            y: b.y as f32,
            w: b.w as f32,
            h: b.h as f32,
            score,
        }
    }

    /// The foot point: bottom centre of the box.
    pub fn foot(&self) -> [f32; 2] {
        [self.x + self.w / 2.0, self.y + self.h]
    }

    /// Intersection over union with another box.
    pub fn iou(&self, o: &Detection) -> f32 {
        let (x0, y0) = (self.x.max(o.x), self.y.max(o.y));
        let (x1, y1) = ((self.x + self.w).min(o.x + o.w), (self.y + self.h).min(o.y + o.h));
        let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
        let union = self.w * self.h + o.w * o.h - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }
}

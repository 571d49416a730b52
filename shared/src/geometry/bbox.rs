//! Points on the ground plane and boxes in the image.

use serde::{Deserialize, Serialize};

/// A pixel position: x to the right, y down, in pixels.
pub type ImagePoint = nalgebra::Point2<f64>;

/// A point on the ground plane (world z = 0), in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundPoint {
    pub x: f64,
    pub y: f64,
}

impl GroundPoint {
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`, in metres.
    pub fn distance(&self, other: &GroundPoint) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Whether the point lies in the ground rectangle `[x0, y0, x1, y1]` (metres, edges
    /// included), the form of a manifest's `area`.
    pub fn within(&self, [x0, y0, x1, y1]: &[f64; 4]) -> bool {
        self.x >= *x0 && self.x <= *x1 && self.y >= *y0 && self.y <= *y1
    }

    /// Squared Euclidean distance to `other`, in square metres.
    pub fn distance_squared(&self, other: &GroundPoint) -> f64 {
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        dx * dx + dy * dy
    }
}

/// An axis-aligned box in image pixels: top-left corner and size, as MOTChallenge files store it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BBox {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl BBox {
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self { x, y, w, h }
    }

    /// A box from its centre and size, as PETS 2009 annotations store it (`xc, yc, w, h`).
    pub fn from_centre(xc: f64, yc: f64, w: f64, h: f64) -> Self {
        Self {
            x: xc - w / 2.0,
            y: yc - h / 2.0,
            w,
            h,
        }
    }

    /// The person a HOG people window holds: OpenCV's 64x128 people windows leave 1/8 of their
    /// height above the head and below the feet, and the person spans about the middle 60% of
    /// the width. Tight annotations and trackers scored against them expect this box.
    pub fn person_in_hog_window(&self) -> BBox {
        BBox::new(
            self.x + 0.2 * self.w,
            self.y + 0.125 * self.h,
            0.6 * self.w,
            0.75 * self.h,
        )
    }

    /// The bottom centre: where a standing person's feet touch the ground.
    pub fn foot(&self) -> ImagePoint {
        ImagePoint::new(self.x + self.w / 2.0, self.y + self.h)
    }

    /// The top centre: the head end of the box's principal axis.
    pub fn top(&self) -> ImagePoint {
        ImagePoint::new(self.x + self.w / 2.0, self.y)
    }

    /// Whether `p` lies inside the box (edges included).
    pub fn contains(&self, p: &ImagePoint) -> bool {
        p.x >= self.x && p.x <= self.x + self.w && p.y >= self.y && p.y <= self.y + self.h
    }

    /// The seed paper's "estimated feet area" (Sec. IV.B, Eq. 14): half the box's width,
    /// centred, and the bottom quarter of its height.
    pub fn feet_area(&self) -> BBox {
        BBox {
            x: self.x + self.w / 4.0,
            y: self.y + 0.75 * self.h,
            w: self.w / 2.0,
            h: self.h / 4.0,
        }
    }

    /// Intersection over union, computed exactly as py-motmetrics' `boxiou` does (no +1
    /// pixel convention; empty intersections give 0).
    pub fn iou(&self, other: &BBox) -> f64 {
        let iw = ((self.x + self.w).min(other.x + other.w) - self.x.max(other.x)).max(0.0);
        let ih = ((self.y + self.h).min(other.y + other.h) - self.y.max(other.y)).max(0.0);
        let inter = iw * ih;
        if inter == 0.0 {
            return 0.0;
        }
        let union = self.w.max(0.0) * self.h.max(0.0) + other.w.max(0.0) * other.h.max(0.0) - inter;
        if union == 0.0 { 0.0 } else { inter / union }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_half_overlapping_boxes() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let b = BBox::new(5.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(a.iou(&BBox::new(20.0, 20.0, 5.0, 5.0)), 0.0);
        assert!((a.iou(&a) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn feet_area_is_bottom_quarter_of_middle_half() {
        let b = BBox::from_centre(100.0, 200.0, 40.0, 80.0);
        let f = b.feet_area();
        assert_eq!((f.x, f.y, f.w, f.h), (90.0, 220.0, 20.0, 20.0));
        assert!(f.contains(&b.foot()));
        assert!(!f.contains(&b.top()));
    }
}

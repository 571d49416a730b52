//! The image pyramid detection runs over: `detectMultiScale`'s parameters and OpenCV's list of
//! level scales. The detector (`multiscale`) and the detection plans it takes (`plan`) both use
//! them, so they sit here, below both.

use crate::hog::Hog;

/// detectMultiScale's parameters, with OpenCV's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultiScaleParams {
    pub hit_threshold: f32,
    pub win_stride: (usize, usize),
    pub scale0: f64,
    /// groupRectangles' minimum neighbours (OpenCV's `finalThreshold`, default 2); 0 keeps
    /// every hit ungrouped.
    pub group_threshold: usize,
    /// groupRectangles' eps.
    pub eps: f64,
    /// Greedy non-maximum suppression instead of groupRectangles (`None`: OpenCV's grouping).
    /// Keeps neighbours in dense crowds, which grouping merges or drops.
    pub nms: Option<Nms>,
}

/// How two boxes' overlap is measured for non-maximum suppression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlap {
    /// Intersection over union: the usual measure.
    Iou,
    /// Intersection over the smaller box's area: a box nested in a stronger one (the same
    /// person at another scale) is suppressed even when their IoU is small, while neighbours
    /// side by side in a crowd survive.
    MinArea,
}

/// Non-maximum suppression: a box is dropped when it overlaps a stronger kept box by more than
/// `threshold`, measured by `overlap`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nms {
    pub threshold: f64,
    pub overlap: Overlap,
}

impl Default for MultiScaleParams {
    fn default() -> Self {
        MultiScaleParams {
            hit_threshold: 0.0,
            win_stride: (8, 8),
            scale0: 1.05,
            group_threshold: 2,
            eps: 0.2,
            nms: None,
        }
    }
}

/// C's `lround` as OpenCV's `cvRound` (half away from zero on these positive values).
pub(crate) fn cv_round(v: f64) -> i32 {
    v.round() as i32
}

/// The pyramid's scales (OpenCV's level list).
pub fn level_scales(hog: &Hog, width: usize, height: usize, scale0: f64) -> Vec<f64> {
    let (ww, wh) = (hog.model().win_size.0 as i32, hog.model().win_size.1 as i32);
    let mut scales = Vec::new();
    let mut scale = 1.0f64;
    for _ in 0..hog.model().nlevels {
        scales.push(scale);
        if cv_round(width as f64 / scale) < ww || cv_round(height as f64 / scale) < wh || scale0 <= 1.0 {
            break;
        }
        scale *= scale0;
    }
    scales
}

//! What "distance" and "within threshold" mean for an evaluation.

use crate::annotations::TrackRow;
use crate::geometry::{BBox, GroundPoint};

/// How ground truth and hypotheses are compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// Image boxes: distance `1 - IoU`, allowed while `IoU >= min_iou` (py-motmetrics'
    /// `iou_matrix` with `max_iou = 1 - min_iou`). MOTP is the mean `1 - IoU`.
    Iou { min_iou: f64 },
    /// Ground-plane points: Euclidean distance in metres, allowed while `d <= max_m`
    /// (py-motmetrics' `norm2squared_matrix` gate with `max_d2 = max_m^2`, then the square
    /// root). MOTP is the mean distance in metres.
    Euclidean { max_m: f64 },
    /// The seed paper's Eq. 15, `s = max(0, d / r - 1)` with r the pedestrian radius: a match
    /// is allowed while `s < 1` (d < 2 r) and MOTP is reported as `1 - mean(s)`, a percentage
    /// where higher is better. The paper does not say how s becomes a percentage; this is our
    /// reading. Assignment minimises the Euclidean distance d: s is 0 for every pair within r,
    /// so minimising s would leave ties to chance, and d ranks the same pairs deterministically.
    PaperRadius { radius_m: f64 },
}

impl Measure {
    /// Whether this measure compares image boxes (otherwise ground points).
    pub fn uses_boxes(&self) -> bool {
        matches!(self, Measure::Iou { .. })
    }

    /// The cost of pairing `gt` with `hyp`, or NaN if they may not be paired. `None` if a row
    /// lacks the box or ground position this measure needs.
    pub fn distance(&self, gt: &TrackRow, hyp: &TrackRow) -> Option<f64> {
        Some(match *self {
            Measure::Iou { min_iou } => iou_distance(&gt.bbox?, &hyp.bbox?, 1.0 - min_iou),
            Measure::Euclidean { max_m } => euclidean(&gt.ground?, &hyp.ground?, max_m),
            Measure::PaperRadius { radius_m } => {
                let d = gt.ground?.distance(&hyp.ground?);
                if d < 2.0 * radius_m { d } else { f64::NAN }
            }
        })
    }

    /// The precision figure from matched distances: the mean for IoU and Euclidean (as
    /// py-motmetrics), `1 - mean(s)` for the paper's measure.
    pub fn motp(&self, matched: &[f64]) -> f64 {
        if matched.is_empty() {
            return f64::NAN;
        }
        let n = matched.len() as f64;
        match *self {
            Measure::PaperRadius { radius_m } => {
                1.0 - matched.iter().map(|d| (d / radius_m - 1.0).max(0.0)).sum::<f64>() / n
            }
            _ => matched.iter().sum::<f64>() / n,
        }
    }

    /// A one-line description for reports, e.g. `IoU >= 0.5`.
    pub fn describe(&self) -> String {
        match self {
            Measure::Iou { min_iou } => format!("IoU >= {min_iou}"),
            Measure::Euclidean { max_m } => format!("ground distance <= {max_m} m"),
            Measure::PaperRadius { radius_m } => {
                format!("paper Eq. 15, r = {radius_m} m (match while d < {} m)", 2.0 * radius_m)
            }
        }
    }

    /// What the reported MOTP is, in words.
    pub fn motp_definition(&self) -> &'static str {
        match self {
            Measure::Iou { .. } => "mean 1 - IoU of matches (py-motmetrics; lower is better)",
            Measure::Euclidean { .. } => "mean distance of matches in metres (py-motmetrics; lower is better)",
            Measure::PaperRadius { .. } => {
                "1 - mean s of matches, s = max(0, d/r - 1) (seed paper Eq. 15; higher is better)"
            }
        }
    }
}

fn iou_distance(a: &BBox, b: &BBox, max_distance: f64) -> f64 {
    let d = 1.0 - a.iou(b);
    if d > max_distance { f64::NAN } else { d }
}

fn euclidean(a: &GroundPoint, b: &GroundPoint, max_m: f64) -> f64 {
    let d2 = a.distance_squared(b);
    if d2 > max_m * max_m { f64::NAN } else { d2.sqrt() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_distance_gates_at_twice_the_radius() {
        let m = Measure::PaperRadius { radius_m: 0.5 };
        let at = |x: f64| {
            m.distance(
                &TrackRow::with_ground(1, 1, GroundPoint::new(0.0, 0.0)),
                &TrackRow::with_ground(1, 2, GroundPoint::new(x, 0.0)),
            )
            .unwrap()
        };
        assert_eq!(at(0.3), 0.3);
        assert!(at(1.0).is_nan());
        // s = 0 within r, 0.5 at 1.5 r: MOTP = 1 - mean(0, 0.5).
        assert!((m.motp(&[0.3, 0.75]) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn rows_without_the_needed_geometry_are_reported() {
        let boxed = TrackRow::with_box(1, 1, BBox::new(0.0, 0.0, 1.0, 1.0));
        assert!(Measure::Euclidean { max_m: 1.0 }.distance(&boxed, &boxed).is_none());
        assert_eq!(Measure::Iou { min_iou: 0.5 }.distance(&boxed, &boxed), Some(0.0));
    }
}

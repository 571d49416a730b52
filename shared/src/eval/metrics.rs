//! The metrics py-motmetrics reports, under its names, so results compare key for key.

use serde::Serialize;

/// CLEAR-MOT, track-quality and identity metrics of one evaluation. Ratios with a zero
/// denominator are NaN (written as `null` in JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotMetrics {
    pub num_frames: u64,
    /// Ground-truth occurrences (object x frame).
    pub num_objects: u64,
    /// Hypothesis occurrences.
    pub num_predictions: u64,
    pub num_unique_objects: u64,
    pub num_matches: u64,
    pub num_switches: u64,
    pub num_false_positives: u64,
    pub num_misses: u64,
    /// Matches plus switches.
    pub num_detections: u64,
    pub num_fragmentations: u64,
    pub num_transfer: u64,
    pub num_ascend: u64,
    pub num_migrate: u64,
    pub mostly_tracked: u64,
    pub partially_tracked: u64,
    pub mostly_lost: u64,
    /// 1 - (misses + switches + false positives) / objects.
    pub mota: f64,
    /// Mean distance of matches (py-motmetrics' definition; lower is better). The seed
    /// paper's percentage is `1 - mean(s)`, see [`crate::eval::Measure::PaperRadius`].
    pub motp: f64,
    pub precision: f64,
    pub recall: f64,
    pub idtp: f64,
    pub idfp: f64,
    pub idfn: f64,
    pub idp: f64,
    pub idr: f64,
    pub idf1: f64,
}

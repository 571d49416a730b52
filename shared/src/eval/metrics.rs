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

impl MotMetrics {
    /// The metrics of several sequences as one, as py-motmetrics' `compute_many(...,
    /// generate_overall=True)` gives its OVERALL row: counts summed, ratios recomputed from the
    /// sums, MOTP the mean over all matches (each part's MOTP weighted by its detections; parts
    /// without detections, whose MOTP is NaN, are left out, where py-motmetrics would return NaN).
    pub fn combined(parts: &[MotMetrics]) -> MotMetrics {
        let sum = |f: fn(&MotMetrics) -> u64| parts.iter().map(f).sum::<u64>();
        let fsum = |f: fn(&MotMetrics) -> f64| parts.iter().map(f).sum::<f64>();
        let ratio = |a: f64, b: f64| if b == 0.0 { f64::NAN } else { a / b };
        let num_objects = sum(|m| m.num_objects);
        let num_predictions = sum(|m| m.num_predictions);
        let num_detections = sum(|m| m.num_detections);
        let num_false_positives = sum(|m| m.num_false_positives);
        let num_misses = sum(|m| m.num_misses);
        let num_switches = sum(|m| m.num_switches);
        let (idtp, idfp, idfn) = (fsum(|m| m.idtp), fsum(|m| m.idfp), fsum(|m| m.idfn));
        let matched: Vec<&MotMetrics> = parts.iter().filter(|m| m.num_detections > 0).collect();
        let motp_weighted: f64 = matched.iter().map(|m| m.motp * m.num_detections as f64).sum();
        MotMetrics {
            num_frames: sum(|m| m.num_frames),
            num_objects,
            num_predictions,
            num_unique_objects: sum(|m| m.num_unique_objects),
            num_matches: sum(|m| m.num_matches),
            num_switches,
            num_false_positives,
            num_misses,
            num_detections,
            num_fragmentations: sum(|m| m.num_fragmentations),
            num_transfer: sum(|m| m.num_transfer),
            num_ascend: sum(|m| m.num_ascend),
            num_migrate: sum(|m| m.num_migrate),
            mostly_tracked: sum(|m| m.mostly_tracked),
            partially_tracked: sum(|m| m.partially_tracked),
            mostly_lost: sum(|m| m.mostly_lost),
            mota: 1.0
                - ratio(
                    (num_misses + num_switches + num_false_positives) as f64,
                    num_objects as f64,
                ),
            motp: ratio(motp_weighted, num_detections as f64),
            precision: ratio(num_detections as f64, (num_false_positives + num_detections) as f64),
            recall: ratio(num_detections as f64, num_objects as f64),
            idtp,
            idfp,
            idfn,
            idp: ratio(idtp, idtp + idfp),
            idr: ratio(idtp, idtp + idfn),
            idf1: ratio(2.0 * idtp, (num_objects + num_predictions) as f64),
        }
    }
}

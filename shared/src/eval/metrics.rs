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
    /// No counts, ratios undefined: the base the constructors fill in.
    pub(crate) const NO_RATIOS: MotMetrics = MotMetrics {
        num_frames: 0,
        num_objects: 0,
        num_predictions: 0,
        num_unique_objects: 0,
        num_matches: 0,
        num_switches: 0,
        num_false_positives: 0,
        num_misses: 0,
        num_detections: 0,
        num_fragmentations: 0,
        num_transfer: 0,
        num_ascend: 0,
        num_migrate: 0,
        mostly_tracked: 0,
        partially_tracked: 0,
        mostly_lost: 0,
        mota: f64::NAN,
        motp: f64::NAN,
        precision: f64::NAN,
        recall: f64::NAN,
        idtp: 0.0,
        idfp: 0.0,
        idfn: 0.0,
        idp: f64::NAN,
        idr: f64::NAN,
        idf1: f64::NAN,
    };

    /// The ratios computed from the counts, as py-motmetrics computes them (a zero denominator
    /// gives NaN); MOTP from the summed distance of every match and switch.
    pub(crate) fn with_ratios(self, matched_distance_sum: f64) -> MotMetrics {
        let ratio = |a: f64, b: f64| if b == 0.0 { f64::NAN } else { a / b };
        let (objects, detections) = (self.num_objects as f64, self.num_detections as f64);
        let errors = (self.num_misses + self.num_switches + self.num_false_positives) as f64;
        let (idtp, idfp, idfn) = (self.idtp, self.idfp, self.idfn);
        MotMetrics {
            mota: 1.0 - ratio(errors, objects),
            motp: ratio(matched_distance_sum, detections),
            precision: ratio(detections, detections + self.num_false_positives as f64),
            recall: ratio(detections, objects),
            idp: ratio(idtp, idtp + idfp),
            idr: ratio(idtp, idtp + idfn),
            idf1: ratio(2.0 * idtp, objects + self.num_predictions as f64),
            ..self
        }
    }

    /// The metrics of several sequences as one, as py-motmetrics' `compute_many(...,
    /// generate_overall=True)` gives its OVERALL row: counts summed, ratios recomputed from the
    /// sums, MOTP the mean over all matches (each part's MOTP weighted by its detections; parts
    /// without detections, whose MOTP is NaN, are left out, where py-motmetrics would return NaN).
    pub fn combined(parts: &[MotMetrics]) -> MotMetrics {
        let sum = |f: fn(&MotMetrics) -> u64| parts.iter().map(f).sum::<u64>();
        let fsum = |f: fn(&MotMetrics) -> f64| parts.iter().map(f).sum::<f64>();
        let matched_distance_sum: f64 = parts
            .iter()
            .filter(|m| m.num_detections > 0)
            .map(|m| m.motp * m.num_detections as f64)
            .sum();
        MotMetrics {
            num_frames: sum(|m| m.num_frames),
            num_objects: sum(|m| m.num_objects),
            num_predictions: sum(|m| m.num_predictions),
            num_unique_objects: sum(|m| m.num_unique_objects),
            num_matches: sum(|m| m.num_matches),
            num_switches: sum(|m| m.num_switches),
            num_false_positives: sum(|m| m.num_false_positives),
            num_misses: sum(|m| m.num_misses),
            num_detections: sum(|m| m.num_detections),
            num_fragmentations: sum(|m| m.num_fragmentations),
            num_transfer: sum(|m| m.num_transfer),
            num_ascend: sum(|m| m.num_ascend),
            num_migrate: sum(|m| m.num_migrate),
            mostly_tracked: sum(|m| m.mostly_tracked),
            partially_tracked: sum(|m| m.partially_tracked),
            mostly_lost: sum(|m| m.mostly_lost),
            idtp: fsum(|m| m.idtp),
            idfp: fsum(|m| m.idfp),
            idfn: fsum(|m| m.idfn),
            ..MotMetrics::NO_RATIOS
        }
        .with_ratios(matched_distance_sum)
    }
}

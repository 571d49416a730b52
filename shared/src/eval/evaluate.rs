//! Evaluating a hypothesis table against a ground-truth table.

use thiserror::Error;

use super::accumulator::MotAccumulator;
use super::measure::Measure;
use super::metrics::MotMetrics;
use crate::annotations::{TrackRow, TrackTable};

/// Options that py-motmetrics applies when it loads files.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalOptions {
    /// Ground-truth rows with a confidence below this are ignored (MOTChallenge marks rows
    /// not to consider with 0; py-motmetrics loads ground truth with `min_confidence = 1`).
    /// Their frames still count, as in py-motmetrics.
    pub gt_min_confidence: f64,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self { gt_min_confidence: 1.0 }
    }
}

/// Why an evaluation could not run.
#[derive(Debug, Error, PartialEq)]
pub enum EvalError {
    #[error("{which} row for id {id} in frame {frame} has no {needed}; {hint}")]
    MissingGeometry {
        which: &'static str,
        frame: u32,
        id: i64,
        needed: &'static str,
        hint: &'static str,
    },
}

/// Evaluates `hyp` against `gt`, frame by frame over every frame either table has, as
/// py-motmetrics' `compare_to_groundtruth` does.
pub fn evaluate(
    gt: &TrackTable,
    hyp: &TrackTable,
    measure: &Measure,
    options: &EvalOptions,
) -> Result<MotMetrics, EvalError> {
    check_geometry(gt, "ground-truth", measure)?;
    check_geometry(hyp, "hypothesis", measure)?;
    let mut acc = MotAccumulator::new();
    let (mut objects, mut hyps, mut distances) = (Vec::new(), Vec::new(), Vec::new());
    let mut gt_frames = gt.frames().peekable();
    let mut hyp_frames = hyp.frames().peekable();
    loop {
        let frame = match (gt_frames.peek(), hyp_frames.peek()) {
            (None, None) => break,
            (Some(g), None) => g.0,
            (None, Some(h)) => h.0,
            (Some(g), Some(h)) => g.0.min(h.0),
        };
        let gt_rows: &[TrackRow] = gt_frames.next_if(|f| f.0 == frame).map_or(&[], |f| f.1);
        let hyp_rows: &[TrackRow] = hyp_frames.next_if(|f| f.0 == frame).map_or(&[], |f| f.1);
        objects.clear();
        hyps.clear();
        distances.clear();
        let considered = || gt_rows.iter().filter(|r| r.confidence >= options.gt_min_confidence);
        objects.extend(considered().map(|r| r.id));
        hyps.extend(hyp_rows.iter().map(|r| r.id));
        for g in considered() {
            for h in hyp_rows {
                distances.push(measure.distance(g, h).expect("geometry checked above"));
            }
        }
        acc.update(&objects, &hyps, &distances);
    }
    let mut metrics = acc.metrics();
    metrics.motp = measure.motp(acc.matched_distances());
    Ok(metrics)
}

fn check_geometry(table: &TrackTable, which: &'static str, measure: &Measure) -> Result<(), EvalError> {
    let (needed, hint) = if measure.uses_boxes() {
        ("image box", "IoU evaluation needs boxes (MOTChallenge CSV or PETS XML)")
    } else {
        (
            "ground-plane position",
            "give ground-plane tracks, MOT15 world columns, or a calibration to project boxes",
        )
    };
    let missing = table.rows().iter().find(|r| {
        if measure.uses_boxes() {
            r.bbox.is_none()
        } else {
            r.ground.is_none()
        }
    });
    match missing {
        Some(r) => Err(EvalError::MissingGeometry {
            which,
            frame: r.frame,
            id: r.id,
            needed,
            hint,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BBox, GroundPoint};

    fn point(frame: u32, id: i64, x: f64) -> TrackRow {
        TrackRow::with_ground(frame, id, GroundPoint::new(x, 0.0))
    }

    #[test]
    fn frames_of_either_table_count_and_ignored_rows_do_not() {
        let mut ignored = point(3, 1, 0.0);
        ignored.confidence = 0.0;
        let gt = TrackTable::from_rows(vec![point(1, 1, 0.0), point(2, 1, 0.0), ignored, point(5, 1, 0.0)]);
        let hyp = TrackTable::from_rows(vec![point(1, 9, 0.2), point(2, 9, 0.1), point(4, 9, 0.0)]);
        let m = evaluate(&gt, &hyp, &Measure::Euclidean { max_m: 1.0 }, &EvalOptions::default()).unwrap();
        assert_eq!(
            (
                m.num_frames,
                m.num_objects,
                m.num_matches,
                m.num_misses,
                m.num_false_positives
            ),
            (5, 3, 2, 1, 1)
        );
        assert!((m.motp - 0.15).abs() < 1e-12);
    }

    #[test]
    fn missing_geometry_is_an_error_naming_the_row() {
        let gt = TrackTable::from_rows(vec![TrackRow::with_box(4, 2, BBox::new(0.0, 0.0, 1.0, 1.0))]);
        let e = evaluate(&gt, &gt, &Measure::Euclidean { max_m: 1.0 }, &EvalOptions::default()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("ground-truth row for id 2 in frame 4 has no ground-plane position"),
            "{e}"
        );
    }
}

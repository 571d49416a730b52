//! Evaluating a hypothesis table against a ground-truth table.

use thiserror::Error;

use super::accumulator::MotAccumulator;
use super::events::MotEvent;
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
    accumulate(gt, hyp, measure, options, |acc, _, objects, hyps, distances| {
        acc.update(objects, hyps, distances)
    })
}

/// Feeds every frame of either table to an accumulator through `step` (accumulator, frame,
/// objects, hypotheses, distances) and returns its metrics with the measure's MOTP.
fn accumulate(
    gt: &TrackTable,
    hyp: &TrackTable,
    measure: &Measure,
    options: &EvalOptions,
    mut step: impl FnMut(&mut MotAccumulator, u32, &[i64], &[i64], &[f64]),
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
        step(&mut acc, frame, &objects, &hyps, &distances);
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

/// [`evaluate`], also returning every event in frame order (within a frame
/// in py-motmetrics' order). The metrics are the same, bit for bit.
pub fn evaluate_events(
    gt: &TrackTable,
    hyp: &TrackTable,
    measure: &Measure,
    options: &EvalOptions,
) -> Result<(MotMetrics, Vec<MotEvent>), EvalError> {
    let mut events = Vec::new();
    let metrics = accumulate(gt, hyp, measure, options, |acc, frame, objects, hyps, distances| {
        acc.update_logged(frame, objects, hyps, distances, &mut events)
    })?;
    Ok((metrics, events))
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

#[cfg(test)]
mod event_tests {
    use super::*;
    use crate::annotations::TrackRow;
    use crate::eval::MotEventKind;
    use crate::geometry::GroundPoint;
    use MotEventKind::*;

    fn at(frame: u32, id: i64, x: f64, y: f64) -> TrackRow {
        TrackRow::with_ground(frame, id, GroundPoint::new(x, y))
    }

    const GROUND: Measure = Measure::Euclidean { max_m: 1.0 };

    fn brief(events: &[MotEvent]) -> Vec<(u32, MotEventKind, Option<i64>, Option<i64>)> {
        events.iter().map(|e| (e.frame, e.kind, e.object, e.hyp)).collect()
    }

    /// Object 1 is followed by hypothesis 10, lost in frame 2 (10 wanders 3 m off: a miss and
    /// a false positive), then picked up by hypothesis 20 in frame 3 (a switch).
    #[test]
    fn a_miss_a_false_positive_and_a_switch_are_logged_where_they_happen() {
        let gt = TrackTable::from_rows(vec![at(1, 1, 0.0, 0.0), at(2, 1, 0.5, 0.0), at(3, 1, 1.0, 0.0)]);
        let hyp = TrackTable::from_rows(vec![at(1, 10, 0.1, 0.0), at(2, 10, 3.5, 0.0), at(3, 20, 1.2, 0.0)]);
        let (m, events) = evaluate_events(&gt, &hyp, &GROUND, &EvalOptions::default()).unwrap();
        assert_eq!(
            brief(&events),
            vec![
                (1, Match, Some(1), Some(10)),
                (2, Miss, Some(1), None),
                (2, FalsePositive, None, Some(10)),
                (3, Switch, Some(1), Some(20)),
            ]
        );
        assert!((events[0].distance.unwrap() - 0.1).abs() < 1e-12);
        assert!((events[3].distance.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!((events[1].distance, events[2].distance), (None, None));
        assert_eq!(
            (m.num_matches, m.num_misses, m.num_false_positives, m.num_switches),
            (1, 1, 1, 1)
        );
    }

    /// A small deterministic generator (SplitMix64), so the case needs no extra crate.
    struct Mix(u64);
    impl Mix {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// People walking, tracked with noise, gaps, spurious tracks and swapped ids.
    fn generated(seed: u64) -> (TrackTable, TrackTable) {
        let mut rng = Mix(seed);
        let (mut gt, mut hyp) = (Vec::new(), Vec::new());
        for person in 0..12i64 {
            let (x0, y0) = (rng.next() * 20.0, rng.next() * 20.0);
            let (vx, vy) = (rng.next() - 0.5, rng.next() - 0.5);
            let (start, len) = (1 + (rng.next() * 30.0) as u32, 10 + (rng.next() * 60.0) as u32);
            for f in start..start + len {
                let t = (f - start) as f64;
                let (x, y) = (x0 + vx * t, y0 + vy * t);
                gt.push(at(f, person, x, y));
                if rng.next() < 0.15 {
                    continue;
                }
                // Every third person's track changes id halfway.
                let id = if person % 3 == 0 && t > len as f64 / 2.0 {
                    100 + person
                } else {
                    person
                };
                let (dx, dy) = ((rng.next() - 0.5) * 1.6, (rng.next() - 0.5) * 1.6);
                hyp.push(at(f, id, x + dx, y + dy));
            }
        }
        for f in 1..90 {
            if rng.next() < 0.3 {
                hyp.push(at(f, 500 + f as i64, rng.next() * 20.0, rng.next() * 20.0));
            }
        }
        (TrackTable::from_rows(gt), TrackTable::from_rows(hyp))
    }

    #[test]
    fn counted_events_agree_with_the_metrics_and_the_metrics_with_evaluate() {
        for seed in [1, 2, 3] {
            let (gt, hyp) = generated(seed);
            let options = EvalOptions::default();
            let (m, events) = evaluate_events(&gt, &hyp, &GROUND, &options).unwrap();
            let count = |k: MotEventKind| events.iter().filter(|e| e.kind == k).count() as u64;
            assert!(
                m.num_misses > 0 && m.num_false_positives > 0 && m.num_switches > 0,
                "{m:?}"
            );
            assert_eq!(count(Match), m.num_matches);
            assert_eq!(count(Switch), m.num_switches);
            assert_eq!(count(Miss), m.num_misses);
            assert_eq!(count(FalsePositive), m.num_false_positives);
            assert!(events.windows(2).all(|w| w[0].frame <= w[1].frame));
            let plain = evaluate(&gt, &hyp, &GROUND, &options).unwrap();
            // Bit-identical, NaN ratios included (Debug prints every field exactly).
            assert_eq!(format!("{plain:?}"), format!("{m:?}"));
        }
    }
}

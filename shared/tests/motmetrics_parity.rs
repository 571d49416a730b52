//! The evaluator against py-motmetrics 1.4.0: the two MOTChallenge cases bundled with
//! py-motmetrics (IoU 0.5) and constructed ground-plane cases, every metric to 1e-9.
//! Expected values come from `scripts/compare-motmetrics.sh`, which runs py-motmetrics.

use std::path::{Path, PathBuf};

use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::eval::{EvalOptions, Measure, MotMetrics, evaluate};
use serde_json::Value;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/motmetrics")
}

fn expected() -> Value {
    let text = std::fs::read_to_string(fixtures().join("expected.json")).expect("expected.json");
    serde_json::from_str(&text).expect("expected.json parses")
}

fn measure_of(spec: &Value) -> Measure {
    let (kind, v) = spec.as_object().and_then(|o| o.iter().next()).expect("one measure");
    let v = v.as_f64().unwrap();
    match kind.as_str() {
        "iou" => Measure::Iou { min_iou: v },
        "euclidean" => Measure::Euclidean { max_m: v },
        "paper_radius" => Measure::PaperRadius { radius_m: v },
        other => panic!("unknown measure {other}"),
    }
}

/// Compares every key py-motmetrics reported; returns the disagreements.
fn disagreements(ours: &MotMetrics, theirs: &Value) -> Vec<String> {
    let ours = serde_json::to_value(ours).unwrap();
    let theirs = theirs.as_object().unwrap();
    assert_eq!(theirs.len(), 26, "fixture holds all 26 metrics");
    let mut bad = Vec::new();
    for (key, want) in theirs {
        let got = &ours[key];
        let ok = match (got.as_f64(), want.as_f64()) {
            (Some(g), Some(w)) => (g - w).abs() <= 1e-9 * w.abs().max(1.0),
            _ => got.is_null() && want.is_null(),
        };
        if !ok {
            bad.push(format!("{key}: ours {got}, py-motmetrics {want}"));
        }
    }
    bad
}

#[test]
fn mot_challenge_cases_equal_py_motmetrics() {
    let expected = expected();
    for (name, case) in expected["mot"].as_object().unwrap() {
        let dir = data_file(&format!("motmetrics/{name}")).unwrap();
        let (gt, _) = read_tracks(dir.join("gt.txt")).unwrap();
        let (hyp, _) = read_tracks(dir.join("test.txt")).unwrap();
        let metrics = evaluate(&gt, &hyp, &measure_of(&case["measure"]), &EvalOptions::default()).unwrap();
        let bad = disagreements(&metrics, &case["metrics"]);
        assert!(bad.is_empty(), "{name}:\n{}", bad.join("\n"));
    }
    // The published headline figures, independent of the fixture file.
    let (gt, _) = read_tracks(data_file("motmetrics/TUD-Campus/gt.txt").unwrap()).unwrap();
    let (hyp, _) = read_tracks(data_file("motmetrics/TUD-Campus/test.txt").unwrap()).unwrap();
    let m = evaluate(&gt, &hyp, &Measure::Iou { min_iou: 0.5 }, &EvalOptions::default()).unwrap();
    assert!(
        (m.mota - 0.526462).abs() < 5e-7 && (m.motp - 0.277201).abs() < 5e-7,
        "{m:?}"
    );
}

#[test]
fn ground_plane_cases_equal_py_motmetrics() {
    let expected = expected();
    let cases = expected["ground"].as_object().unwrap();
    assert!(cases.len() >= 3);
    for (name, case) in cases {
        let (gt, _) = read_tracks(fixtures().join(name).join("gt.csv")).unwrap();
        let (hyp, _) = read_tracks(fixtures().join(name).join("hyp.csv")).unwrap();
        for ev in case["evaluations"].as_array().unwrap() {
            let measure = measure_of(&ev["measure"]);
            let metrics = evaluate(&gt, &hyp, &measure, &EvalOptions::default()).unwrap();
            let bad = disagreements(&metrics, &ev["metrics"]);
            assert!(bad.is_empty(), "{name} {measure:?}:\n{}", bad.join("\n"));
            // The cases exercise what they were built for: switches, misses, false positives.
            assert!(metrics.num_switches > 0 && metrics.num_misses > 0 && metrics.num_false_positives > 0);
        }
    }
}

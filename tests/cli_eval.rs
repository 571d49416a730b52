//! `crowdtrack eval` and `crowdtrack ground-truth` run as a user runs them.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn shared_data(rel: &str) -> PathBuf {
    let base = std::env::var_os("CROWDTRACK_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    base.join("data").join(rel)
}

fn crowdtrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
        .args(args)
        .output()
        .expect("crowdtrack runs")
}

fn json_of(out: &Output) -> Value {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn eval_reports_py_motmetrics_figures_as_table_and_json() {
    let gt = shared_data("motmetrics/TUD-Stadtmitte/gt.txt");
    let hyp = shared_data("motmetrics/TUD-Stadtmitte/test.txt");
    let v = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&gt),
        "--hyp",
        s(&hyp),
        "--iou",
        "0.5",
        "--json",
    ]));
    let m = &v;
    assert!((m["mota"].as_f64().unwrap() - 0.564014).abs() < 5e-7, "{m}");
    assert!((m["motp"].as_f64().unwrap() - 0.345904).abs() < 5e-7, "{m}");
    assert_eq!(m["num_switches"], 7);
    assert_eq!(v["measure"], "IoU >= 0.5");
    for key in [
        "mota",
        "motp",
        "idf1",
        "num_switches",
        "num_false_positives",
        "num_misses",
        "precision",
        "recall",
        "num_frames",
    ] {
        assert!(v[key].is_number(), "{key} missing from {v}");
    }

    let table = crowdtrack(&["eval", "--gt", s(&gt), "--hyp", s(&hyp), "--iou", "0.5"]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(
        table.status.success() && text.contains("MOTA") && text.contains("56.4%"),
        "{text}"
    );
}

#[test]
fn ground_truth_from_s2l2_boxes_matches_the_metres_and_evaluates_perfectly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s2l2-ground.csv");
    let xml = shared_data("pets2009/annotations/PETS2009-S2L2.xml");
    let cal = shared_data("pets2009/calibration/View_001.xml");
    let gt = shared_data("pets2009/mot/PETS09-S2L2/gt/gt.txt");
    let v = json_of(&crowdtrack(&[
        "ground-truth",
        "--annotations",
        s(&xml),
        "--calibration",
        s(&cal),
        "--out",
        s(&out),
        "--compare",
        s(&gt),
        "--json",
    ]));
    assert_eq!(v["rows_written"], 10_292);
    assert!(v["agreement"]["mean_m"].as_f64().unwrap() < 0.2, "{v}");

    // The boxes' own feet, evaluated against the boxes through the same camera: perfect.
    let v = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&xml),
        "--calibration",
        s(&cal),
        "--hyp",
        s(&out),
        "--paper-radius",
        "0.5",
        "--feet-area",
        "--json",
    ]));
    assert_eq!(v["mota"], 1.0);
    assert_eq!(v["motp"], 1.0);
    assert_eq!(v["feet_area"]["pooled"], 1.0);
    // Against gt.txt's own metres (10-column MOT15): gt.txt marks 651 rows with confidence 0,
    // which py-motmetrics ignores, so by default those tracks are false positives...
    let v = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&gt),
        "--hyp",
        s(&out),
        "--dist",
        "1.0",
        "--json",
    ]));
    assert_eq!(v["num_false_positives"], 651);
    assert_eq!(v["num_misses"], 0);
    // ...and with every row considered, the tracks match all of them, losing only MOTP.
    let v = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&gt),
        "--hyp",
        s(&out),
        "--dist",
        "1.0",
        "--min-gt-confidence",
        "0",
        "--json",
    ]));
    assert_eq!(v["mota"], 1.0, "{v}");
    assert!(v["motp"].as_f64().unwrap() < 0.2, "{v}");
}

#[test]
fn bad_input_is_a_clear_error_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "1,1,10,10,5,5,1,-1,-1,-1\n2,1,10,ten,5,5,1,-1,-1,-1\n").unwrap();
    let gt = shared_data("motmetrics/TUD-Campus/gt.txt");
    let out = crowdtrack(&["eval", "--gt", s(&gt), "--hyp", s(&bad), "--iou", "0.5"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success());
    assert!(err.contains(&format!("{}:2:", bad.display())), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    let missing = dir.path().join("missing.txt");
    let out = crowdtrack(&["eval", "--gt", s(&missing), "--hyp", s(&gt)]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        !out.status.success() && err.contains("missing.txt") && err.contains("No such file"),
        "{err}"
    );

    // Boxes with no way onto the ground plane.
    let out = crowdtrack(&["eval", "--gt", s(&gt), "--hyp", s(&gt), "--dist", "1"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success() && err.contains("--calibration"), "{err}");

    let out = crowdtrack(&["eval", "--gt", s(&gt), "--hyp", s(&gt), "--iou", "1.5"]);
    assert!(!out.status.success());
}

#[test]
fn help_shows_examples() {
    for args in [&["--help"][..], &["eval", "--help"], &["ground-truth", "--help"]] {
        let out = crowdtrack(args);
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(out.status.success() && text.contains("Examples:"), "{args:?}: {text}");
    }
}

//! `crowdtrack eval` and `crowdtrack ground-truth` run as a user runs them.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

use crowdtrack_shared::data_paths::data_file;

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
    let gt = data_file("motmetrics/TUD-Stadtmitte/gt.txt").unwrap();
    let hyp = data_file("motmetrics/TUD-Stadtmitte/test.txt").unwrap();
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
    let xml = data_file("pets2009/annotations/PETS2009-S2L2.xml").unwrap();
    let cal = data_file("pets2009/calibration/View_001.xml").unwrap();
    let gt = data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap();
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
    let gt = data_file("motmetrics/TUD-Campus/gt.txt").unwrap();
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

/// The MOTChallenge layout scripts/motmetrics/make_fixtures.py's `layout_folder` builds: both
/// py-motmetrics cases, TUD-Stadtmitte's results space-separated, a file named eval* and a
/// result without ground truth.
fn layout_folder(root: &std::path::Path) {
    for name in ["TUD-Campus", "TUD-Stadtmitte"] {
        std::fs::create_dir_all(root.join("gt").join(name).join("gt")).unwrap();
        std::fs::copy(
            data_file(&format!("motmetrics/{name}/gt.txt")).unwrap(),
            root.join("gt").join(name).join("gt/gt.txt"),
        )
        .unwrap();
    }
    let results = root.join("results");
    std::fs::create_dir_all(&results).unwrap();
    std::fs::copy(
        data_file("motmetrics/TUD-Campus/test.txt").unwrap(),
        results.join("TUD-Campus.txt"),
    )
    .unwrap();
    let text = std::fs::read_to_string(data_file("motmetrics/TUD-Stadtmitte/test.txt").unwrap()).unwrap();
    std::fs::write(results.join("TUD-Stadtmitte.txt"), text.replace(',', " ")).unwrap();
    std::fs::write(results.join("eval-notes.txt"), "not a result\n").unwrap();
    std::fs::write(results.join("Extra.txt"), "1,1,10,10,20,40,1,-1,-1,-1\n").unwrap();
}

#[test]
fn a_motchallenge_folder_scores_as_py_motmetrics_eval_motchallenge() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    layout_folder(root);
    let out = crowdtrack(&[
        "eval",
        "--gt-folder",
        s(&root.join("gt")),
        "--hyp-folder",
        s(&root.join("results")),
        "--json",
    ]);
    let v = json_of(&out);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let fixture: Value = serde_json::from_str(
        &std::fs::read_to_string(
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shared/tests/fixtures/motmetrics/expected.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let theirs = fixture["folder"]["sequences"].as_object().unwrap();
    assert_eq!(v["measure"], "IoU >= 0.5", "eval_motchallenge's default");
    let ours: Vec<(&str, &Value)> = v["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["name"].as_str().unwrap(), s))
        .chain([("OVERALL", &v["overall"])])
        .collect();
    assert_eq!(ours.len(), theirs.len(), "{v}");
    for (name, metrics) in ours {
        let want = theirs[name].as_object().unwrap();
        assert_eq!(want.len(), 26);
        for (key, w) in want {
            let got = &metrics[key];
            let ok = match (got.as_f64(), w.as_f64()) {
                (Some(g), Some(w)) => (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                _ => got.is_null() && w.is_null(),
            };
            assert!(ok, "{name} {key}: ours {got}, py-motmetrics {w}");
        }
    }
    assert_eq!(v["not_scored"], serde_json::json!(["Extra"]));
    assert!(
        stderr.contains("Extra.txt: no ground truth for sequence Extra; not scored"),
        "{stderr}"
    );
}

#[test]
fn an_empty_ground_truth_is_an_error_and_an_empty_hypothesis_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (empty, gt) = (
        dir.path().join("empty.txt"),
        data_file("motmetrics/TUD-Campus/gt.txt").unwrap(),
    );
    std::fs::write(&empty, "").unwrap();
    let out = crowdtrack(&["eval", "--gt", s(&empty), "--hyp", s(&gt), "--iou", "0.5"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("empty.txt: the ground truth has no rows"), "{stderr}");
    let out = crowdtrack(&["eval", "--gt", s(&gt), "--hyp", s(&empty), "--iou", "0.5", "--json"]);
    let v = json_of(&out);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        stderr.contains("warning:") && stderr.contains("the hypothesis has no rows"),
        "{stderr}"
    );
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1);
    assert_eq!(v["recall"].as_f64(), Some(0.0));
    assert_eq!(v["mota"].as_f64(), Some(0.0));
    assert!(v["precision"].is_null(), "0/0 is undefined, and said so: {v}");
}

#[test]
fn ground_truth_in_the_3d_layout_scores_as_the_same_points_in_metres() {
    // A constructed py-motmetrics case rewritten as MOT 3D ground truth (box -1, world x,y in
    // columns 8-9), every other line space-separated; scored against the same hypotheses.
    let case = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shared/tests/fixtures/motmetrics/sparse-walk");
    let dir = tempfile::tempdir().unwrap();
    let gt3d = dir.path().join("gt.txt");
    let rows: Vec<String> = std::fs::read_to_string(case.join("gt.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            let row = format!("{},{},-1,-1,-1,-1,1,{},{},0", f[0], f[1], f[2], f[3]);
            if i % 2 == 0 { row } else { row.replace(',', " ") }
        })
        .collect();
    std::fs::write(&gt3d, rows.join("\n") + "\n").unwrap();
    let hyp = case.join("hyp.csv");
    let from_3d = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&gt3d),
        "--hyp",
        s(&hyp),
        "--dist",
        "1.0",
        "--json",
    ]));
    let from_csv = json_of(&crowdtrack(&[
        "eval",
        "--gt",
        s(&case.join("gt.csv")),
        "--hyp",
        s(&hyp),
        "--dist",
        "1.0",
        "--json",
    ]));
    for key in ["mota", "motp", "idf1", "num_switches", "num_objects", "num_matches"] {
        assert_eq!(from_3d[key], from_csv[key], "{key}");
    }
    assert!(from_3d["num_objects"].as_u64().unwrap() > 100);
    // IoU needs boxes, which the 3D layout does not have.
    let out = crowdtrack(&["eval", "--gt", s(&gt3d), "--hyp", s(&hyp), "--iou", "0.5"]);
    assert!(!out.status.success());
}

#[test]
fn links_break_a_fused_runs_errors_down_by_supporting_views() {
    let dir = std::env::temp_dir().join(format!("ct-eval-links-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (gt, hyp, links) = (dir.join("gt.csv"), dir.join("tracks.csv"), dir.join("links.csv"));
    // Frame 1: object 1 tracked by 10 (three views); object 2 missed, 20 (one view) 1.5 m off.
    // Frame 2: 10 (two views) covers objects 1 and 2, 0.6 m apart; object 3 has nothing near.
    std::fs::write(&gt, "frame,id,x,y\n1,1,0,0\n1,2,5,0\n2,1,0,0\n2,2,0.6,0\n2,3,9,9\n").unwrap();
    std::fs::write(&hyp, "frame,id,x,y\n1,10,0.1,0\n1,20,5,1.5\n2,10,0.1,0\n").unwrap();
    std::fs::write(
        &links,
        "frame,pedestrian,view,track\n1,10,View_001,1\n1,10,View_002,1\n1,10,View_003,1\n1,20,View_001,2\n2,10,View_001,1\n2,10,View_002,1\n",
    )
    .unwrap();
    let args = ["eval", "--gt", s(&gt), "--hyp", s(&hyp), "--links", s(&links)];
    let v = json_of(&crowdtrack(&[&args[..], &["--json"]].concat()));
    let rows: Vec<(u64, u64, u64)> = v["support"]["by_views"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["views"].as_u64().unwrap(),
                r["rows"].as_u64().unwrap(),
                r["false_positives"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows, vec![(0, 0, 0), (1, 1, 1), (2, 1, 0), (3, 1, 0)], "{v}");
    let m = &v["support"]["misses"];
    assert_eq!(
        (m["misplaced"].as_u64(), m["covered"].as_u64(), m["untracked"].as_u64()),
        (Some(1), Some(1), Some(1))
    );
    assert_eq!(v["num_misses"], 3);
    // The table says the same; --links needs ground matching.
    let table = String::from_utf8(crowdtrack(&args).stdout).unwrap();
    assert!(
        table.contains("views supporting the row") && table.contains("1 placed too far off"),
        "{table}"
    );
    let e = crowdtrack(&[&args[..], &["--paper-radius", "0.5"]].concat());
    assert!(!e.status.success() && String::from_utf8_lossy(&e.stderr).contains("--links"));
    std::fs::remove_dir_all(&dir).unwrap();
}

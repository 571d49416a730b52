//! `frame-tracker track` on the real PETS09-S2L2 public detections, scored as MOTChallenge does
//! (image boxes, IoU 0.5, py-motmetrics' CLEAR MOT).

use crowdtrack_shared::annotations::read_mot_csv;
use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate};

use crowdtrack_shared::data_paths::data_file;

fn track(extra: &[&str]) -> (f64, f64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tracks.txt");
    let det = data_file("pets2009/mot/PETS09-S2L2/det/det.txt").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_frame-tracker"))
        .args([
            "track",
            "--detections",
            det.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let gt = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    let hyp = read_mot_csv(&out).unwrap();
    let m = evaluate(&gt, &hyp, &Measure::Iou { min_iou: 0.5 }, &EvalOptions::default()).unwrap();
    (m.mota, m.idf1, m.num_switches)
}

#[test]
fn s2l2_public_detections_are_tracked_above_the_published_trackers() {
    // Published trackers on these detections: MOTA 0.311-0.325 (two published trackers' outputs, scored with py-motmetrics: docs/frame-tracker.md).
    let (mota, idf1, switches) = track(&[]);
    eprintln!("greedy: MOTA {mota:.3} IDF1 {idf1:.3} switches {switches}");
    assert!(mota >= 0.40, "MOTA {mota}");
    let (h_mota, h_idf1, h_switches) = track(&["--assignment", "hungarian"]);
    eprintln!("hungarian: MOTA {h_mota:.3} IDF1 {h_idf1:.3} switches {h_switches}");
    assert!(h_mota >= 0.38, "MOTA {h_mota}");
    // The same seed, the same tracks.
    assert_eq!(track(&[]), (mota, idf1, switches));
}

#[test]
fn bad_detection_files_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("det.txt");
    std::fs::write(&bad, "1,-1,10,20,30,80,0.9,-1,-1,-1\n2,-1,ten,20,30,80,0.9,-1,-1,-1\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_frame-tracker"))
        .args(["track", "--detections", bad.to_str().unwrap(), "--out"])
        .arg(dir.path().join("t.txt"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("det.txt") && err.contains(":2"), "{err}");
}

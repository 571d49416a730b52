//! `frame-tracker track` on the real PETS09-S2L2 public detections, scored as MOTChallenge does
//! (image boxes, IoU 0.5, py-motmetrics' CLEAR MOT).

use crowdtrack_shared::annotations::read_mot_csv;
use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate};

use crowdtrack_shared::data_paths::data_file;

fn track(extra: &[&str]) -> (f64, f64, u64) {
    let det = data_file("pets2009/mot/PETS09-S2L2/det/det.txt").unwrap();
    let gt = data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap();
    track_file(&det, &gt, extra)
}

/// Tracks detections `det` with `extra` flags and scores the tracks against `gt`.
fn track_file(det: &std::path::Path, gt: &std::path::Path, extra: &[&str]) -> (f64, f64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tracks.txt");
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
    let gt = read_mot_csv(gt).unwrap();
    let hyp = read_mot_csv(&out).unwrap();
    let m = evaluate(&gt, &hyp, &Measure::Iou { min_iou: 0.5 }, &EvalOptions::default()).unwrap();
    (m.mota, m.idf1, m.num_switches)
}

/// Every third frame of a MOTChallenge file, renumbered from 1 (as `crowdtrack synth
/// --frame-step 3` makes a 2.33 frames/s sequence of a 7 frames/s one).
fn every_third_frame(from: &std::path::Path, to: &std::path::Path) {
    let text = std::fs::read_to_string(from).unwrap();
    let mut kept = String::new();
    for line in text.lines() {
        let (frame, rest) = line.split_once(',').unwrap();
        let frame: u32 = frame.parse().unwrap();
        if (frame - 1).is_multiple_of(3) {
            kept.push_str(&format!("{},{rest}\n", (frame - 1) / 3 + 1));
        }
    }
    std::fs::write(to, kept).unwrap();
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

#[test]
fn every_third_frame_is_tracked_at_its_own_frame_rate() {
    let dir = tempfile::tempdir().unwrap();
    let (det, gt) = (dir.path().join("det.txt"), dir.path().join("gt.txt"));
    every_third_frame(&data_file("pets2009/mot/PETS09-S2L2/det/det.txt").unwrap(), &det);
    every_third_frame(&data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap(), &gt);
    // Read at 7 frames/s, the tracker's windows and gates are three times too short in the
    // sequence's time, as when they were counted in frames; at its own rate it tracks.
    let (wrong, _, _) = track_file(&det, &gt, &["--fps", "7"]);
    let (right, idf1, _) = track_file(&det, &gt, &["--fps", "2.333"]);
    eprintln!("every third frame: MOTA {right:.3} (IDF1 {idf1:.3}) at 2.333 frames/s, {wrong:.3} read at 7");
    assert!(right >= 0.26 && right > wrong + 0.1, "{right} vs {wrong}");
}

#[test]
fn an_unusable_frame_rate_is_refused_by_flag() {
    let det = data_file("pets2009/mot/PETS09-S2L2/det/det.txt").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_frame-tracker"))
        .args(["track", "--fps", "0", "--detections", det.to_str().unwrap(), "--out"])
        .arg(dir.path().join("t.txt"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--fps: frame rate 0 is not in (0, 1000]"), "{err}");
}

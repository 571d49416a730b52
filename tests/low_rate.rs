//! The whole method at a third of PETS 2009's rate: the S2.L2 twin's walks seen at 2.33 frames/s
//! (every third frame of the motion), where between frames people walk 0.4-0.7 m and consecutive
//! boxes no longer overlap. With every parameter in seconds the pipeline tracks them above a
//! floor that the settings counted in frames did not reach on this twin (docs/frame-rates.md).

mod common;

use std::path::{Path, PathBuf};

use common::*;
use serde_json::Value;

fn scores_of(twin: &Path, tracks: &Path) -> Value {
    scores_against(&twin.join("ground_truth.csv"), tracks)
}

#[test]
fn a_twin_at_a_third_of_the_rate_is_tracked_above_what_frame_counted_settings_reach() {
    let dir = tempfile::tempdir().unwrap();
    let twin_dir = dir.path().join("twin");
    // 120 frames of motion, every third: 40 frames at 7/3 frames/s.
    twin_every(&twin_dir, 120, 3, &calibrations());
    let manifest = std::fs::read_to_string(twin_dir.join("sequence.toml")).unwrap();
    assert!(manifest.contains("fps = 2.333"), "{manifest}");
    let out = dir.path().join("run");
    let prefix = unique_prefix("low_rate");
    let pipeline = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml");
    let o = crowdtrack_run(&pipeline, &twin_dir.join("sequence.toml"), &out, &prefix);
    assert!(o.status.success(), "{}", run_failure(&o, &out));
    assert_clean(&prefix);
    let fuser: Value = serde_json::from_str(&std::fs::read_to_string(out.join("fuser.json")).unwrap()).unwrap();
    // The revision's 9 s lag is 21 frames at this rate (63 at 7 frames/s).
    assert_eq!(fuser["revision"]["lag_frames"], 21, "{fuser}");
    let revised = scores_of(&twin_dir, &out.join("revised_tracks.csv"));
    let (mota, recall) = (revised["mota"].as_f64().unwrap(), revised["recall"].as_f64().unwrap());
    assert!(mota > 0.55 && recall > 0.7, "revised: {revised}");
    let live = scores_of(&twin_dir, &out.join("tracks.csv"));
    assert!(live["mota"].as_f64().unwrap() > 0.5, "live: {live}");
}

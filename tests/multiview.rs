//! The whole method end to end on a short three-view S2.L2 twin: the real HOG detector,
//! frame-tracker, crowd-sim and fuser processes over shared memory, scored against the twin's
//! ground truth.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use serde_json::Value;

const FRAMES: u32 = 30;

fn pipeline(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines").join(name)
}

/// Runs `pipeline` over the twin in `dir`; returns the run's summary.
fn run(pipeline: &Path, twin: &Path, out: &Path, prefix: &str) -> Value {
    let o = crowdtrack(&[
        "run",
        pipeline.to_str().unwrap(),
        "--sequence",
        twin.join("sequence.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        prefix,
        "--json",
    ]);
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stderr),
        std::fs::read_dir(out.join("logs"))
            .map(|d| d
                .flatten()
                .map(|e| format!(
                    "{:?}: {}",
                    e.path(),
                    std::fs::read_to_string(e.path()).unwrap_or_default()
                ))
                .collect::<Vec<_>>()
                .join("\n"))
            .unwrap_or_default()
    );
    assert_eq!(leftovers(prefix), Vec::<PathBuf>::new(), "shared memory left behind");
    assert_eq!(
        processes_of(prefix),
        Vec::<String>::new(),
        "stage processes left running"
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn ground_scores(twin: &Path, out: &Path) -> Value {
    let o = crowdtrack(&[
        "eval",
        "--gt",
        twin.join("ground_truth.csv").to_str().unwrap(),
        "--hyp",
        out.join("tracks.csv").to_str().unwrap(),
        "--dist",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn the_whole_method_tracks_a_three_view_twin_and_the_simulator_changes_the_tracks() {
    let dir = tempfile::tempdir().unwrap();
    let twin_dir = dir.path().join("twin");
    twin(&twin_dir, FRAMES);

    let out = dir.path().join("orca");
    let summary = run(
        &pipeline("multiview.toml"),
        &twin_dir,
        &out,
        &unique_prefix("multiview"),
    );
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    assert_eq!(summary["frames"], FRAMES);
    let scores = ground_scores(&twin_dir, &out);
    // Trackers start people after 4 detections and the fuser after 2 more frames, so the first
    // frames are misses; ground-truth replay would score 1.0 with a mean distance of 0.
    let mota = scores["mota"].as_f64().unwrap();
    assert!(mota > 0.4, "ground MOTA {mota}: {scores}");
    assert!(scores["recall"].as_f64().unwrap() > 0.5, "{scores}");
    let motp = scores["motp"].as_f64().unwrap();
    assert!(motp > 0.02 && motp < 0.5, "mean matched distance {motp} m");
    let fuser: Value = serde_json::from_str(&std::fs::read_to_string(out.join("fuser.json")).unwrap()).unwrap();
    assert!(fuser["by_axes"].as_u64().unwrap() > 100, "{fuser}");
    // Samples from the second frame with pedestrians on (tracks of t make samples for t + 1).
    assert!(
        fuser["frames_with_samples"].as_u64().unwrap() >= (FRAMES - 10) as u64,
        "{fuser}"
    );
    for view in VIEWS {
        let fused = std::fs::read_to_string(out.join("views").join(view).join("fused.txt")).unwrap();
        assert!(
            fused.lines().count() > 50,
            "{view}: {} fused boxes",
            fused.lines().count()
        );
    }
    // The latency report has every stage.
    let latency = read_latency(&out);
    for stage in ["detector-View_001", "tracker-View_003", "crowd-sim", "fuser"] {
        assert_eq!(
            latency_entry(&latency, "stages", "stage", stage)["frames"],
            FRAMES,
            "{stage}"
        );
    }

    let vision = dir.path().join("vision-only");
    run(
        &pipeline("multiview-vision-only.toml"),
        &twin_dir,
        &vision,
        &unique_prefix("multiview_vision"),
    );
    let a = std::fs::read_to_string(out.join("tracks.csv")).unwrap();
    let b = std::fs::read_to_string(vision.join("tracks.csv")).unwrap();
    assert!(b.lines().count() > 100);
    assert_ne!(a, b, "the simulator's samples changed nothing");
    let fuser: Value = serde_json::from_str(&std::fs::read_to_string(vision.join("fuser.json")).unwrap()).unwrap();
    assert_eq!(fuser["frames_with_samples"], 0, "{fuser}");
}

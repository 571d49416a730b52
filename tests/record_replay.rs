//! `crowdtrack run --record` and `--replay`: a run replaying its recorded detections gives the
//! live run's tracks exactly, without running a detector; broken recordings are named.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use serde_json::Value;

const FRAMES: u32 = 12;

fn multiview() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml")
}

fn run_with(twin: &Path, out: &Path, prefix: &str, extra: &[&str]) -> std::process::Output {
    let o = crowdtrack_run_with(&multiview(), &twin.join("sequence.toml"), out, prefix, extra);
    assert_clean(prefix);
    o
}

fn ok(o: &std::process::Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A twin and a live run of it that recorded its detectors' outputs.
fn recorded(dir: &Path) -> (PathBuf, PathBuf) {
    let twin = dir.join("twin");
    common::twin(&twin, FRAMES);
    let live = dir.join("live");
    let summary = ok(&run_with(
        &twin,
        &live,
        &unique_prefix("rec"),
        &["--record", "detections,confidence"],
    ));
    assert_eq!(
        summary["recording"],
        live.join("recording").to_str().unwrap(),
        "{summary}"
    );
    (twin, live)
}

#[test]
fn replaying_recorded_detections_gives_the_live_tracks_without_a_detector() {
    let dir = tempfile::tempdir().unwrap();
    let (twin, live) = recorded(dir.path());
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(live.join("recording/recording.json")).unwrap()).unwrap();
    let files = index["files"].as_array().unwrap();
    assert_eq!(files.len(), 6, "detections and confidence of 3 views: {index}");
    for f in files {
        // One message per frame and the end marker.
        assert_eq!(f["messages"], FRAMES as u64 + 1, "{f}");
    }
    let replay = dir.path().join("replay");
    let o = run_with(
        &twin,
        &replay,
        &unique_prefix("replay"),
        &["--replay", live.join("recording").to_str().unwrap()],
    );
    let summary = ok(&o);
    assert_eq!(
        summary["replayed"],
        serde_json::json!(["detector (detections, confidence)"]),
        "{summary}"
    );
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    let tracks = std::fs::read_to_string(live.join("tracks.csv")).unwrap();
    assert!(
        tracks.lines().count() > FRAMES as usize,
        "the live run tracked people:\n{tracks}"
    );
    assert_eq!(std::fs::read_to_string(replay.join("tracks.csv")).unwrap(), tracks);
    for view in VIEWS {
        let d = |run: &Path| std::fs::read_to_string(run.join("views").join(view).join("detections.txt")).unwrap();
        assert_eq!(
            d(&replay),
            d(&live),
            "{view}: the replayed detections are the recorded ones"
        );
        // No HOG detector ran: the detector role's log is the replayer's.
        let log = std::fs::read_to_string(replay.join("logs").join(format!("detector-{view}.log"))).unwrap();
        assert!(!log.contains("the plan scores"), "{log}");
    }
}

#[test]
fn truncated_foreign_and_short_recordings_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let (twin, live) = recorded(dir.path());
    let recording = live.join("recording");
    let replay = |name: &str| {
        let o = run_with(
            &twin,
            &dir.path().join(name),
            &unique_prefix(name),
            &["--replay", recording.to_str().unwrap()],
        );
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let file = recording.join("detections-View_002.ctrec");
    let full = std::fs::read(&file).unwrap();
    std::fs::write(&file, &full[..full.len() - 10]).unwrap();
    let err = replay("truncated");
    assert!(
        err.contains("detector-View_002") && err.contains("detections-View_002.ctrec: truncated: message"),
        "{err}"
    );
    std::fs::write(&file, "frame,id,x,y\n1,1,0.5,0.5\n".repeat(20)).unwrap();
    let err = replay("foreign");
    assert!(
        err.contains("detections-View_002.ctrec: not a crowdtrack recording"),
        "{err}"
    );
    std::fs::write(&file, &full).unwrap();
    // A recording of a shorter run: the replayer names the file and the frame it lacks.
    let short = dir.path().join("short-twin");
    common::twin(&short, FRAMES / 2);
    let short_run = dir.path().join("short");
    ok(&run_with(
        &short,
        &short_run,
        &unique_prefix("short"),
        &["--record", "detections,confidence"],
    ));
    let o = run_with(
        &twin,
        &dir.path().join("longer"),
        &unique_prefix("longer"),
        &["--replay", short_run.join("recording").to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains(".ctrec: the recording ends before frame 7 (its last frame is 6)"),
        "{err}"
    );
    // Not a recording folder at all, and a stream name that does not exist.
    let o = crowdtrack(&[
        "run",
        multiview().to_str().unwrap(),
        "--sequence",
        twin.join("sequence.toml").to_str().unwrap(),
        "--out",
        dir.path().join("none").to_str().unwrap(),
        "--replay",
        twin.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not a recording folder"), "{err}");
    let o = crowdtrack(&[
        "run",
        multiview().to_str().unwrap(),
        "--out",
        dir.path().join("bad").to_str().unwrap(),
        "--record",
        "detections,pixels",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("`pixels` is not a stream"), "{err}");
}

//! Overload: the whole method (three views of the S2.L2 twin, real detector, frame-tracker,
//! crowd-sim and fuser processes) played live at three times the rate it sustains. Frames the
//! pipeline cannot take in time are skipped and listed, every other frame is tracked, no stage
//! loses a message, and the run completes with its tracks written.

mod common;

use std::collections::BTreeSet;
use std::path::PathBuf;

use common::*;
use serde_json::Value;

// Enough that a third of them, played, outlast the few frames trackers and the fuser take to
// start people.
const FRAMES: u32 = 45;

#[test]
fn a_live_run_at_three_times_the_sustained_rate_skips_frames_and_counts_every_one() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), FRAMES);
    let sequence = dir.path().join("twin/sequence.toml");
    let pipeline = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml");

    // What the pipeline sustains on this machine, as fast as it goes.
    let prefix = unique_prefix("overload_free");
    let free = dir.path().join("free");
    let o = crowdtrack_run(&pipeline, &sequence, &free, &prefix);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&prefix);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    let sustained = summary["latency"]["frames_per_s"].as_f64().unwrap();
    assert!(summary["skipped_frames"].as_array().unwrap().is_empty(), "{summary}");

    let prefix = unique_prefix("overload_live");
    let live = dir.path().join("live");
    let fps = format!("{:.3}", 3.0 * sustained);
    let o = crowdtrack_run_with(&pipeline, &sequence, &live, &prefix, &["--fps", &fps, "--live"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_clean(&prefix);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["status"], "completed", "{summary}");
    let skipped: BTreeSet<u32> = summary["skipped_frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_u64().unwrap() as u32)
        .collect();
    let tracked = summary["frames_tracked"].as_u64().unwrap();
    // Every frame is either skipped (listed) or published and tracked: nothing silent.
    assert!(!skipped.is_empty(), "at {fps} frames/s nothing was skipped: {summary}");
    assert_eq!(skipped.len() as u64 + tracked, FRAMES as u64, "{summary}");
    let latency = read_latency(&live);
    assert_eq!(latency["frames_published"].as_u64().unwrap(), tracked, "{latency}");
    // No stage lost a message: the skipped frames never entered the pipeline.
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    for stage in latency["stages"].as_array().unwrap() {
        assert_eq!(stage["dropped"], 0, "{stage}");
    }
    // Tracks are written for the frames played, none for the skipped ones. Trackers and the
    // fuser need a few played frames to start people, then the crowd is tracked to the end.
    let rows = read_tracks(&live.join("tracks.csv"));
    let frames: BTreeSet<u32> = rows.iter().map(|r| r.0).collect();
    let last_played = (1..=FRAMES).rev().find(|f| !skipped.contains(f)).unwrap();
    assert_eq!(
        frames.last(),
        Some(&last_played),
        "{} frames with tracks of {tracked}: {frames:?}",
        frames.len()
    );
    assert!(
        frames.is_disjoint(&skipped),
        "tracks for skipped frames: {frames:?} vs {skipped:?}"
    );
    eprintln!(
        "sustained {sustained:.2} frames/s; live at {fps}: {} skipped, {tracked} tracked",
        skipped.len()
    );
}

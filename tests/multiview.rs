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
    let o = crowdtrack_run(pipeline, &twin.join("sequence.toml"), out, prefix);
    assert!(o.status.success(), "{}", run_failure(&o, out));
    assert_eq!(leftovers(prefix), Vec::<PathBuf>::new(), "shared memory left behind");
    assert_eq!(
        processes_of(prefix),
        Vec::<String>::new(),
        "stage processes left running"
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn ground_scores(twin: &Path, out: &Path) -> Value {
    scores_of(twin, &out.join("tracks.csv"))
}

fn scores_of(twin: &Path, tracks: &Path) -> Value {
    scores_against(&twin.join("ground_truth.csv"), tracks)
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
    // The trackers' colour signatures reached the fuser (for re-identification).
    let (tracks, signed) = (
        fuser["view_tracks"].as_u64().unwrap(),
        fuser["signatures"].as_u64().unwrap(),
    );
    assert!(
        signed > tracks / 4 && signed <= tracks,
        "{signed} of {tracks} view tracks signed"
    );
    // Samples from the second frame with pedestrians on (tracks of t make samples for t + 1).
    assert!(
        fuser["frames_with_samples"].as_u64().unwrap() >= (FRAMES - 10) as u64,
        "{fuser}"
    );
    // The revised tracks: every frame of the live tracks written (the run is shorter than the
    // lag, so all of them at the end), the births written from the frames their tracks
    // waited, so fewer misses than live.
    let revision = &fuser["revision"];
    assert_eq!(revision["lag_frames"], 63, "{fuser}");
    assert!(revision["backfilled_rows"].as_u64().unwrap() > 0, "{fuser}");
    let frames_of = |path: &Path| -> std::collections::BTreeSet<u32> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let (live, written) = (
        frames_of(&out.join("tracks.csv")),
        frames_of(&out.join("revised_tracks.csv")),
    );
    assert!(
        live.len() > 20 && live.is_subset(&written),
        "live {live:?}, revised {written:?}"
    );
    let revised = scores_of(&twin_dir, &out.join("revised_tracks.csv"));
    assert!(
        revised["num_misses"].as_u64().unwrap() < scores["num_misses"].as_u64().unwrap(),
        "revised {revised}, live {scores}"
    );
    assert!(revised["mota"].as_f64().unwrap() > 0.4, "{revised}");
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

#[test]
fn a_view_that_sees_nobody_neither_stalls_nor_breaks_the_loop() {
    // View 3's frames are a blank wall: its detector finds nobody, its tracker publishes empty
    // particle sets every frame, and the fuser, the simulator and the other trackers go on.
    let dir = tempfile::tempdir().unwrap();
    let twin_dir = dir.path().join("twin");
    twin(&twin_dir, 12);
    let blank = image::RgbImage::from_pixel(768, 576, image::Rgb([128, 128, 128]));
    for f in 1..=12 {
        blank.save(twin_dir.join(format!("View_003/img/{f:06}.jpg"))).unwrap();
    }
    let out = dir.path().join("out");
    let summary = run(
        &pipeline("multiview.toml"),
        &twin_dir,
        &out,
        &unique_prefix("blank_view"),
    );
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    let latency = read_latency(&out);
    assert_eq!(latency_entry(&latency, "stages", "stage", "fuser")["frames"], 12);
    let v3 = std::fs::read_to_string(out.join("logs/tracker-View_003.log")).unwrap_or_default();
    assert!(!v3.contains("error"), "{v3}");
    let links = std::fs::read_to_string(out.join("links.csv")).unwrap();
    assert!(links.contains("View_001"), "the other views still track: {links}");
    assert!(!links.contains("View_003"), "nobody to link in the blank view");
}

#[test]
fn the_demo_tracks_a_twin_it_renders_scores_it_and_draws_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let prefix = unique_prefix("demo");
    let demo = crowdtrack_json(&[
        "demo",
        "--frames",
        "12",
        "--frame-pictures",
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--json",
    ]);
    assert_eq!(leftovers(&prefix), Vec::<PathBuf>::new());
    assert_eq!(demo["frames_dropped"], 0, "{demo}");
    let mota = demo["ground"]["mota"].as_f64().unwrap();
    assert!(mota.is_finite() && mota > -1.0 && mota < 1.0, "{demo}");
    for view in VIEWS {
        let pictures: Vec<_> = std::fs::read_dir(out.join("pictures").join(view))
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(pictures.len(), 12, "{view}");
        // A video per view too: ffmpeg is installed with the build's Debian packages.
        let video = out.join("pictures").join(format!("{view}.mp4"));
        let listed = demo["picture_files"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["path"] == video.to_str().unwrap());
        assert!(
            listed.is_some_and(|f| f["frames"] == 12 && f["bytes"].as_u64() > Some(1000)),
            "{view}: {demo}"
        );
        assert!(video.is_file(), "{}", video.display());
    }
    // Boxes were drawn where the fuser put them: the drawn frame differs from the rendered one.
    let fused = std::fs::read_to_string(out.join("run/views/View_001/fused.txt")).unwrap();
    let frame: u32 = fused
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let drawn = image::open(out.join(format!("pictures/View_001/{frame:06}.png")))
        .unwrap()
        .to_rgb8();
    let plain = image::open(out.join(format!("twin/View_001/img/{frame:06}.jpg")))
        .unwrap()
        .to_rgb8();
    let changed = drawn.pixels().zip(plain.pixels()).filter(|(a, b)| a != b).count();
    assert!(changed > 500, "{changed} pixels drawn");
    let overview = image::open(out.join("pictures/overview.png")).unwrap();
    assert!(
        overview.width() >= 1152 && overview.height() > 900,
        "{}x{}",
        overview.width(),
        overview.height()
    );
    assert!(out.join("pictures/birdseye.png").exists());
}

#[test]
fn the_ablation_runs_every_variant_the_papers_protocol_and_a_peer_on_one_detection() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ablation");
    let prefix = unique_prefix("ablation");
    // A "peer" that knows the truth, and keeps what it was given to look at.
    let peer = "cp {twin}/ground_truth.csv {out} && cp -r {detections} {out}.detections && echo {fps} > {out}.fps";
    let results = crowdtrack_json(&[
        "ablation",
        "--seeds",
        "1",
        "--frames",
        "10",
        "--variants",
        "orca,none",
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--peer-command",
        peer,
        "--json",
    ]);
    for k in 0..4 {
        assert_eq!(leftovers(&format!("{prefix}_{k}")), Vec::<PathBuf>::new());
    }
    let runs = results["runs"].as_array().unwrap();
    let names: Vec<String> = runs
        .iter()
        .map(|r| format!("{}-{}", r["protocol"].as_str().unwrap(), r["variant"].as_str().unwrap()))
        .collect();
    assert_eq!(
        names,
        [
            "automatic-orca",
            "automatic-none",
            "paper-orca",
            "paper-none",
            "automatic-peer"
        ]
    );
    // Seed 1 is one the defaults were chosen on: marked, and summarised over all seeds only.
    assert!(runs.iter().all(|r| r["tuned"] == true), "{runs:?}");
    assert!(
        results["summary"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["seeds"] == "all")
    );
    // The peer was scored like the variants, and paired with them.
    let peer_run = &runs[4];
    assert_eq!(peer_run["ground"]["mota"].as_f64(), Some(1.0), "{peer_run}");
    let paired = results["paired"].as_array().unwrap();
    let orca_peer = paired
        .iter()
        .find(|p| p["a"] == "orca" && p["b"] == "peer")
        .expect("orca - peer");
    assert!(orca_peer["mota"]["mean"].as_f64().unwrap() < 0.0, "{orca_peer}");
    // It saw the pipelines' detections, every view, as person boxes (0.6 x 64 by 0.75 x 128 of
    // a window: 0.4 wide per tall), at the twin's frame rate.
    let tracks = out.join("seed-1/peer/tracks.csv");
    let fps: f64 = std::fs::read_to_string(tracks.with_extension("csv.fps"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert_eq!(fps, 7.0);
    for view in ["View_001", "View_002", "View_003"] {
        let windows = std::fs::read_to_string(out.join(format!("seed-1/orca/views/{view}/detections.txt"))).unwrap();
        let persons =
            std::fs::read_to_string(out.join(format!("seed-1/peer/tracks.csv.detections/{view}.txt"))).unwrap();
        assert_eq!(windows.lines().count(), persons.lines().count(), "{view}");
        assert!(persons.lines().count() > 0, "{view}: no detections");
        for line in persons.lines() {
            let c: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
            assert!((c[4] / c[5] - 0.4).abs() < 0.01, "{view}: {line}");
        }
    }
    for r in runs.iter().filter(|r| r["protocol"] == "paper") {
        assert_eq!(r["paper"]["feet_area"].as_array().unwrap().len(), 3, "{r}");
        let motp = r["paper"]["motp"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&motp), "{r}");
    }
    // The detector ran once: every later run read its detections from the cache.
    let log = std::fs::read_to_string(out.join("seed-1/none/logs/detector-View_001.log")).unwrap();
    assert!(log.contains("10 of 10 frames' detections from the cache"), "{log}");
    let first = std::fs::read_to_string(out.join("seed-1/orca/logs/detector-View_001.log")).unwrap();
    assert!(first.contains("0 of 10 frames' detections from the cache"), "{first}");
    assert!(out.join("ablation.png").exists() && out.join("results.json").exists());
}

#[test]
fn a_tracker_shadowed_by_itself_scores_the_same_and_another_is_scored_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let twin_dir = dir.path().join("twin");
    twin(&twin_dir, FRAMES);
    let sequence = twin_dir.join("sequence.toml");
    let tracker = "tracker={bin_dir}/frame-tracker stage {common} --hog-windows";
    let mut reports = Vec::new();
    for (name, shadow) in [
        ("itself", tracker.to_string()),
        ("hungarian", format!("{tracker} --assignment hungarian --particles 40")),
    ] {
        let out = dir.path().join(name);
        let prefix = unique_prefix(&format!("trackshadow_{name}"));
        let o = crowdtrack_run_with(
            &pipeline("multiview.toml"),
            &sequence,
            &out,
            &prefix,
            &["--shadow", &shadow],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_clean(&prefix);
        let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
        let report = summary["shadow"].clone();
        assert!(
            report["scoring"].as_str().unwrap().starts_with("view tracks:"),
            "{report}"
        );
        for side in ["main", "shadow"] {
            for key in ["mota", "idf1", "precision", "recall"] {
                assert!(report[side][key].is_f64(), "{side} {key}: {report}");
            }
            assert_eq!(report[side]["dropped"], 0, "{report}");
        }
        // The fuser saw only the pipeline's tracker: the fused tracks have all its work.
        let latency = read_latency(&out);
        for view in VIEWS {
            assert_eq!(
                latency_entry(&latency, "stages", "stage", &format!("shadow-tracker-{view}"))["frames"],
                FRAMES
            );
        }
        let main: Vec<String> = VIEWS
            .iter()
            .map(|v| std::fs::read_to_string(out.join("views").join(v).join("view-tracks.txt")).unwrap())
            .collect();
        let shadowed: Vec<String> = VIEWS
            .iter()
            .map(|v| std::fs::read_to_string(out.join("shadow/views").join(v).join("view-tracks.txt")).unwrap())
            .collect();
        assert!(main.iter().all(|t| t.lines().count() > 20), "view tracks: {main:?}");
        reports.push((
            report,
            main,
            shadowed,
            std::fs::read_to_string(out.join("tracks.csv")).unwrap(),
        ));
    }
    // The same tracker, fed back the same fused positions at the same frames, tracks the same.
    let (same, main, shadowed, _) = &reports[0];
    assert_eq!(main, shadowed);
    for key in ["mota", "idf1", "precision", "recall"] {
        assert_eq!(same["main"][key], same["shadow"][key], "{key}: {same}");
    }
    // Another tracker tracks differently, and leaves the pipeline's tracks alone.
    let (other, main2, shadowed2, fused2) = &reports[1];
    assert_eq!(main, main2, "the shadow changed the pipeline's trackers");
    assert_ne!(main2, shadowed2);
    assert_eq!(&reports[0].3, fused2, "the shadow changed the fused tracks");
    assert_eq!(same["main"]["mota"], other["main"]["mota"]);
}

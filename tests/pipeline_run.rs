//! `crowdtrack run` end to end: real stage processes over real shared memory, on a generated
//! three-view sequence (real PETS calibrations, S2.L2 motion).

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;
use serde_json::Value;

fn run(pipeline: &std::path::Path, out: &std::path::Path, prefix: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        pipeline.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        prefix,
        "--json",
    ];
    args.extend_from_slice(extra);
    crowdtrack(&args)
}

/// Starts a 40-frame, 3-view run at 10 fps in the background and returns once all 8 stage
/// processes are up (frames are flowing), for tests that interrupt a run.
fn start_paced_run(dir: &std::path::Path, prefix: &str, stderr: std::process::Stdio) -> std::process::Child {
    let seq = generate_sequence(dir, 40);
    let pipeline = write_pipeline(dir, &seq.manifest, "");
    let out = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
        .args([
            "run",
            pipeline.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--prefix",
            prefix,
            "--fps",
            "10",
        ])
        .stderr(stderr)
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while processes_of(prefix).len() < 8 && start.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

#[test]
fn multi_view_run_delivers_every_frame_through_every_stage() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 12);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    let out = dir.path().join("out");
    let prefix = unique_prefix("multiview");
    let o = run(&pipeline, &out, &prefix, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["frames"], 12);
    assert_eq!(summary["leftover_files_removed"], 0);

    // Every person visible in some view comes out where S2.L2 has them (boxes and particles
    // travel as f32, hence the millimetre tolerance).
    let tracks = read_tracks(&out.join("tracks.csv"));
    assert_eq!(tracks.len(), seq.truth.len());
    for (t, g) in tracks.iter().zip(&seq.truth) {
        assert_eq!((t.0, t.1), (g.0, g.1));
        assert!(ground(t.2, t.3).distance(&ground(g.2, g.3)) < 1e-3, "{t:?} vs {g:?}");
    }

    // Each view's detections, as the detector stage published them, are written per view and
    // equal the boxes it replayed.
    for v in VIEWS {
        let written =
            crowdtrack_shared::annotations::read_mot_csv(out.join("views").join(v).join("detections.txt")).unwrap();
        let replayed = crowdtrack_shared::annotations::read_mot_csv(dir.path().join(v).join("gt.txt")).unwrap();
        assert_eq!(written.len(), replayed.len(), "{v}");
        for (a, b) in written.rows().iter().zip(replayed.rows()) {
            assert_eq!((a.frame, a.id), (b.frame, b.id));
            let (ba, bb) = (a.bbox.unwrap(), b.bbox.unwrap());
            assert!(
                (ba.x - bb.x).abs() < 1e-3 && (ba.h - bb.h).abs() < 1e-3,
                "{v}: {ba:?} vs {bb:?}"
            );
        }
    }
    assert_eq!(summary["per_view_detections"].as_array().unwrap().len(), 3);

    // The latency report covers 3 detectors, 3 trackers, the simulator and the fuser, each
    // having handled all 12 frames with nothing dropped, and every edge of the architecture.
    let latency = read_latency(&out);
    let stages = latency["stages"].as_array().unwrap();
    assert_eq!(stages.len(), 8);
    for s in stages {
        assert_eq!(s["frames"], 12, "{s}");
        assert_eq!(s["dropped"], 0, "{s}");
        assert!(s["work"]["p50_us"].as_f64().unwrap() > 0.0);
    }
    let edges: Vec<String> = latency["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| format!("{} -> {}", e["stream"].as_str().unwrap(), e["to"].as_str().unwrap()))
        .collect();
    for v in VIEWS {
        for e in [
            format!("frames[{v}] -> detector-{v}"),
            format!("detections[{v}] -> tracker-{v}"),
            format!("particles[{v}] -> fuser"),
            format!("feedback[{v}] -> tracker-{v}"),
        ] {
            assert!(edges.contains(&e), "missing edge {e} in {edges:?}");
        }
    }
    assert!(edges.contains(&"tracks -> crowd-sim".to_string()) && edges.contains(&"samples -> fuser".to_string()));
    assert_eq!(latency["end_to_end"]["count"], 12);

    // The trace names one track per stage instance plus the launcher, one slice per frame.
    let trace: Value = serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    let threads = events.iter().filter(|e| e["name"] == "thread_name").count();
    let slices = events.iter().filter(|e| e["ph"] == "X").count();
    assert_eq!((threads, slices), (9, 9 * 12));
    assert_clean(&prefix);
}

#[test]
fn a_stage_is_swapped_by_editing_its_command() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 6);
    // Another detector: replays only the odd ids of each view's boxes from its own file.
    for v in VIEWS {
        let text = std::fs::read_to_string(dir.path().join(v).join("gt.txt")).unwrap();
        let odd: String = text
            .lines()
            .filter(|l| l.split(',').nth(1).unwrap().parse::<i64>().unwrap() % 2 == 1)
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(dir.path().join(format!("odd-{v}.csv")), odd).unwrap();
    }
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    edit_pipeline(
        &pipeline,
        &[(
            "stage replay-detector {common}\"",
            "stage replay-detector {common} --detections {pipeline_dir}/odd-{view}.csv\"",
        )],
    );
    let out = dir.path().join("out");
    let prefix = unique_prefix("swap");
    let o = run(&pipeline, &out, &prefix, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tracks = read_tracks(&out.join("tracks.csv"));
    let expected: Vec<_> = seq.truth.iter().filter(|t| t.1 % 2 == 1).collect();
    assert!(!expected.is_empty());
    assert_eq!(tracks.len(), expected.len());
    assert!(tracks.iter().all(|t| t.1 % 2 == 1));
    assert_clean(&prefix);
}

#[test]
fn a_killed_stage_is_reported_by_name_and_everything_stops() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 20);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    edit_pipeline(
        &pipeline,
        &[
            ("--particles 16\"", "--particles 16\"\n"),
            (
                "stage replay-detector {common}\"",
                "stage replay-detector {common} --die-after 5\"",
            ),
        ],
    );
    let prefix = unique_prefix("kill");
    let o = run(&pipeline, &dir.path().join("out"), &prefix, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("stage `detector-View_00") && err.contains("killed by signal 9 (SIGKILL)"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_clean(&prefix);
}

#[test]
fn a_stage_that_never_becomes_ready_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 2);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    // A real program that never opens the run's services (its $0 names the run, so the test
    // can see whether it was stopped).
    edit_pipeline(
        &pipeline,
        &[
            ("ready_timeout_s = 20", "ready_timeout_s = 1"),
            (
                "command = \"{bin} stage constant-velocity {common} --samples 2\"",
                "command = \"sh -c 'sleep 60' {prefix}\"",
            ),
        ],
    );
    let prefix = unique_prefix("ready");
    let o = run(&pipeline, &dir.path().join("out"), &prefix, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("stage(s) crowd-sim did not report ready within 1 s"),
        "{err}"
    );
    assert_clean(&prefix);
}

#[test]
fn malformed_pipeline_files_name_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 1);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    let text = std::fs::read_to_string(&pipeline).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        text.replace(
            "per_view = true\ncommand = \"{bin} stage box",
            "per_view = \"yes\"\ncommand = \"{bin} stage box",
        ),
    )
    .unwrap();
    let o = crowdtrack(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains(&format!("{}:13:", bad.display())) && err.contains("boolean"),
        "{err}"
    );
    std::fs::write(&bad, text.replace("{common} --samples", "{common} {nope} --samples")).unwrap();
    let o = crowdtrack(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("stage `crowd-sim`: command: unknown placeholder {nope}"),
        "{err}"
    );
    std::fs::write(
        &bad,
        text.replace("max_in_flight = 2\n", "max_in_flight = 2\nviews = [\"View_009\"]\n"),
    )
    .unwrap();
    let o = crowdtrack(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("views: `View_009` is not a view"),
        "{err}"
    );
}

#[test]
fn parallel_runs_never_collide() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 8);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    let prefixes: Vec<String> = (0..3).map(|_| unique_prefix("parallel")).collect();
    let children: Vec<_> = prefixes
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let out = dir.path().join(format!("out{i}"));
            Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
                .args([
                    "run",
                    pipeline.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                    "--prefix",
                    p,
                    "--json",
                ])
                .output()
        })
        .collect();
    for (i, c) in children.into_iter().enumerate() {
        let o = c.unwrap();
        assert!(o.status.success(), "run {i}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            read_tracks(&dir.path().join(format!("out{i}/tracks.csv"))).len(),
            seq.truth.len()
        );
    }
    prefixes.iter().for_each(|p| assert_clean(p));
}

#[test]
fn ctrl_c_stops_every_stage_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("sigint");
    let child = start_paced_run(dir.path(), &prefix, std::process::Stdio::piped());
    std::thread::sleep(Duration::from_millis(800));
    // SAFETY: signalling our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_clean(&prefix);
}

#[test]
fn stages_notice_a_dead_launcher_and_exit() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("orphans");
    let mut child = start_paced_run(dir.path(), &prefix, std::process::Stdio::null());
    std::thread::sleep(Duration::from_millis(500));
    child.kill().unwrap(); // SIGKILL: the launcher cannot clean up
    child.wait().unwrap();
    // Every stage sees its launcher gone on its next tick and exits on its own.
    let start = std::time::Instant::now();
    while !processes_of(&prefix).is_empty() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(processes_of(&prefix), Vec::<String>::new());
    // What the killed launcher left is removed by the next node of the same prefix; here the
    // test removes it.
    for f in leftovers(&prefix) {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn a_stalled_view_is_named_and_everything_stops() {
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 20);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    // The detectors stay alive but stop handling frames after 4.
    edit_pipeline(
        &pipeline,
        &[
            ("stall_timeout_s = 20", "stall_timeout_s = 1"),
            (
                "stage replay-detector {common}\"",
                "stage replay-detector {common} --hang-after 4\"",
            ),
        ],
    );
    let prefix = unique_prefix("stall");
    let o = run(&pipeline, &dir.path().join("out"), &prefix, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("stall: ")
            && VIEWS.iter().all(|v| err.contains(&format!("detector-{v}")))
            && err.contains("did not finish frame 5 within 1 s"),
        "{err}"
    );
    assert_clean(&prefix);
}

#[test]
fn the_crowd_sim_stage_fills_its_role_in_a_pipeline() {
    let crowd_sim = std::path::Path::new(env!("CARGO_BIN_EXE_crowdtrack")).with_file_name("crowd-sim");
    assert!(
        crowd_sim.exists(),
        "{} is not built: run the tests with `cargo test --workspace`",
        crowd_sim.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let seq = generate_sequence(dir.path(), 10);
    let pipeline = write_pipeline(dir.path(), &seq.manifest, "");
    edit_pipeline(
        &pipeline,
        &[(
            "{bin} stage constant-velocity {common} --samples 2",
            "{bin_dir}/crowd-sim stage {common} --model orca --samples 8",
        )],
    );
    let out = dir.path().join("out");
    let prefix = unique_prefix("orca");
    let o = run(&pipeline, &out, &prefix, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read_tracks(&out.join("tracks.csv")).len(), seq.truth.len());
    let latency = read_latency(&out);
    let sim = latency_entry(&latency, "stages", "stage", "crowd-sim");
    assert_eq!(sim["frames"], 10);
    let samples = latency_entry(&latency, "edges", "stream", "samples");
    // Samples for frames 2-10 reach the fuser (the prediction for frame 11 may arrive after it ends).
    assert!(samples["latency"]["count"].as_u64().unwrap() >= 9, "{samples}");
    assert_clean(&prefix);
}

#[test]
fn the_hog_detector_stage_detects_on_real_frames_in_shared_memory() {
    // The first 8 real S2.L1 frames, through the detector stage (frames read in place in
    // shared memory); its detections must equal `detector detect` on the same JPEG files.
    let cached = crowdtrack_shared::data_paths::pets2009_s2l1_manifest();
    let dir = tempfile::tempdir().unwrap();
    let manifest = s2l1_excerpt(dir.path(), 8);
    let pipeline = write_pipeline(dir.path(), &manifest, "");
    edit_pipeline(
        &pipeline,
        &[(
            "{bin} stage replay-detector {common}",
            "{bin_dir}/detector stage {common} --threads 1",
        )],
    );
    let out = dir.path().join("out");
    let prefix = unique_prefix("hog");
    let o = run(&pipeline, &out, &prefix, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let staged = std::fs::read_to_string(out.join("views/View_001/detections.txt")).unwrap();
    let frames_dir = dir.path().join("img");
    std::fs::create_dir(&frames_dir).unwrap();
    let img = cached.parent().unwrap().join("View_001/img");
    for f in 1..=8 {
        let name = format!("{f:06}.jpg");
        std::fs::copy(img.join(&name), frames_dir.join(&name)).unwrap();
    }
    // `detector detect` on the same JPEG files, with `extra` arguments: its MOTChallenge rows.
    let detect = |extra: &[&std::ffi::OsStr]| {
        let cli = std::process::Command::new(
            std::path::Path::new(env!("CARGO_BIN_EXE_crowdtrack")).with_file_name("detector"),
        )
        .args(["detect", "--threads", "1", "--frames"])
        .arg(&frames_dir)
        .args(extra)
        .output()
        .unwrap();
        assert!(cli.status.success(), "{}", String::from_utf8_lossy(&cli.stderr));
        String::from_utf8_lossy(&cli.stdout).into_owned()
    };
    // Same boxes per frame (the launcher writes MOTChallenge rows with its own number format).
    let boxes = |text: &str| -> Vec<(u32, i64, i64, i64, i64)> {
        let mut v: Vec<_> = text
            .lines()
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
                (
                    f[0] as u32,
                    f[2].round() as i64,
                    f[3].round() as i64,
                    f[4].round() as i64,
                    f[5].round() as i64,
                )
            })
            .collect();
        v.sort();
        v
    };
    // By default the stage plans from the view's calibration in the manifest and finds what
    // `detector detect --calibration` finds.
    let log = std::fs::read_to_string(out.join("logs/detector-View_001.log")).unwrap();
    assert!(log.contains("the plan scores"), "{log}");
    let calibration = crowdtrack_shared::data_paths::data_file("pets2009/calibration/View_001.xml").unwrap();
    let direct = detect(&["--calibration".as_ref(), calibration.as_os_str()]);
    let (ours, direct) = (boxes(&staged), boxes(&direct));
    assert!(ours.len() >= 8, "people are visible in every frame: {ours:?}");
    assert_eq!(ours, direct);
    let latency = read_latency(&out);
    let det = latency_entry(&latency, "stages", "stage", "detector-View_001");
    assert_eq!(det["frames"], 8, "{det}");
    assert_eq!(det["dropped"], 0, "{det}");
    assert_clean(&prefix);

    // With --full-pyramid it scores every window, as `detector detect` without a calibration.
    edit_pipeline(
        &pipeline,
        &[(
            "detector stage {common} --threads 1",
            "detector stage {common} --threads 1 --full-pyramid",
        )],
    );
    let full_out = dir.path().join("full");
    let prefix = unique_prefix("hog_full");
    let o = run(&pipeline, &full_out, &prefix, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = std::fs::read_to_string(full_out.join("logs/detector-View_001.log")).unwrap();
    assert!(!log.contains("the plan scores"), "{log}");
    let staged = std::fs::read_to_string(full_out.join("views/View_001/detections.txt")).unwrap();
    let (full, direct) = (boxes(&staged), boxes(&detect(&[])));
    assert!(full.len() >= 8, "{full:?}");
    assert_eq!(full, direct);
    assert_ne!(full, ours, "the plan changed nothing");
    assert_clean(&prefix);
}

#[test]
fn the_single_view_pipeline_tracks_real_s2l1_frames() {
    // pipelines/pets2009-s2l1-single-view.toml on the first 40 real frames: HOG detector stage
    // -> frame-tracker stage publishing its own ground-plane tracks, and View_001.txt.
    use crowdtrack_shared::annotations::{TrackTable, feet_on_ground, read_ground_csv, read_mot_csv, read_pets_xml};
    use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate};
    let dir = tempfile::tempdir().unwrap();
    let frames = 40;
    let manifest = s2l1_excerpt(dir.path(), frames);
    let pipeline = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/pets2009-s2l1-single-view.toml");
    let out = dir.path().join("out");
    let prefix = unique_prefix("single");
    let o = run(&pipeline, &out, &prefix, &["--sequence", manifest.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&prefix);
    let gt = read_pets_xml(data_file("pets2009/annotations/PETS2009-S2L1.xml").unwrap()).unwrap();
    let gt = TrackTable::from_rows(gt.rows().iter().filter(|r| r.frame <= frames).cloned().collect());
    let camera =
        crowdtrack_shared::geometry::TsaiCamera::from_xml_file(data_file("pets2009/calibration/View_001.xml").unwrap())
            .unwrap();
    let (gt_ground, _) = feet_on_ground(&gt, &camera);
    let tracks = read_ground_csv(out.join("tracks.csv")).unwrap();
    let ground = evaluate(
        &gt_ground,
        &tracks,
        &Measure::Euclidean { max_m: 1.0 },
        &EvalOptions::default(),
    )
    .unwrap();
    let boxes = read_mot_csv(out.join("View_001.txt")).unwrap();
    let image = evaluate(&gt, &boxes, &Measure::Iou { min_iou: 0.5 }, &EvalOptions::default()).unwrap();
    eprintln!("ground MOTA {:.3}, image MOTA {:.3}", ground.mota, image.mota);
    // Measured 0.558 and 0.429 on these 40 frames (targets start after 4 frames of detections,
    // which costs the first frames; the whole sequence gives 0.82 and 0.74).
    assert!(ground.mota > 0.5, "ground-plane MOTA {}", ground.mota);
    assert!(image.mota > 0.35, "image MOTA {}", image.mota);
    let latency = read_latency(&out);
    let tr = latency_entry(&latency, "stages", "stage", "tracker-View_001");
    assert_eq!(tr["frames"], frames, "{tr}");
    assert_eq!(tr["dropped"], 0, "{tr}");
}

#[test]
fn the_frame_tracker_stage_starts_annotated_people_with_their_ids() {
    // The paper's manual initialisation in the pipeline: the tracker stage starts one target per
    // annotated id, with that id, and no others.
    use crowdtrack_shared::annotations::{read_mot_csv, read_pets_xml};
    let dir = tempfile::tempdir().unwrap();
    let manifest = s2l1_excerpt(dir.path(), 12);
    let pipeline = dir.path().join("single.toml");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/pets2009-s2l1-single-view.toml"),
        &pipeline,
    )
    .unwrap();
    edit_pipeline(
        &pipeline,
        &[("--publish-tracks", "--publish-tracks --init-from-annotations")],
    );
    let out = dir.path().join("out");
    let prefix = unique_prefix("manual");
    let o = run(&pipeline, &out, &prefix, &["--sequence", manifest.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&prefix);
    let gt = read_pets_xml(data_file("pets2009/annotations/PETS2009-S2L1.xml").unwrap()).unwrap();
    let tracks = read_mot_csv(out.join("View_001.txt")).unwrap();
    let ids = |rows: &[crowdtrack_shared::annotations::TrackRow]| {
        let mut v: Vec<i64> = rows.iter().map(|r| r.id).collect();
        v.sort_unstable();
        v
    };
    // Frame 1: exactly the annotated people, under their own ids.
    assert_eq!(ids(tracks.frame(1)), ids(gt.frame(1)));
    let annotated: std::collections::BTreeSet<i64> = (1..=12).flat_map(|f| ids(gt.frame(f))).collect();
    assert!(
        tracks.rows().iter().all(|r| annotated.contains(&r.id)),
        "no automatic starts"
    );
}

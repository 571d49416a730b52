//! Faults during a run of the whole method (three views of the S2.L2 twin, real detector,
//! frame-tracker, crowd-sim and fuser processes): a stage of each role killed with SIGKILL at a
//! random moment is named, the others are stopped, the run exits non-zero and still writes what
//! arrived (tracks, latency, trace, run.json with the status and the failed stage), and nothing
//! of the run is left in shared memory.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use serde_json::Value;

const FRAMES: u32 = 30;

/// The pids of the processes whose command line holds all of `words`.
fn pids_with(words: &[&str]) -> Vec<i32> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if words.iter().all(|w| cmd.contains(w)) && !cmd.contains("cargo") {
                found.push(pid);
            }
        }
    }
    found
}

/// A small deterministic generator: the same moments and victims on every run of the test.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Waits for `child` up to `limit`; its exit status and stderr.
fn wait_for(child: std::process::Child, limit: Duration) -> (std::process::ExitStatus, String, Duration) {
    let start = Instant::now();
    let mut child = child;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return (status, err, start.elapsed());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("the launcher did not end within {limit:?} of the kill");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn start_run(sequence: &Path, out: &Path, prefix: &str) -> std::process::Child {
    let pipeline = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml");
    start_pipeline(&pipeline, sequence, out, prefix)
}

fn start_pipeline(pipeline: &Path, sequence: &Path, out: &Path, prefix: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
        .arg("run")
        .arg(pipeline)
        .arg("--sequence")
        .arg(sequence)
        .arg("--out")
        .arg(out)
        .args(["--prefix", prefix, "--fps", "5", "--json"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the stage named `stage` of the run has a process; its pid.
fn stage_pid(prefix: &str, stage: &str) -> i32 {
    let start = Instant::now();
    loop {
        let pids = pids_with(&[prefix, &format!("--stage-name {stage} ")]);
        if let Some(&pid) = pids.first() {
            return pid;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "stage {stage} never started");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_stage_of_each_role_killed_mid_run_is_named_and_the_run_keeps_what_arrived() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), FRAMES);
    let sequence = dir.path().join("twin/sequence.toml");
    let mut rng = Lcg(15);
    for role in ["detector", "tracker", "crowd-sim", "fuser"] {
        let stage = match role {
            "detector" | "tracker" => format!("{role}-{}", VIEWS[(rng.next() * 3.0) as usize % 3]),
            _ => role.to_string(),
        };
        let prefix = unique_prefix(&format!("fault_{}", role.replace('-', "_")));
        let out = dir.path().join(role);
        let child = start_run(&sequence, &out, &prefix);
        let pid = stage_pid(&prefix, &stage);
        // Somewhere in the paced run's first half (the run takes FRAMES / 5 = 6 s once ready).
        std::thread::sleep(Duration::from_secs_f64(1.0 + 2.0 * rng.next()));
        assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0, "{stage} was gone already");
        let (status, err, took) = wait_for(child, Duration::from_secs(30));
        assert!(!status.success(), "{role}: {err}");
        assert!(
            err.contains(&format!("stage `{stage}`")) && err.contains("SIGKILL"),
            "{role}: {err}"
        );
        assert_clean(&prefix);
        let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(summary["status"], "failed", "{summary}");
        assert_eq!(summary["failed_stages"], serde_json::json!([stage]), "{summary}");
        assert!(summary["error"].as_str().unwrap().contains("SIGKILL"), "{summary}");
        let tracked = summary["frames_tracked"].as_u64().unwrap();
        assert!(tracked < FRAMES as u64, "{role}: {tracked} frames tracked after a kill");
        // What arrived is written: the tracks of the frames the fuser finished, and the timing.
        let tracks = read_tracks(&out.join("tracks.csv"));
        let frames: std::collections::BTreeSet<u32> = tracks.iter().map(|t| t.0).collect();
        assert!(
            frames.len() as u64 <= tracked,
            "{role}: {} frames in tracks.csv",
            frames.len()
        );
        let latency = read_latency(&out);
        assert!(latency["frames_published"].as_u64().unwrap() >= tracked, "{latency}");
        assert!(out.join("trace.json").exists());
        eprintln!(
            "{role}: killed {stage}; launcher ended {:.2} s later, {tracked} frames tracked",
            took.as_secs_f64()
        );
    }
}

/// multiview.toml with the detectors restarted on failure, at most `max` times each.
fn restarting_pipeline(dir: &Path, max: u32) -> PathBuf {
    let path = dir.join(format!("restart-{max}.toml"));
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml"),
        &path,
    )
    .unwrap();
    edit_pipeline(
        &path,
        &[(
            "outputs = [\"detections\", \"confidence\"]",
            &format!("outputs = [\"detections\", \"confidence\"]\nrestart = \"on-failure\"\nmax_restarts = {max}"),
        )],
    );
    path
}

/// Waits until the stage named `stage` of the run has a process other than `old`; its pid.
fn new_stage_pid(prefix: &str, stage: &str, old: i32) -> i32 {
    let start = Instant::now();
    loop {
        let pids = pids_with(&[prefix, &format!("--stage-name {stage} ")]);
        if let Some(&pid) = pids.iter().find(|p| **p != old) {
            return pid;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "stage {stage} was not restarted"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_detector_that_crashes_is_restarted_and_the_run_completes_counting_its_lost_frames() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), FRAMES);
    let sequence = dir.path().join("twin/sequence.toml");
    let stage = format!("detector-{}", VIEWS[1]);

    // Restarts allowed: killed once, it is started again and the run completes.
    let prefix = unique_prefix("restart_ok");
    let out = dir.path().join("restarted");
    let child = start_pipeline(&restarting_pipeline(dir.path(), 3), &sequence, &out, &prefix);
    let pid = stage_pid(&prefix, &stage);
    std::thread::sleep(Duration::from_secs(2));
    // Stopped first, so that frames wait in its queue when it dies: they are lost with it.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGSTOP) }, 0, "{stage} was gone already");
    std::thread::sleep(Duration::from_millis(600));
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
    let new_pid = new_stage_pid(&prefix, &stage, pid);
    let (status, err, _) = wait_for(child, Duration::from_secs(60));
    assert!(status.success(), "{err}");
    assert!(
        err.contains(&format!("stage `{stage}`")) && err.contains("restarting"),
        "{err}"
    );
    assert_clean(&prefix);
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed", "{summary}");
    let restarts = summary["restarts"].as_array().unwrap();
    assert_eq!(restarts.len(), 1, "{summary}");
    assert_eq!(restarts[0]["stage"], stage.as_str());
    assert_eq!(restarts[0]["restarted"], true);
    assert!(restarts[0]["exit"].as_str().unwrap().contains("SIGKILL"), "{summary}");
    // Every frame reached the fuser: the lost ones answered empty, and counted as the
    // detector's drops.
    assert_eq!(summary["frames_tracked"], FRAMES as u64, "{summary}");
    let lost = restarts[0]["frames_lost"].as_array().unwrap().len() as u64;
    assert!(lost >= 1, "frames were waiting for the stopped detector: {summary}");
    let latency = read_latency(&out);
    let entry = latency_entry(&latency, "stages", "stage", &stage);
    assert_eq!(entry["dropped"].as_u64().unwrap(), lost, "{entry}");
    assert_eq!(
        summary["latency"]["frames_dropped"].as_u64().unwrap(),
        lost,
        "{summary}"
    );
    // The restarted process worked on the frames after the crash, in the same log.
    let log = std::fs::read_to_string(out.join("logs").join(format!("{stage}.log"))).unwrap();
    assert!(log.contains("--- crowdtrack: restarting"), "{log}");
    assert!(entry["frames"].as_u64().unwrap() + lost >= FRAMES as u64 - 1, "{entry}");
    let tracks = read_tracks(&out.join("tracks.csv"));
    assert!(tracks.iter().any(|t| t.0 == FRAMES), "no tracks in the last frame");
    eprintln!("restarted {stage} (pid {pid} -> {new_pid}); {lost} frame(s) lost");

    // Out of restarts: the second crash fails the run, naming the stage.
    let prefix = unique_prefix("restart_out");
    let out = dir.path().join("out-of-restarts");
    let child = start_pipeline(&restarting_pipeline(dir.path(), 1), &sequence, &out, &prefix);
    let pid = stage_pid(&prefix, &stage);
    std::thread::sleep(Duration::from_secs(2));
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
    let second = new_stage_pid(&prefix, &stage, pid);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(unsafe { libc::kill(second, libc::SIGKILL) }, 0);
    let (status, err, _) = wait_for(child, Duration::from_secs(30));
    assert!(!status.success(), "{err}");
    assert!(
        err.contains(&format!("stage `{stage}`")) && err.contains("SIGKILL"),
        "{err}"
    );
    assert_clean(&prefix);
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    assert_eq!(summary["failed_stages"], serde_json::json!([stage]), "{summary}");
    assert_eq!(summary["restarts"].as_array().unwrap().len(), 1, "{summary}");
}

#[test]
fn a_simulator_a_fuser_and_a_tracker_killed_in_turn_are_restarted_and_every_frame_is_fused() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), FRAMES);
    let sequence = dir.path().join("twin/sequence.toml");
    let pipeline = dir.path().join("restart-all.toml");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml"),
        &pipeline,
    )
    .unwrap();
    let text = std::fs::read_to_string(&pipeline).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("outputs = ") {
                format!("{l}\nrestart = \"on-failure\"\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_eq!(text.matches("restart = ").count(), 4, "{text}");
    std::fs::write(&pipeline, text).unwrap();
    let prefix = unique_prefix("restart_all");
    let out = dir.path().join("out");
    let child = start_pipeline(&pipeline, &sequence, &out, &prefix);
    let victims = ["crowd-sim", "fuser", &format!("tracker-{}", VIEWS[0])].map(String::from);
    stage_pid(&prefix, "fuser");
    std::thread::sleep(Duration::from_secs(1));
    for stage in &victims {
        let pid = stage_pid(&prefix, stage);
        assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0, "{stage} was gone already");
        new_stage_pid(&prefix, stage, pid);
        std::thread::sleep(Duration::from_millis(700));
    }
    let (status, err, _) = wait_for(child, Duration::from_secs(90));
    assert!(status.success(), "{err}");
    assert_clean(&prefix);
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed", "{summary}");
    let restarted: Vec<&str> = summary["restarts"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["restarted"] == true)
        .map(|r| r["stage"].as_str().unwrap())
        .collect();
    assert_eq!(
        restarted,
        victims.iter().map(String::as_str).collect::<Vec<_>>(),
        "{summary}"
    );
    assert_eq!(summary["frames_tracked"], FRAMES as u64, "{summary}");
    let tracks = read_tracks(&out.join("tracks.csv"));
    assert!(tracks.iter().any(|t| t.0 == FRAMES), "no tracks in the last frame");
}

#[test]
fn a_restartable_stage_that_cannot_start_is_tried_max_restarts_times_then_named() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), 4);
    let sequence = dir.path().join("twin/sequence.toml");
    let pipeline = restarting_pipeline(dir.path(), 2);
    edit_pipeline(
        &pipeline,
        &[("--nms-overlap min-area", "--nms-overlap min-area --no-such-option")],
    );
    let prefix = unique_prefix("restart_never_ready");
    let out = dir.path().join("out");
    let child = start_pipeline(&pipeline, &sequence, &out, &prefix);
    let (status, err, _) = wait_for(child, Duration::from_secs(60));
    assert!(!status.success(), "{err}");
    assert!(
        err.contains("stage `detector-View_00") && err.contains("exit code"),
        "{err}"
    );
    assert_clean(&prefix);
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    // Each view's detector was tried three times: started, then restarted twice.
    let restarts = summary["restarts"].as_array().unwrap();
    assert!(!restarts.is_empty(), "{summary}");
    let failed = summary["failed_stages"][0].as_str().unwrap().to_string();
    assert_eq!(
        restarts.iter().filter(|r| r["stage"] == failed.as_str()).count(),
        2,
        "{summary}"
    );
    let log = std::fs::read_to_string(out.join("logs").join(format!("{failed}.log"))).unwrap();
    assert_eq!(log.matches("--- crowdtrack: restarting").count(), 2, "{log}");
    assert!(log.contains("--no-such-option"), "{log}");
}

//! A launcher killed with SIGKILL cannot clean up after itself: its stages notice and exit, and
//! what is left of the run in shared memory is removed by `crowdtrack cleanup` (dead runs only;
//! a live run beside it is untouched) or by the next run. While a run is live every file of it
//! is owner-only. Its own test binary: other runs starting in parallel would clean up first.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use serde_json::Value;

fn start(sequence: &std::path::Path, out: &std::path::Path, prefix: &str, fps: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
        .arg("run")
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml"))
        .arg("--sequence")
        .arg(sequence)
        .arg("--out")
        .arg(out)
        .args(["--prefix", prefix, "--fps", fps])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits until the run has published frames (its frame services exist and a stage is working).
fn wait_until_running(prefix: &str) {
    let start = Instant::now();
    while !leftovers(prefix).iter().any(|p| p.to_string_lossy().ends_with(".data")) {
        assert!(start.elapsed() < Duration::from_secs(60), "the run never started");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_secs(2));
}

fn cleanup(args: &[&str]) -> Vec<Value> {
    let o = crowdtrack(&[&["cleanup", "--json"], args].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<Value>(&o.stdout)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

fn row<'a>(rows: &'a [Value], prefix: &str) -> Option<&'a Value> {
    rows.iter().find(|r| r["prefix"] == prefix)
}

fn wait_gone(prefix: &str) {
    let start = Instant::now();
    while !processes_of(prefix).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "stages outlived their launcher"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_killed_launchers_files_are_removed_by_cleanup_and_a_live_run_is_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), 24);
    let sequence = dir.path().join("twin/sequence.toml");

    // A live run, paced so it outlasts everything below, and one whose launcher is killed.
    let live = unique_prefix("live");
    let mut live_child = start(&sequence, &dir.path().join("live"), &live, "2");
    let killed = unique_prefix("killed");
    let mut child = start(&sequence, &dir.path().join("killed"), &killed, "4");
    wait_until_running(&killed);
    wait_until_running(&live);
    // Every file of a live run is the user's alone (iceoryx2 makes one world-writable).
    for f in leftovers(&live) {
        if let Ok(m) = std::fs::symlink_metadata(&f)
            && m.is_file()
        {
            assert_eq!(
                m.permissions().mode() & 0o077,
                0,
                "{} is {:o}",
                f.display(),
                m.permissions().mode()
            );
        }
    }
    let stages = processes_of_pids(&killed);
    child.kill().unwrap();
    child.wait().unwrap();
    // Its stages see the launcher gone and exit; iceoryx2's management segment stays.
    wait_gone(&killed);
    wait_exited(&stages);
    assert!(!leftovers(&killed).is_empty(), "a killed launcher left nothing?");
    let rows = cleanup(&["--dry-run", "--min-idle", "0"]);
    assert_eq!(row(&rows, &killed).unwrap()["state"], "dead", "{rows:?}");
    assert_eq!(row(&rows, &live).unwrap()["state"], "live", "{rows:?}");
    assert!(!leftovers(&killed).is_empty(), "--dry-run removed files");
    let rows = cleanup(&["--min-idle", "0"]);
    assert!(
        row(&rows, &killed).unwrap()["removed"].as_u64().unwrap() > 0,
        "{rows:?}"
    );
    assert_clean(&killed);
    assert!(!leftovers(&live).is_empty(), "cleanup touched the live run");

    // A whole run killed at once (launcher and stages): its nodes are dead, and the next run
    // removes its files before starting.
    let all = unique_prefix("all");
    let mut child = start(&sequence, &dir.path().join("all"), &all, "4");
    wait_until_running(&all);
    // Frozen first, then killed: a stage that saw its launcher die before its own SIGKILL would
    // exit cleanly and remove the dead nodes, leaving a nodeless run that only the minute rule
    // removes (as it should, but that is not what this part tests).
    // The launcher first, so it spawns no stage after the listing.
    let mut pids = vec![child.id() as i32];
    unsafe { libc::kill(pids[0], libc::SIGSTOP) };
    loop {
        let new: Vec<i32> = processes_of_pids(&all)
            .into_iter()
            .filter(|p| !pids.contains(p))
            .collect();
        if new.is_empty() {
            break;
        }
        for &p in &new {
            unsafe { libc::kill(p, libc::SIGSTOP) };
        }
        pids.extend(new);
    }
    for &p in &pids {
        unsafe { libc::kill(p, libc::SIGKILL) };
    }
    child.wait().unwrap();
    wait_gone(&all);
    wait_exited(&pids);
    assert!(leftovers(&all).len() > 10, "{:?}", leftovers(&all));
    let rows = cleanup(&["--dry-run", "--min-idle", "60"]);
    assert_eq!(row(&rows, &all).unwrap()["state"], "dead", "{rows:?}");
    let o = crowdtrack(&[
        "run",
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("pipelines/replay.toml")
            .to_str()
            .unwrap(),
        "--sequence",
        sequence.to_str().unwrap(),
        "--out",
        dir.path().join("next").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        summary["dead_runs_removed"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p == all.as_str()),
        "{summary}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_clean(&all);

    // The live run was never disturbed.
    let status = live_child.wait().unwrap();
    assert!(status.success(), "the live run failed");
    assert_clean(&live);
}

/// Waits until every process of `pids` has finished exiting: gone or a zombie. Its command
/// line empties earlier, while the kernel still unmaps its memory and before it releases its
/// file locks (iceoryx2's node monitors), so until then its node still looks alive.
fn wait_exited(pids: &[i32]) {
    let start = Instant::now();
    let running = |p: &i32| {
        std::fs::read_to_string(format!("/proc/{p}/stat")).is_ok_and(|s| {
            s.rsplit_once(')')
                .is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z'))
        })
    };
    while pids.iter().any(running) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "processes never finished exiting"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Pids of the processes whose command line mentions `prefix`.
fn processes_of_pids(prefix: &str) -> Vec<i32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let pid = e.file_name().to_string_lossy().parse::<i32>().ok()?;
            let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
            String::from_utf8_lossy(&cmd).contains(prefix).then_some(pid)
        })
        .collect()
}

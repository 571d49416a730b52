//! Runs across hosts: two launchers, each with its own shared memory and its share of
//! `pipelines/multiview-two-hosts.toml`, joined by their bridges over Zenoh (TCP on the loopback
//! interface here; `scripts/two-hosts.sh` does the same between two network namespaces).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use serde_json::Value;

/// A TCP port free on the loopback interface now (the system picks it).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The shipped two-host pipeline with both hosts on the loopback interface, on free ports.
fn loopback_pipeline(dir: &Path) -> PathBuf {
    let text =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview-two-hosts.toml"))
            .unwrap()
            .replace("tcp/10.77.0.1:7447", &format!("tcp/127.0.0.1:{}", free_port()))
            .replace("tcp/10.77.0.2:7447", &format!("tcp/127.0.0.1:{}", free_port()));
    let path = dir.join("two-hosts.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn host_command(pipeline: &Path, sequence: &Path, out: &Path, prefix: &str, host: &str, session: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_crowdtrack"));
    c.arg("run")
        .arg(pipeline)
        .arg("--sequence")
        .arg(sequence)
        .arg("--out")
        .arg(out)
        .args(["--prefix", prefix, "--host", host, "--session", session, "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

#[test]
fn two_hosts_over_zenoh_track_exactly_as_one_host_does() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), 20);
    let sequence = dir.path().join("twin/sequence.toml");
    let pipeline = loopback_pipeline(dir.path());

    // The same file without --host: every stage on this host.
    let one = dir.path().join("one");
    let prefix = unique_prefix("onehost");
    let o = crowdtrack_run(&pipeline, &sequence, &one, &prefix);
    assert!(o.status.success(), "{}", run_failure(&o, &one));
    assert_clean(&prefix);

    let session = format!("t{}", std::process::id());
    let (cams_out, fusion_out) = (dir.path().join("cams"), dir.path().join("fusion"));
    let (cams_prefix, fusion_prefix) = (unique_prefix("cams"), unique_prefix("fusion"));
    let cams = host_command(&pipeline, &sequence, &cams_out, &cams_prefix, "cams", &session)
        .spawn()
        .unwrap();
    let fusion = host_command(&pipeline, &sequence, &fusion_out, &fusion_prefix, "fusion", &session)
        .output()
        .unwrap();
    let cams = cams.wait_with_output().unwrap();
    assert!(fusion.status.success(), "fusion: {}", run_failure(&fusion, &fusion_out));
    assert!(cams.status.success(), "cams: {}", run_failure(&cams, &cams_out));
    assert_clean(&cams_prefix);
    assert_clean(&fusion_prefix);

    // The fusion host has the fuser: its tracks are the one-host run's, to the byte.
    let tracks = |d: &Path| std::fs::read_to_string(d.join("tracks.csv")).unwrap();
    assert!(tracks(&one).lines().count() > 100, "{}", tracks(&one));
    assert_eq!(tracks(&fusion_out), tracks(&one));
    let summaries: Vec<Value> = [&cams, &fusion]
        .iter()
        .map(|o| serde_json::from_slice(&o.stdout).unwrap())
        .collect();
    for (s, other) in summaries.iter().zip(["fusion", "cams"]) {
        assert_eq!(s["status"], "completed", "{s}");
        // The run's summary carries its bridge's report: the other host's clock among it.
        assert!(s["bridge"]["clocks"][other]["uncertainty_ns"].is_u64(), "{s}");
        for stage in s["latency"]["stages"].as_array().unwrap() {
            assert_eq!(stage["dropped"], 0, "{stage}");
        }
    }
    // Each host ran its cameras' stages and a bridge; only the cams host's detectors saw View_001.
    let stages = |s: &Value| -> Vec<String> {
        s["latency"]["stages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["stage"].as_str().unwrap().to_string())
            .collect()
    };
    let (c, f) = (stages(&summaries[0]), stages(&summaries[1]));
    assert!(
        c.contains(&"detector-View_001".into()) && c.contains(&"bridge".into()),
        "{c:?}"
    );
    assert!(!c.iter().any(|s| s == "fuser" || s.ends_with("View_003")), "{c:?}");
    assert!(
        f.contains(&"fuser".into()) && f.contains(&"tracker-View_003".into()),
        "{f:?}"
    );
    assert!(!f.iter().any(|s| s.ends_with("View_001")), "{f:?}");

    // What crossed, and the clocks: both hosts share this machine's clock, so the true offset
    // is 0 and must lie within each estimate's uncertainty.
    for (out, host, other, sent, received) in [
        (
            &cams_out,
            "cams",
            "fusion",
            ["particles/0", "particles/1", "appearance/0", "appearance/1"].as_slice(),
            ["feedback/0", "feedback/1"].as_slice(),
        ),
        (
            &fusion_out,
            "fusion",
            "cams",
            ["feedback/0", "feedback/1"].as_slice(),
            ["particles/0", "particles/1", "appearance/0", "appearance/1"].as_slice(),
        ),
    ] {
        let report: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("bridge-{host}.json"))).unwrap()).unwrap();
        let clock = &report["clocks"][other];
        assert!(
            clock["offset_ns"].as_i64().unwrap().unsigned_abs() <= clock["uncertainty_ns"].as_u64().unwrap(),
            "{report}"
        );
        let names = |list: &str| -> Vec<String> {
            report[list]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t["stream"].as_str().unwrap().to_string())
                .collect()
        };
        assert_eq!(names("sent"), sent, "{report}");
        assert_eq!(names("received"), received, "{report}");
        for t in report["sent"]
            .as_array()
            .unwrap()
            .iter()
            .chain(report["received"].as_array().unwrap())
        {
            // 20 frames and the end marker, nothing lost.
            assert_eq!(t["messages"], 21, "{t}");
            assert_eq!(t["lost"], 0, "{t}");
            assert!(t["bytes"].as_u64().unwrap() > 21 * 64, "{t}");
        }
    }
}

fn wait_for(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < limit, "{what} did not happen within {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn kill(child: &mut Child) {
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn a_host_that_dies_is_named_by_the_other_which_stops_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    twin(&dir.path().join("twin"), 80);
    let sequence = dir.path().join("twin/sequence.toml");
    let pipeline = loopback_pipeline(dir.path());
    let session = format!("k{}", std::process::id());
    let (cams_out, fusion_out) = (dir.path().join("cams"), dir.path().join("fusion"));
    let (cams_prefix, fusion_prefix) = (unique_prefix("kcams"), unique_prefix("kfusion"));
    let mut fusion = host_command(&pipeline, &sequence, &fusion_out, &fusion_prefix, "fusion", &session)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let cams = host_command(&pipeline, &sequence, &cams_out, &cams_prefix, "cams", &session)
        .spawn()
        .unwrap();
    // Once the bridges have met and frames flow, the fusion host's launcher dies.
    wait_for("the bridges meeting", Duration::from_secs(120), || {
        std::fs::read_to_string(cams_out.join("logs/bridge.log")).is_ok_and(|l| l.contains("clock of host fusion"))
    });
    std::thread::sleep(Duration::from_secs(2));
    kill(&mut fusion);
    let killed_at = Instant::now();
    let cams = cams.wait_with_output().unwrap();
    let stopped_after = killed_at.elapsed();
    let err = String::from_utf8_lossy(&cams.stderr);
    assert!(!cams.status.success(), "the cams host ran on without the fusion host");
    assert!(
        err.contains("stage `bridge` failed") && err.contains("left the session"),
        "{err}"
    );
    // Well before the 60 s stall timeout: the bridge noticed, not a stall.
    assert!(stopped_after < Duration::from_secs(30), "{stopped_after:?}: {err}");
    let summary: Value = serde_json::from_slice(&cams.stdout).unwrap_or(Value::Null);
    let run: Value = serde_json::from_str(&std::fs::read_to_string(cams_out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["status"], "failed", "{run} {summary}");
    assert_eq!(run["failed_stages"], serde_json::json!(["bridge"]), "{run}");
    assert_clean(&cams_prefix);
    // The dead host's stages follow their launcher; its files go with `crowdtrack cleanup`.
    wait_for("the fusion host's stages exiting", Duration::from_secs(20), || {
        processes_of(&fusion_prefix).is_empty()
    });
    let o = crowdtrack(&["cleanup", "--min-idle", "0", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&fusion_prefix);
}

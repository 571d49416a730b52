//! crowdtrack stands on its own: its binaries, copied away from the build and run from an empty
//! folder with a fresh HOME and no crowdtrack variables, run the demo and detect with the
//! built-in model. Nothing they need may come from the source tree or from beside it.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::*;

/// The binaries `cargo test --workspace` built, copied into `dir/bin` (as an install would).
fn copied_binaries(dir: &Path) -> PathBuf {
    let built = PathBuf::from(env!("CARGO_BIN_EXE_crowdtrack"))
        .parent()
        .unwrap()
        .to_path_buf();
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for name in ["crowdtrack", "detector", "frame-tracker", "crowd-sim", "fuser"] {
        let from = built.join(name);
        assert!(
            from.is_file(),
            "{} not built (cargo test --workspace builds it)",
            from.display()
        );
        std::fs::copy(&from, bin.join(name)).unwrap();
    }
    bin
}

/// `program args` in `work` with HOME at `home` and every crowdtrack and cargo variable unset.
fn run_bare(program: &Path, args: &[&str], work: &Path, home: &Path) -> Output {
    let mut cmd = Command::new(program);
    cmd.args(args).current_dir(work).env("HOME", home);
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if key.starts_with("CROWDTRACK_") || key.starts_with("CARGO") || key.starts_with("XDG_") {
            cmd.env_remove(&key);
        }
    }
    cmd.output().unwrap()
}

/// A failed run's standard error, asserting it failed.
fn failure(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "exited 0: {e}");
    e
}

fn check(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what} failed: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn copied_binaries_run_the_demo_and_detect_from_an_empty_folder() {
    let dir = tempfile::tempdir().unwrap();
    let bin = copied_binaries(dir.path());
    let (work, home) = (dir.path().join("work"), dir.path().join("home"));
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&home).unwrap();
    let crowdtrack = |args: &[&str]| run_bare(&bin.join("crowdtrack"), args, &work, &home);

    // The demo: the built-in twin, the built-in pipeline, every stage found beside crowdtrack.
    let prefix = unique_prefix("standalone");
    let o = crowdtrack(&[
        "demo",
        "--frames",
        "12",
        "--no-pictures",
        "--json",
        "--prefix",
        &prefix,
        "--out",
        "demo",
    ]);
    check(&o, "crowdtrack demo");
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["frames"], 12, "{summary}");
    let (mota, recall) = (
        summary["ground"]["mota"].as_f64().unwrap(),
        summary["ground"]["recall"].as_f64().unwrap(),
    );
    // The whole method tracks the twin's people on the ground, not merely exits 0.
    assert!(mota > 0.3 && recall > 0.4, "MOTA {mota}, recall {recall}: {summary}");
    assert!(work.join("demo/run/tracks.csv").is_file());
    assert_clean(&prefix);

    // The detector's built-in model on a frame made here: the first frame of View_001 of the
    // twin, rendered by the copied crowdtrack from its built-in motion and calibrations.
    let o = crowdtrack(&["synth", "--s2l2-twin", "--frames", "1", "--json", "--out", "frame"]);
    check(&o, "crowdtrack synth --s2l2-twin");
    let o = run_bare(
        &bin.join("detector"),
        &["detect", "--frames", "frame/View_001/img", "--upscale", "2", "--json"],
        &work,
        &home,
    );
    check(&o, "detector detect");
    let text = String::from_utf8_lossy(&o.stdout);
    let line: serde_json::Value = serde_json::from_str(text.lines().next().expect("one frame's detections")).unwrap();
    let boxes = line["boxes"].as_array().unwrap();
    let truth = crowdtrack_shared::annotations::read_mot_csv(work.join("frame/View_001/gt.txt")).unwrap();
    // Boxes with scores, at least one of them on a person the twin drew in full view.
    let found = boxes.iter().filter(|b| {
        let v: Vec<f64> = b.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let d = crowdtrack_shared::geometry::BBox::new(v[0], v[1], v[2], v[3]);
        truth.frame(1).iter().any(|t| t.bbox.is_some_and(|g| g.iou(&d) >= 0.4))
    });
    assert!(found.count() >= 1, "no detection on a person: {text}");

    // Files the binaries do not embed are named with the flag that pointed there and where to
    // get them.
    let o = crowdtrack(&[
        "eval",
        "--gt",
        "data/motmetrics/TUD-Campus/gt.txt",
        "--hyp",
        "demo/run/tracks.csv",
    ]);
    let e = failure(&o);
    assert!(
        e.contains("--gt") && e.contains("data/motmetrics/TUD-Campus/gt.txt") && e.contains("repository"),
        "{e}"
    );
    let manifest = home.join(".cache/crowdtrack/pets2009-s2l1/sequence.toml");
    let o = crowdtrack(&[
        "run",
        "pets2009-s2l1-single-view",
        "--sequence",
        manifest.to_str().unwrap(),
        "--out",
        "s2l1",
    ]);
    let e = failure(&o);
    assert!(
        e.contains("pets2009-s2l1/sequence.toml") && e.contains("scripts/get-pets2009-s2l1.sh"),
        "{e}"
    );
}

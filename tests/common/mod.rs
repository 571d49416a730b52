//! Helpers for end-to-end tests: generated multi-view sequences on the real PETS 2009
//! calibrations and S2.L2 motion, unique run prefixes, and leftover checks.

#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use crowdtrack_shared::annotations::read_mot_csv;
use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use nalgebra::Point3;

pub use crowdtrack_shared::data_paths::data_file;

pub fn crowdtrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crowdtrack"))
        .args(args)
        .output()
        .expect("crowdtrack runs")
}

/// `crowdtrack run PIPELINE --sequence SEQUENCE --out OUT --prefix PREFIX --json`.
pub fn crowdtrack_run(pipeline: &Path, sequence: &Path, out: &Path, prefix: &str) -> Output {
    crowdtrack_run_with(pipeline, sequence, out, prefix, &[])
}

/// [`crowdtrack_run`] with `extra` arguments after the others.
pub fn crowdtrack_run_with(pipeline: &Path, sequence: &Path, out: &Path, prefix: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        pipeline.to_str().unwrap(),
        "--sequence",
        sequence.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        prefix,
        "--json",
    ];
    args.extend_from_slice(extra);
    crowdtrack(&args)
}

/// A failed run explained: its standard error, then every stage's log under `out/logs`.
pub fn run_failure(o: &Output, out: &Path) -> String {
    let logs = std::fs::read_dir(out.join("logs"))
        .map(|d| {
            d.flatten()
                .map(|e| {
                    format!(
                        "{:?}: {}",
                        e.path(),
                        std::fs::read_to_string(e.path()).unwrap_or_default()
                    )
                })
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default();
    format!("{}\n{logs}", String::from_utf8_lossy(&o.stderr))
}

/// A prefix no other test or run uses.
pub fn unique_prefix(test: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "cttest_{}_{}_{}",
        test,
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// Files of the run `prefix` left in /dev/shm or under /tmp/iceoryx2.
pub fn leftovers(prefix: &str) -> Vec<PathBuf> {
    let start = format!("{prefix}_");
    let mut found = Vec::new();
    let mut dirs = vec![PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            if e.file_type().is_ok_and(|t| t.is_dir()) && dir != Path::new("/dev/shm") {
                dirs.push(e.path());
            } else if e.file_name().to_string_lossy().starts_with(&start) {
                found.push(e.path());
            }
        }
    }
    found
}

/// Processes whose command line mentions `prefix` (stages of that run still alive).
pub fn processes_of(prefix: &str) -> Vec<String> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(prefix) && !cmd.contains("cargo") {
                found.push(cmd);
            }
        }
    }
    found
}

/// Nothing of the run `prefix` is left: no shared-memory files, no stage processes.
pub fn assert_clean(prefix: &str) {
    assert_eq!(
        leftovers(prefix),
        Vec::<std::path::PathBuf>::new(),
        "shared memory left behind"
    );
    assert_eq!(
        processes_of(prefix),
        Vec::<String>::new(),
        "stage processes left running"
    );
}

/// The person boxes (MOT rows) and ground truth of a generated sequence.
pub struct Generated {
    pub manifest: PathBuf,
    /// (frame, id, x, y) of every person visible in at least one view, sorted.
    pub truth: Vec<(u32, i64, f64, f64)>,
}

pub const VIEWS: [&str; 3] = ["View_001", "View_002", "View_003"];

/// Writes a sequence of `frames` frames for PETS views 1-3: 768x576 PNG frames, the real
/// calibrations, and per-view MOT annotations made by projecting S2.L2's ground truth
/// (people 1.75 m tall) through each view's camera.
pub fn generate_sequence(dir: &Path, frames: u32) -> Generated {
    let gt = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    let mut manifest = format!("name = \"test\"\nfps = 7.0\nfirst_frame = 1\nlast_frame = {frames}\n");
    let mut visible = std::collections::BTreeMap::new();
    for view in VIEWS {
        let calibration = data_file(&format!("pets2009/calibration/{view}.xml")).unwrap();
        let cam = TsaiCamera::from_xml_file(&calibration).unwrap();
        let img_dir = dir.join(view).join("img");
        std::fs::create_dir_all(&img_dir).unwrap();
        let mut csv = String::new();
        for f in 1..=frames {
            let img = image::RgbImage::from_fn(768, 576, |x, y| {
                image::Rgb([(x / 3) as u8, (y / 3) as u8, (f * 10) as u8])
            });
            img.save(img_dir.join(format!("{f:06}.png"))).unwrap();
            for r in gt.frame(f) {
                let g = r.ground.unwrap();
                let foot = cam.world_to_pixel(&Point3::new(g.x * 1e3, g.y * 1e3, 0.0));
                let head = cam.world_to_pixel(&Point3::new(g.x * 1e3, g.y * 1e3, 1750.0));
                let (Some(foot), Some(head)) = (foot, head) else {
                    continue;
                };
                if !cam.in_image(&foot) {
                    continue;
                }
                let h = foot.y - head.y;
                let (x, y, w) = (foot.x - 0.2 * h, head.y, 0.4 * h);
                writeln!(csv, "{f},{},{x},{y},{w},{h},1,-1,-1,-1", r.id).unwrap();
                visible.insert((f, r.id), (g.x, g.y));
            }
        }
        std::fs::write(dir.join(view).join("gt.txt"), csv).unwrap();
        write!(
            manifest,
            "\n[[views]]\nname = \"{view}\"\nframes = \"{view}/img\"\npattern = \"{{frame:06}}.png\"\ncalibration = \"{}\"\nannotations = \"{view}/gt.txt\"\n",
            calibration.display()
        )
        .unwrap();
    }
    let path = dir.join("sequence.toml");
    std::fs::write(&path, manifest).unwrap();
    Generated {
        manifest: path,
        truth: visible.into_iter().map(|((f, id), (x, y))| (f, id, x, y)).collect(),
    }
}

/// The reference pipeline over `sequence`, with `edit` applied to its text.
pub fn write_pipeline(dir: &Path, sequence: &Path, extra: &str) -> PathBuf {
    let text = format!(
        r#"sequence = "{}"
max_in_flight = 2
ready_timeout_s = 20
stall_timeout_s = 20
{extra}
[[stage]]
name = "detector"
per_view = true
command = "{{bin}} stage replay-detector {{common}}"

[[stage]]
name = "tracker"
per_view = true
command = "{{bin}} stage box-particles {{common}} --particles 16"

[[stage]]
name = "crowd-sim"
command = "{{bin}} stage constant-velocity {{common}} --samples 2"

[[stage]]
name = "fuser"
command = "{{bin}} stage feet-average {{common}}"
"#,
        sequence.display()
    );
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Reads `frame,id,x,y` rows.
pub fn read_tracks(path: &Path) -> Vec<(u32, i64, f64, f64)> {
    let table = crowdtrack_shared::annotations::read_ground_csv(path).unwrap();
    let mut rows: Vec<_> = table
        .rows()
        .iter()
        .map(|r| (r.frame, r.id, r.ground.unwrap().x, r.ground.unwrap().y))
        .collect();
    rows.sort_by_key(|r| (r.0, r.1));
    rows
}

pub fn ground(x: f64, y: f64) -> GroundPoint {
    GroundPoint::new(x, y)
}

/// Rewrites a pipeline file with each `(from, to)` replaced; every `from` must occur.
pub fn edit_pipeline(path: &Path, edits: &[(&str, &str)]) {
    let mut text = std::fs::read_to_string(path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{} has no `{from}`", path.display());
        text = text.replace(from, to);
    }
    std::fs::write(path, text).unwrap();
}

/// A run's `DIR/latency.json`.
pub fn read_latency(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("latency.json")).unwrap()).unwrap()
}

/// The entry of `latency[list]` (`stages` or `edges`) whose `key` is `value`.
pub fn latency_entry(latency: &serde_json::Value, list: &str, key: &str, value: &str) -> serde_json::Value {
    latency[list]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e[key] == value)
        .unwrap_or_else(|| panic!("no {list} entry with {key} = {value}: {latency}"))
        .clone()
}

/// A manifest in `dir` for the first `frames` frames of the cached real S2.L1 sequence
/// (`scripts/get-pets2009-s2l1.sh` prepares it).
pub fn s2l1_excerpt(dir: &Path, frames: u32) -> PathBuf {
    let cached = crowdtrack_shared::data_paths::pets2009_s2l1_manifest();
    assert!(
        cached.exists(),
        "{} is missing: run scripts/get-pets2009-s2l1.sh",
        cached.display()
    );
    let text = std::fs::read_to_string(&cached)
        .unwrap()
        .replace("last_frame = 795", &format!("last_frame = {frames}"));
    let manifest = dir.join("sequence.toml");
    std::fs::write(&manifest, text).unwrap();
    manifest
}

/// The PETS 2009 calibrations of views 1-3, comma-separated (`synth --calibrations`).
pub fn calibrations() -> String {
    (1..=3)
        .map(|v| {
            data_file(&format!("pets2009/calibration/View_00{v}.xml"))
                .unwrap()
                .display()
                .to_string()
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// Renders the first `frames` frames of the S2.L2 twin (views 1-3, seed 3) into `out`; returns
/// `synth`'s JSON report.
pub fn twin(out: &Path, frames: u32) -> serde_json::Value {
    twin_with(out, frames, &calibrations())
}

/// [`twin`] seen by the cameras of `calibrations` (comma-separated calibration files).
pub fn twin_with(out: &Path, frames: u32, calibrations: &str) -> serde_json::Value {
    twin_every(out, frames, 1, calibrations)
}

/// [`twin_with`] from every `step`-th of the motion's first `frames` frames, at 7 / `step`
/// frames per second.
pub fn twin_every(out: &Path, frames: u32, step: u32, calibrations: &str) -> serde_json::Value {
    let gt = data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap();
    crowdtrack_json(&[
        "synth",
        "--frame-step",
        &step.to_string(),
        "--from-gt",
        gt.to_str().unwrap(),
        "--calibrations",
        calibrations,
        "--frames",
        &frames.to_string(),
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ])
}

/// Runs a `crowdtrack` subcommand that must succeed; its JSON output.
pub fn crowdtrack_json(args: &[&str]) -> serde_json::Value {
    let o = crowdtrack(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `crowdtrack eval` of ground-plane `tracks` against `truth`, matched within 1 m; its JSON.
pub fn scores_against(truth: &Path, tracks: &Path) -> serde_json::Value {
    crowdtrack_json(&[
        "eval",
        "--gt",
        truth.to_str().unwrap(),
        "--hyp",
        tracks.to_str().unwrap(),
        "--dist",
        "1",
        "--json",
    ])
}

//! Python stages (python/crowdtrack_stages over iceoryx2's Python bindings) in real pipelines:
//! their record layouts equal the Rust ones, the OpenCV detector stage gives what OpenCV gives
//! in a plain Python loop and runs the whole multi-view method, and a stage that raises is
//! reported like a failed Rust stage. Needs the environment of `scripts/python-stages-env.sh`
//! (the README's test command creates it).

mod common;

use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use crowdtrack_shared::data_paths::cache_dir;
use crowdtrack_shared::messages::*;
use serde_json::Value;

const FRAMES: u32 = 8;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The stages' Python, with python/ on its path.
fn python() -> Command {
    let python = cache_dir().join("venv-stages/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run scripts/python-stages-env.sh",
        python.display()
    );
    let mut c = Command::new(python);
    c.env("PYTHONPATH", repo().join("python"));
    c
}

macro_rules! layout {
    ($out:ident, $t:ty, $name:literal, [$($f:ident),*]) => {
        $out.insert(
            $name.to_string(),
            serde_json::json!({
                "size": size_of::<$t>(),
                "align": align_of::<$t>(),
                "fields": { $(stringify!($f): offset_of!($t, $f)),* },
            }),
        );
    };
}

#[test]
fn python_records_have_the_rust_layouts() {
    let mut rust = BTreeMap::new();
    layout!(
        rust,
        Stamps,
        "crowdtrack::Stamps",
        [source_ns, received_ns, work_start_ns, work_end_ns, sent_ns]
    );
    layout!(
        rust,
        StreamHeader,
        "crowdtrack::StreamHeader",
        [run, frame, view, flags, count, sequence, stamps]
    );
    layout!(
        rust,
        FrameHeader,
        "crowdtrack::FrameHeader",
        [stream, width, height, pixel_format, stride]
    );
    layout!(
        rust,
        ConfidenceMapHeader,
        "crowdtrack::ConfidenceMapHeader",
        [stream, width, height, cell_px, _reserved]
    );
    layout!(
        rust,
        ParticlesHeader,
        "crowdtrack::ParticlesHeader",
        [stream, trackers, particles_per_tracker]
    );
    layout!(
        rust,
        SamplesHeader,
        "crowdtrack::SamplesHeader",
        [stream, pedestrians, samples_per_pedestrian]
    );
    layout!(rust, Detection, "crowdtrack::Detection", [x, y, w, h, score, id]);
    layout!(
        rust,
        Particle,
        "crowdtrack::Particle",
        [track_id, box_w, box_h, x, y, u, v, weight, missed]
    );
    layout!(
        rust,
        Appearance,
        "crowdtrack::Appearance",
        [track_id, _reserved, signature]
    );
    layout!(
        rust,
        GroundSample,
        "crowdtrack::GroundSample",
        [pedestrian_id, _reserved, x, y]
    );
    layout!(rust, Track, "crowdtrack::Track", [id, _reserved, x, y, vx, vy]);
    layout!(
        rust,
        Feedback,
        "crowdtrack::Feedback",
        [track_id, _reserved, u, v, x, y]
    );
    layout!(
        rust,
        TimingRecord,
        "crowdtrack::TimingRecord",
        [run, stage, kind, stream, frame, view, t0_ns, t1_ns, value, dropped]
    );
    let o = python()
        .args([
            "-c",
            "import json; from crowdtrack_stages.messages import layouts; print(json.dumps(layouts()))",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let py: BTreeMap<String, Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        py.keys().collect::<Vec<_>>(),
        rust.keys().collect::<Vec<_>>(),
        "the same record types"
    );
    for (name, layout) in &rust {
        assert_eq!(
            &py[name], layout,
            "{name}: Python layout (left) differs from Rust (right)"
        );
    }
}

#[test]
fn python_inboxes_check_headers_by_the_rust_rule() {
    use crowdtrack_shared::transport::Header;
    // (header kind, four fields) -> records the header says its payload holds.
    let cases: [(&str, [u32; 4]); 9] = [
        ("FrameHeader", [768, 576, PixelFormat::Rgb8 as u32, 2304]),
        ("FrameHeader", [640, 480, PixelFormat::Grey8 as u32, 640]),
        ("FrameHeader", [768, 576, NO_PIXELS, 2304]),
        ("FrameHeader", [10, 10, 99, 30]),
        ("ConfidenceMapHeader", [96, 72, 0, 0]),
        ("ParticlesHeader", [7, 100, 0, 0]),
        ("ParticlesHeader", [0, 100, 0, 0]),
        ("SamplesHeader", [12, 200, 0, 0]),
        ("SamplesHeader", [u32::MAX, u32::MAX, 0, 0]),
    ];
    let rust: Vec<Option<u64>> = cases
        .iter()
        .map(|(kind, [a, b, c, d])| match *kind {
            "FrameHeader" => FrameHeader {
                width: *a,
                height: *b,
                pixel_format: *c,
                stride: *d,
                ..Default::default()
            }
            .expected_records(),
            "ConfidenceMapHeader" => ConfidenceMapHeader {
                width: *a,
                height: *b,
                ..Default::default()
            }
            .expected_records(),
            "ParticlesHeader" => ParticlesHeader {
                trackers: *a,
                particles_per_tracker: *b,
                ..Default::default()
            }
            .expected_records(),
            _ => SamplesHeader {
                pedestrians: *a,
                samples_per_pedestrian: *b,
                ..Default::default()
            }
            .expected_records(),
        })
        .collect();
    let script = format!(
        "import json\nimport crowdtrack_stages.messages as m\nout = []\nfor kind, (a, b, c, d) in {}:\n    \
         h = getattr(m, kind)()\n    names = [f[0] for f in h._fields_[1:5]]\n    \
         for n, v in zip(names, (a, b, c, d)):\n        \
         if not n.startswith('_') and n != 'cell_px': setattr(h, n, v)\n    \
         out.append(m.expected_records(h))\nprint(json.dumps(out))",
        serde_json::to_string(&cases).unwrap()
    );
    let o = python().args(["-c", &script]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let py: Vec<Option<u64>> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(py, rust);
}

/// A short twin with PNG frames, so the launcher and OpenCV decode the same pixels (two JPEG
/// decoders differ by a grey level here and there).
fn png_twin(dir: &Path) -> PathBuf {
    let out = dir.join("twin");
    twin(&out, FRAMES);
    for view in VIEWS {
        let img = out.join(view).join("img");
        for f in 1..=FRAMES {
            let jpg = img.join(format!("{f:06}.jpg"));
            image::open(&jpg)
                .unwrap()
                .save(img.join(format!("{f:06}.png")))
                .unwrap();
            std::fs::remove_file(jpg).unwrap();
        }
    }
    let manifest = out.join("sequence.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(text.contains("{frame:06}.jpg"), "{text}");
    std::fs::write(&manifest, text.replace("{frame:06}.jpg", "{frame:06}.png")).unwrap();
    out
}

/// `frame -> [x, y, w, h, score]` sorted, from the launcher's MOTChallenge detections file.
fn detections_file(path: &Path) -> BTreeMap<u32, Vec<[f64; 5]>> {
    let mut out: BTreeMap<u32, Vec<[f64; 5]>> = BTreeMap::new();
    for line in std::fs::read_to_string(path).unwrap().lines() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        out.entry(f[0] as u32).or_default().push([f[2], f[3], f[4], f[5], f[6]]);
    }
    out.values_mut()
        .for_each(|v| v.sort_by(|a, b| a.partial_cmp(b).unwrap()));
    out
}

/// What OpenCV gives in a plain Python loop over the same frames (scripts/opencv/hog_detect.py).
fn plain_opencv(frames: &Path, out: &Path) -> BTreeMap<u32, Vec<[f64; 5]>> {
    let o = python()
        .arg(repo().join("scripts/opencv/hog_detect.py"))
        .args([
            "--frames",
            frames.to_str().unwrap(),
            "--upscale",
            "2",
            // One thread, as the stage runs by default: with more, OpenCV's detectMultiScale
            // now and then finds a different set of windows (docs/python-stages.md).
            "--threads",
            "1",
            "--rgb",
        ])
        .arg("--model")
        .arg(data_file("opencv/hog_default_people.yml").unwrap())
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut found = BTreeMap::new();
    for line in std::fs::read_to_string(out).unwrap().lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        let mut boxes: Vec<[f64; 5]> = v["boxes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| std::array::from_fn(|i| b[i].as_f64().unwrap()))
            .collect();
        boxes.sort_by(|a, b| a.partial_cmp(b).unwrap());
        found.insert(v["frame"].as_u64().unwrap() as u32, boxes);
    }
    found
}

/// Every frame of `expected` has the same boxes and scores in `got` (boxes are whole or half
/// pixels either way; scores travel as f32).
fn assert_same_boxes(view: &str, got: &BTreeMap<u32, Vec<[f64; 5]>>, expected: &BTreeMap<u32, Vec<[f64; 5]>>) {
    assert_eq!(expected.len(), FRAMES as usize);
    for (frame, e) in expected {
        let g = got.get(frame).cloned().unwrap_or_default();
        assert_eq!(g.len(), e.len(), "{view} frame {frame}: {g:?} vs {e:?}");
        for (a, b) in g.iter().zip(e) {
            assert!(
                a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-5 * y.abs().max(1.0)),
                "{view} frame {frame}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn the_opencv_stage_detects_as_opencv_does_and_runs_the_whole_method() {
    let dir = tempfile::tempdir().unwrap();
    let twin = png_twin(dir.path());
    let out = dir.path().join("run");
    let prefix = unique_prefix("pyocv");
    let pipeline = repo().join("pipelines/multiview-opencv-detector.toml");
    let o = crowdtrack_run(&pipeline, &twin.join("sequence.toml"), &out, &prefix);
    assert!(o.status.success(), "{}", run_failure(&o, &out));
    assert_clean(&prefix);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    assert!(summary["track_rows"].as_u64().unwrap() > 0, "{summary}");
    // The Python stages' work is in the same latency table as the Rust stages'.
    let latency = read_latency(&out);
    for view in VIEWS {
        let stage = latency_entry(&latency, "stages", "stage", &format!("detector-{view}"));
        assert_eq!(stage["frames"], FRAMES, "{stage}");
        assert_eq!(stage["dropped"], 0, "{stage}");
        assert!(stage["work"]["p50_us"].as_f64().unwrap() > 0.0, "{stage}");
    }
    let mut boxes = 0;
    for view in VIEWS {
        let plain = plain_opencv(&twin.join(view).join("img"), &dir.path().join(format!("{view}.jsonl")));
        let staged = detections_file(&out.join("views").join(view).join("detections.txt"));
        assert_same_boxes(view, &staged, &plain);
        boxes += plain.values().map(Vec::len).sum::<usize>();
    }
    assert!(
        boxes > 10 * FRAMES as usize,
        "OpenCV found people on the twin: {boxes} boxes"
    );
}

#[test]
fn a_python_stage_that_raises_is_reported_like_a_failed_rust_stage() {
    let dir = tempfile::tempdir().unwrap();
    let twin = png_twin(dir.path());
    let text = std::fs::read_to_string(repo().join("pipelines/multiview-opencv-detector.toml"))
        .unwrap()
        .replace("{pipeline_dir}", repo().join("pipelines").to_str().unwrap());
    let pipeline = dir.path().join("raising.toml");
    std::fs::write(&pipeline, text).unwrap();
    edit_pipeline(
        &pipeline,
        &[(
            "opencv_detector {common} --upscale 2\"",
            "opencv_detector {common} --raise-after 2\"",
        )],
    );
    let out = dir.path().join("run");
    let prefix = unique_prefix("pyraise");
    let o = crowdtrack_run(&pipeline, &twin.join("sequence.toml"), &out, &prefix);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("stage `detector-View_00") && err.contains("failed (exit code 1)"),
        "{err}"
    );
    assert!(
        err.contains("RuntimeError: --raise-after 2"),
        "the log's last lines name the error: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_clean(&prefix);
}

#[test]
fn the_python_stage_help_shows_examples_and_bad_options_are_named() {
    let stage = |args: &[&str]| {
        Command::new(repo().join("scripts/python-stage.sh"))
            .arg("opencv_detector")
            .args(args)
            .output()
            .unwrap()
    };
    let help = stage(&["--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(help.status.success() && text.contains("examples:"), "{text}");
    let bad = stage(&["--prefix", "p", "--upscale", "0"]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(err.contains("--upscale must be 1-8"), "{err}");
}

#[test]
fn the_hog_detector_shadowed_by_the_opencv_stage_is_scored_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let twin = png_twin(dir.path());
    let sequence = twin.join("sequence.toml");
    let pipeline = repo().join("pipelines/multiview.toml");
    let alone = dir.path().join("alone");
    let o = crowdtrack_run(&pipeline, &sequence, &alone, &unique_prefix("pyalone"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("shadowed");
    let prefix = unique_prefix("pyshadow");
    let o = crowdtrack_run_with(
        &pipeline,
        &sequence,
        &out,
        &prefix,
        &[
            "--shadow",
            "detector={pipeline_dir}/../scripts/python-stage.sh opencv_detector {common} --upscale 2",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&prefix);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    let report = &summary["shadow"];
    assert_eq!(report["role"], "detector", "{summary}");
    assert_eq!(report["shadow"]["stage"], "shadow-detector", "{report}");
    for side in ["main", "shadow"] {
        for score in ["precision", "recall"] {
            let v = report[side][score].as_f64().unwrap_or(f64::NAN);
            assert!(v > 0.2 && v <= 1.0, "{side} {score}: {report}");
        }
        assert!(report[side]["work_p50_us"].as_f64().unwrap() > 0.0, "{report}");
        assert_eq!(report[side]["dropped"], 0, "{report}");
    }
    assert_ne!(
        report["main"]["recall"], report["shadow"]["recall"],
        "two detectors, two scores: {report}"
    );
    // Both stages' instances are in the latency table.
    let latency = read_latency(&out);
    for view in VIEWS {
        latency_entry(&latency, "stages", "stage", &format!("detector-{view}"));
        latency_entry(&latency, "stages", "stage", &format!("shadow-detector-{view}"));
    }
    // The shadow had the pipeline's frames (its boxes are OpenCV's on them) and fed nothing:
    // the pipeline's own detections and tracks are those of the run without it.
    let read = |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert_eq!(read(out.join("tracks.csv")), read(alone.join("tracks.csv")));
    for view in VIEWS {
        let detections = |run: &Path| read(run.join("views").join(view).join("detections.txt"));
        assert_eq!(detections(&out), detections(&alone), "{view}");
        let plain = plain_opencv(&twin.join(view).join("img"), &dir.path().join(format!("{view}.jsonl")));
        let shadowed = detections_file(&out.join("shadow/views").join(view).join("detections.txt"));
        assert_same_boxes(view, &shadowed, &plain);
    }
}

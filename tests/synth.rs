//! `crowdtrack synth` end to end: the S2.L2 twin through the real calibrations, a simulated
//! crowd through generated cameras, clear errors, and a launcher run on a synthetic sequence.

mod common;

use std::path::Path;

use common::*;
use crowdtrack_shared::annotations::{read_ground_csv, read_mot_csv};
use crowdtrack_shared::geometry::{ImagePoint, TsaiCamera};
use crowdtrack_shared::sequence::{SequenceManifest, frame_dimensions};

#[test]
fn the_s2l2_twin_has_frames_and_ground_truth_that_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("twin");
    let report = twin(&out, 8);
    assert_eq!(report["frames"], 8);
    let m = SequenceManifest::load(out.join("sequence.toml")).unwrap();
    assert_eq!(
        m.views.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(),
        ["View_001", "View_002", "View_003"]
    );
    assert_eq!(m.last_frame, 8);
    let ground = read_ground_csv(m.ground_truth.as_ref().unwrap()).unwrap();
    // The twin stands where S2.L2's people stand (positions smoothed over 5 frames).
    let real = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    for r in ground.rows() {
        let g = r.ground.unwrap();
        let same = real.frame(r.frame).iter().find(|q| q.id == r.id).unwrap();
        assert!(g.distance(&same.ground.unwrap()) < 0.5, "{r:?}");
    }
    for (k, v) in m.views.iter().enumerate() {
        assert_eq!(frame_dimensions(&v.frame_path(8).unwrap()).unwrap(), (768, 576));
        let cam = TsaiCamera::from_xml_file(&v.calibration).unwrap();
        let boxes = read_mot_csv(v.annotations.as_ref().unwrap()).unwrap();
        assert_eq!(boxes.len() as u64, report["views"][k]["boxes"].as_u64().unwrap());
        let (mut checked, mut sum) = (0, 0.0);
        for b in boxes.rows().iter().filter(|b| b.visibility.unwrap() > 0.9) {
            // A fully visible box's bottom centre is its person's feet on the ground.
            let bb = b.bbox.unwrap();
            if bb.y + bb.h >= 575.0 {
                continue;
            }
            let feet = cam
                .pixel_to_ground(&ImagePoint::new(bb.x + bb.w / 2.0, bb.y + bb.h))
                .unwrap();
            let truth = ground
                .frame(b.frame)
                .iter()
                .find(|g| g.id == b.id)
                .unwrap()
                .ground
                .unwrap();
            // Walking feet spread about 0.3 m either side of the body, and a pixel is up to
            // 0.2 m on the far side of View_003.
            let d = feet.distance(&truth);
            assert!(d < 0.7, "{}: {b:?} feet {feet:?} truth {truth:?}", v.name);
            checked += 1;
            sum += d;
        }
        assert!(checked > 50, "{}: {checked}", v.name);
        assert!(
            sum / (checked as f64) < 0.25,
            "{}: mean {}",
            v.name,
            sum / checked as f64
        );
    }
}

#[test]
fn a_simulated_crowd_is_seen_by_a_ring_of_generated_cameras() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("crowd");
    let o = crowdtrack(&[
        "synth",
        "--crowd",
        "10",
        "--cameras",
        "4",
        "--area",
        "12",
        "--frames",
        "5",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = SequenceManifest::load(out.join("sequence.toml")).unwrap();
    assert_eq!(m.views.len(), 4);
    for v in &m.views {
        TsaiCamera::from_xml_file(&v.calibration).unwrap();
        let boxes = read_mot_csv(v.annotations.as_ref().unwrap()).unwrap();
        // Everyone is inside the area, and every camera sees the whole area.
        assert_eq!(boxes.len(), 50, "{}", v.name);
    }
    assert_eq!(read_ground_csv(out.join("ground_truth.csv")).unwrap().len(), 50);
}

#[test]
fn a_twin_at_every_third_frame_keeps_the_walks_and_their_speed() {
    let dir = tempfile::tempdir().unwrap();
    let synth = |step: &str, frames: &str, out: &Path| {
        let o = crowdtrack(&[
            "synth",
            "--s2l2-twin",
            "--frame-step",
            step,
            "--frames",
            frames,
            "--seed",
            "3",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        SequenceManifest::load(out.join("sequence.toml")).unwrap()
    };
    let full = synth("1", "13", &dir.path().join("full"));
    let third = synth("3", "13", &dir.path().join("third"));
    // Frames 1, 4, 7, 10, 13 of the motion, renumbered 1-5, at a third of the rate.
    assert_eq!((third.last_frame, third.fps), (5, 7.0 / 3.0));
    let ground = |m: &SequenceManifest| read_ground_csv(m.ground_truth.as_ref().unwrap()).unwrap();
    let (g1, g3) = (ground(&full), ground(&third));
    assert!(!g3.rows().is_empty());
    for n in 1..=5u32 {
        let mut a: Vec<_> = g1.frame(3 * (n - 1) + 1).iter().map(|r| (r.id, r.ground)).collect();
        let mut b: Vec<_> = g3.frame(n).iter().map(|r| (r.id, r.ground)).collect();
        a.sort_by_key(|r| r.0);
        b.sort_by_key(|r| r.0);
        assert_eq!(a, b, "frame {n} of the subsampled twin");
    }
    let o = crowdtrack(&[
        "synth",
        "--s2l2-twin",
        "--frame-step",
        "0",
        "--out",
        dir.path().join("x").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--frame-step 0: must be 1 to 1000"));
}

#[test]
fn bad_arguments_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // A camera looking somewhere else.
    let text = std::fs::read_to_string(data_file("pets2009/calibration/View_001.xml").unwrap()).unwrap();
    let away = dir.path().join("away.xml");
    std::fs::write(&away, text.replace("tx=\"8.2873214225e+02\"", "tx=\"9.0e+07\"")).unwrap();
    let gt = data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap();
    let out = dir.path().join("o");
    let o = crowdtrack(&[
        "synth",
        "--from-gt",
        gt.to_str().unwrap(),
        "--calibrations",
        away.to_str().unwrap(),
        "--frames",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("View_001: the camera does not see the area"), "{err}");
    // A ground truth with nobody in it.
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "frame,id,x,y\n").unwrap();
    let o = crowdtrack(&[
        "synth",
        "--from-gt",
        empty.to_str().unwrap(),
        "--cameras",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("empty.csv: the ground truth has no people"), "{err}");
    // Neither motion nor cameras.
    let o = crowdtrack(&["synth", "--out", out.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--from-gt"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = crowdtrack(&["synth", "--crowd", "5", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--calibrations A.xml,B.xml,... or --cameras C"));
    let o = crowdtrack(&[
        "synth",
        "--from-gt",
        gt.to_str().unwrap(),
        "--cameras",
        "2",
        "--frames",
        "900",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--frames 900"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn the_launcher_runs_a_pipeline_on_a_synthetic_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("twin");
    twin(&out, 12);
    let pipeline = write_pipeline(dir.path(), &out.join("sequence.toml"), "");
    let prefix = unique_prefix("synth");
    let run_out = dir.path().join("run");
    let o = crowdtrack(&[
        "run",
        pipeline.to_str().unwrap(),
        "--out",
        run_out.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["frames"], 12);
    assert_eq!(summary["latency"]["frames_dropped"], 0);
    assert!(leftovers(&prefix).is_empty(), "shared memory left behind");
    // The replayed ground-truth boxes, fused over three views, land on the twin's ground truth.
    let o = crowdtrack(&[
        "eval",
        "--gt",
        out.join("ground_truth.csv").to_str().unwrap(),
        "--hyp",
        run_out.join("tracks.csv").to_str().unwrap(),
        "--dist",
        "1.0",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mota = e["mota"].as_f64().unwrap();
    assert!(mota > 0.7, "{e}");
}

/// `detector detect` then `detector evaluate --iou 0.5` on one view of a sequence: (precision, recall).
fn detectability(seq: &Path, view: &str, upscale: u32, every: u32) -> (f64, f64) {
    let detector = Path::new(env!("CARGO_BIN_EXE_crowdtrack")).with_file_name("detector");
    let dets = seq.join(format!("{view}.jsonl"));
    let o = std::process::Command::new(&detector)
        .args(["detect", "--frames"])
        .arg(seq.join(view).join("img"))
        .args(["--upscale", &upscale.to_string(), "--every", &every.to_string()])
        .args(["--nms", "0.8", "--nms-overlap", "min-area", "--json", "--out"])
        .arg(&dets)
        .output()
        .expect("the detector binary is built (cargo test --workspace)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = std::process::Command::new(&detector)
        .args(["evaluate", "--detections"])
        .arg(&dets)
        .arg("--annotations")
        .arg(seq.join(view).join("gt.txt"))
        .args(["--iou", "0.5", "--min-visibility", "0.5", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let q: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (q["precision"].as_f64().unwrap(), q["recall"].as_f64().unwrap())
}

#[test]
fn opencvs_people_model_finds_the_twins_people() {
    // The issue's bar: at least 80% of the people who are at least half visible are found, at a
    // precision of at least 80%, in each of the twin's three views (OpenCV's default model at
    // 2x, boxes matched in the image at IoU 0.5 after standardising their aspect ratio).
    // The whole twin, every 6th frame: its first 24 frames alone are harder than the average in
    // View_002 (recall 0.69 there: small people in a tight group).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("twin");
    twin(&out, 436);
    for (view, upscale) in [("View_001", 2), ("View_002", 2), ("View_003", 2)] {
        let (p, r) = detectability(&out, view, upscale, 6);
        eprintln!("{view} at {upscale}x: precision {p:.3}, recall {r:.3}");
        assert!(p >= 0.8 && r >= 0.8, "{view}: precision {p:.3}, recall {r:.3}");
    }
}

#[test]
fn pets_xml_boxes_are_placed_on_the_ground_through_a_calibration() {
    // S2.L2's XML boxes through View_001's calibration give the same crowd as gt.txt's metres.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("xml");
    let xml = data_file("pets2009/annotations/PETS2009-S2L2.xml").unwrap();
    let v1 = data_file("pets2009/calibration/View_001.xml").unwrap();
    let o = crowdtrack(&[
        "synth",
        "--from-gt",
        xml.to_str().unwrap(),
        "--calibrations",
        v1.to_str().unwrap(),
        "--frames",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ground = read_ground_csv(out.join("ground_truth.csv")).unwrap();
    let metres = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    let mut n = 0;
    for r in ground.rows() {
        if let Some(m) = metres.frame(r.frame).iter().find(|q| q.id == r.id) {
            assert!(r.ground.unwrap().distance(&m.ground.unwrap()) < 0.6, "{r:?} {m:?}");
            n += 1;
        }
    }
    assert!(n > 60, "{n}");
}

#[test]
fn a_rendered_person_is_found_with_the_plan_where_the_full_pyramid_finds_them() {
    // One fully visible person about 7 m from a generated camera, six frames: the detector with
    // the calibration-aware plan (about 6x fewer windows) finds them in every frame the full
    // pyramid does, at the same place on the ground.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("one");
    let o = crowdtrack(&[
        "synth",
        "--crowd",
        "1",
        "--cameras",
        "1",
        "--area",
        "6",
        "--camera-distance",
        "7",
        "--occluders",
        "0",
        "--frames",
        "6",
        "--seed",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = SequenceManifest::load(out.join("sequence.toml")).unwrap();
    let [x0, y0, x1, y1] = m.area.unwrap();
    let calibration = out.join("View_001/calibration.xml");
    let detector = Path::new(env!("CARGO_BIN_EXE_crowdtrack")).with_file_name("detector");
    let detect = |name: &str, extra: &[String]| -> Vec<Vec<[f64; 5]>> {
        let path = dir.path().join(format!("{name}.jsonl"));
        let o = std::process::Command::new(&detector)
            .args(["detect", "--frames"])
            .arg(out.join("View_001/img"))
            .args(["--upscale", "2", "--json", "--out"])
            .arg(&path)
            .args(extra)
            .output()
            .expect("the detector binary is built (cargo test --workspace)");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&path)
            .unwrap()
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                v["boxes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|b| {
                        let b: Vec<f64> = b.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                        [b[0], b[1], b[2], b[3], b[4]]
                    })
                    .collect()
            })
            .collect()
    };
    let full = detect("full", &[]);
    let planned = detect(
        "plan",
        &[
            "--calibration".into(),
            calibration.to_str().unwrap().into(),
            format!("--area={x0},{y0},{x1},{y1}"),
        ],
    );
    assert_eq!((full.len(), planned.len()), (6, 6));
    let cam = TsaiCamera::from_xml_file(&calibration).unwrap();
    let truth = read_ground_csv(out.join("ground_truth.csv")).unwrap();
    // A window's feet are 16 of its 128 pixels above its bottom.
    let nearest = |boxes: &[[f64; 5]], person: &crowdtrack_shared::geometry::GroundPoint| {
        boxes
            .iter()
            .filter_map(|b| cam.pixel_to_ground(&ImagePoint::new(b[0] + b[2] / 2.0, b[1] + b[3] * 0.875)))
            .map(|g| g.distance(person))
            .fold(f64::INFINITY, f64::min)
    };
    let mut found = 0;
    for (f, (full, planned)) in full.iter().zip(&planned).enumerate() {
        let person = truth.frame(f as u32 + 1)[0].ground.unwrap();
        let (d_full, d_plan) = (nearest(full, &person), nearest(planned, &person));
        if d_full < 1.0 {
            found += 1;
            assert!(
                d_plan < 1.0 && (d_plan - d_full).abs() < 0.3,
                "frame {}: full pyramid {d_full:.2} m from the person, plan {d_plan:.2} m",
                f + 1
            );
        }
    }
    assert!(found >= 5, "the full pyramid found the person in {found} of 6 frames");
}

#[test]
fn absurd_counts_and_sizes_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    for (flag, value, named) in [
        ("--width", "100000", "--width 100000: must be 16 to 8192"),
        ("--cameras", "1000000", "--cameras 1000000: must be 1 to 64"),
        ("--occluders", "100000000", "--occluders 100000000: must be 0 to 1000"),
        ("--crowd", "1000000000", "--crowd 1000000000: must be 1 to 1000"),
    ] {
        let mut args = vec![
            "synth",
            "--frames",
            "2",
            "--seed",
            "1",
            "--out",
            out.to_str().unwrap(),
            flag,
            value,
        ];
        if flag != "--crowd" {
            args.extend(["--crowd", "3"]);
        }
        if flag != "--cameras" {
            args.extend(["--cameras", "2"]);
        }
        let o = crowdtrack(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(named), "{flag}: {err}");
    }
}

#[test]
fn views_of_different_sizes_are_rendered_and_tracked_by_the_whole_method() {
    // Real camera networks mix sensors: view 2 as a 640x480 camera (its calibration's image
    // size changed; the principal point and focal length kept), views 1 and 3 at 768x576.
    let dir = tempfile::tempdir().unwrap();
    let small = dir.path().join("View_002_640x480.xml");
    let xml = std::fs::read_to_string(data_file("pets2009/calibration/View_002.xml").unwrap()).unwrap();
    assert!(xml.contains(r#"width="768" height="576""#));
    std::fs::write(
        &small,
        xml.replace(r#"width="768" height="576""#, r#"width="640" height="480""#),
    )
    .unwrap();
    let cams = [
        data_file("pets2009/calibration/View_001.xml").unwrap(),
        small,
        data_file("pets2009/calibration/View_003.xml").unwrap(),
    ]
    .map(|p| p.display().to_string())
    .join(",");
    let out = dir.path().join("mixed");
    twin_with(&out, 24, &cams);
    for (view, size) in [
        ("View_001", (768, 576)),
        ("View_002", (640, 480)),
        ("View_003", (768, 576)),
    ] {
        let img = image::open(out.join(view).join("img/000024.jpg")).unwrap();
        assert_eq!((img.width(), img.height()), size, "{view}");
    }
    let run = dir.path().join("run");
    let prefix = unique_prefix("mixedsizes");
    let pipeline = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/multiview.toml");
    let o = crowdtrack_run(&pipeline, &out.join("sequence.toml"), &run, &prefix);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_clean(&prefix);
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["latency"]["frames_dropped"], 0, "{summary}");
    assert!(summary["track_rows"].as_u64().unwrap() > 100, "{summary}");
    // The small view's detections are within its own image.
    let dets = std::fs::read_to_string(run.join("views/View_002/detections.txt")).unwrap();
    assert!(dets.lines().count() > 20);
    for l in dets.lines() {
        let v: Vec<f64> = l.split(',').take(6).map(|x| x.parse().unwrap()).collect();
        assert!(v[2] + v[4] / 2.0 < 640.0 && v[3] + v[5] / 2.0 < 480.0, "{l}");
    }
}

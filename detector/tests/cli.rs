//! The `detector` command line on real S2.L1 frames: `detect --json` lines, `evaluate` against
//! the annotations on the ground plane, and clear errors for bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::data_paths::{data_file, pets2009_s2l1_manifest};

fn detector(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detector"))
        .args(args)
        .output()
        .unwrap()
}

/// The cached real S2.L1 View_001 frames (scripts/get-pets2009-s2l1.sh).
fn s2l1_frames() -> PathBuf {
    let manifest = pets2009_s2l1_manifest();
    assert!(
        manifest.exists(),
        "{} is missing: run scripts/get-pets2009-s2l1.sh",
        manifest.display()
    );
    manifest.parent().unwrap().join("View_001/img")
}

/// A folder `dir/name` holding copies of these S2.L1 frames.
fn copy_frames(dir: &Path, name: &str, frames: impl IntoIterator<Item = u32>) -> PathBuf {
    let (img, out) = (s2l1_frames(), dir.join(name));
    std::fs::create_dir(&out).unwrap();
    for f in frames {
        let file = format!("{f:06}.jpg");
        std::fs::copy(img.join(&file), out.join(&file)).unwrap();
    }
    out
}

/// `detector evaluate` of `detections` against the S2.L1 annotations through View_001.
fn evaluate(detections: &Path, extra: &[&str]) -> std::process::Output {
    let (annotations, calibration) = (
        data_file("pets2009/annotations/PETS2009-S2L1.xml").unwrap(),
        data_file("pets2009/calibration/View_001.xml").unwrap(),
    );
    let mut args = vec![
        "evaluate",
        "--detections",
        detections.to_str().unwrap(),
        "--annotations",
        annotations.to_str().unwrap(),
        "--calibration",
        calibration.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    detector(&args)
}

#[test]
fn detect_writes_json_lines_and_evaluate_scores_them() {
    let dir = tempfile::tempdir().unwrap();
    let frames = copy_frames(dir.path(), "img", [1, 101, 201]);
    let out = dir.path().join("dets.jsonl");
    let o = detector(&[
        "detect",
        "--frames",
        frames.to_str().unwrap(),
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(
        lines.iter().map(|l| l["frame"].as_u64().unwrap()).collect::<Vec<_>>(),
        vec![1, 101, 201]
    );
    for l in &lines {
        for b in l["boxes"].as_array().unwrap() {
            let b: Vec<f64> = b.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            assert_eq!(b.len(), 5);
            assert!(b[2] >= 64.0 && b[3] >= 128.0 && b[4] >= 0.0, "{b:?}");
        }
    }

    // The annotations themselves as detections: every person found, at distance 0; moved 300
    // pixels to the side (metres away on the ground), none.
    let annotations = data_file("pets2009/annotations/PETS2009-S2L1.xml").unwrap();
    let (table, _) = read_tracks(&annotations).unwrap();
    let write = |shift: f64| {
        let path = dir.path().join(format!("truth{shift}.jsonl"));
        let text: String = [1u32, 101, 201]
            .iter()
            .map(|&f| {
                let boxes: Vec<[f64; 5]> = table
                    .frame(f)
                    .iter()
                    .filter_map(|r| r.bbox)
                    .map(|b| [b.x + shift, b.y, b.w, b.h, 1.0])
                    .collect();
                format!("{}\n", serde_json::json!({"frame": f, "boxes": boxes}))
            })
            .collect();
        std::fs::write(&path, text).unwrap();
        path
    };
    let eval = |path: &Path| -> serde_json::Value {
        let o = evaluate(path, &["--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let exact = eval(&write(0.0));
    assert!(exact["people"].as_u64().unwrap() >= 10, "{exact}");
    assert_eq!(exact["matched"], exact["people"]);
    assert_eq!(exact["precision"], 1.0);
    assert!(exact["mean_matched_distance"].as_f64().unwrap() < 1e-9);
    let far = eval(&write(300.0));
    assert_eq!(far["matched"], 0, "{far}");
    // Scored inside the S2.L1 tracking area only: people outside are not required, and
    // unmatched detections outside do not count.
    let in_area = |path: &Path| -> serde_json::Value {
        let o = evaluate(path, &["--json", "--area=-14.0696,-14.274,4.9813,1.7335"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let exact_in = in_area(&write(0.0));
    let (all, inside) = (exact["people"].as_u64().unwrap(), exact_in["people"].as_u64().unwrap());
    assert!(inside > 0 && inside < all, "{inside} of {all} people inside the area");
    assert_eq!(exact_in["matched"], exact_in["people"]);
    assert_eq!(exact_in["precision"], 1.0);
    let far_in = in_area(&write(300.0));
    assert!(
        far_in["detections"].as_u64().unwrap() < far["detections"].as_u64().unwrap(),
        "{far_in} {far}"
    );

    // Our own detections score something in between.
    let ours = eval(&out);
    assert!(ours["detections"].as_u64().unwrap() > 0);
}

#[test]
fn the_plan_scores_fewer_windows_and_bad_plan_options_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let frames = copy_frames(dir.path(), "img", [1]);
    let calibration = data_file("pets2009/calibration/View_001.xml").unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["detect", "--frames", frames.to_str().unwrap(), "--calibration"];
        args.push(calibration.to_str().unwrap());
        args.extend_from_slice(extra);
        detector(&args)
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the plan scores"), "{err}");
    for (bad, says) in [
        (vec!["--person-height", "2.0"], "--person-height"),
        (vec!["--person-height", "2.0,1.5"], "MIN <= MAX"),
        (vec!["--area", "1,2,3"], "--area"),
        (vec!["--area=5,0,-5,10"], "X0 < X1"),
        (vec!["--plan-slack", "0.5"], "--plan-slack"),
    ] {
        let o = run(&bad);
        assert!(!o.status.success(), "{bad:?} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{bad:?}: {err}");
    }
    let o = detector(&[
        "detect",
        "--frames",
        frames.to_str().unwrap(),
        "--calibration",
        "/nonexistent.xml",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.xml"));
}

#[test]
fn bad_input_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("000001.jpg");
    std::fs::write(&bad, b"not a jpeg").unwrap();
    let o = detector(&["detect", "--frames", dir.path().to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("000001.jpg") && err.contains("corrupt or unsupported image"),
        "{err}"
    );
    let lines = dir.path().join("d.jsonl");
    std::fs::write(
        &lines,
        "{\"frame\": 1, \"boxes\": []}\n{\"frame\": 2, \"boxes\": [[1, 2]]}\n",
    )
    .unwrap();
    let o = evaluate(&lines, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("d.jsonl:2"), "{err}");
    let o = detector(&[
        "detect",
        "--frames",
        dir.path().to_str().unwrap(),
        "--model",
        "/nonexistent.yml",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.yml"));
}

#[test]
fn train_writes_a_model_that_finds_people_in_unseen_frames() {
    let img = s2l1_frames();
    let dir = tempfile::tempdir().unwrap();
    let annotations = data_file("pets2009/annotations/PETS2009-S2L1.xml").unwrap();
    let model = dir.path().join("trained.yml");
    let o = detector(&[
        "train",
        "--frames",
        img.to_str().unwrap(),
        "--annotations",
        annotations.to_str().unwrap(),
        "--first",
        "1",
        "--last",
        "60",
        "--every",
        "3",
        "--mine-every",
        "6",
        "--rounds",
        "3",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trained = detector::model::HogModel::load(&model).unwrap();
    assert_eq!(trained.svm_detector.len(), trained.descriptor_len() + 1);
    // Same seed, same model (a quicker configuration, trained twice).
    let quick = |out: &std::path::Path| {
        let o = detector(&[
            "train",
            "--frames",
            img.to_str().unwrap(),
            "--annotations",
            annotations.to_str().unwrap(),
            "--last",
            "20",
            "--every",
            "4",
            "--mine-every",
            "10",
            "--rounds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(out).unwrap()
    };
    assert_eq!(quick(&dir.path().join("a.yml")), quick(&dir.path().join("b.yml")));
    // Unseen frames, 2x as trained. A model this small (20 frames, 3 mining rounds) already finds
    // most people with few false alarms; one round leaves precision near 0.2, a broken model
    // finds none or boxes everywhere (precision ~0.01).
    let test = copy_frames(dir.path(), "test", (401..=441).step_by(10));
    let dets = dir.path().join("dets.jsonl");
    let o = detector(&[
        "detect",
        "--frames",
        test.to_str().unwrap(),
        "--upscale",
        "2",
        "--model",
        model.to_str().unwrap(),
        "--json",
        "--out",
        dets.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = evaluate(&dets, &["--foot", "0.875", "--json"]);
    let q: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    eprintln!("{q}");
    assert!(
        q["recall"].as_f64().unwrap() >= 0.7 && q["precision"].as_f64().unwrap() >= 0.7,
        "{q}"
    );
}

#[test]
fn evaluate_in_the_image_standardises_boxes_and_excuses_hidden_people() {
    let dir = tempfile::tempdir().unwrap();
    // Three people in frame 1: tight boxes, the third one mostly hidden (visibility 0.2).
    let gt = dir.path().join("gt.txt");
    std::fs::write(
        &gt,
        "1,1,100,100,30,90,1,1,1.0\n1,2,300,100,36,96,1,1,0.8\n1,3,500,100,30,90,1,1,0.2\n",
    )
    .unwrap();
    // HOG windows around persons 1 and 3 (person = middle 75% of the window's height, width
    // unknown: standardised to 0.41 of the height), a false alarm, and a window shifted so far
    // that IoU < 0.5.
    let window = |x: f64, y: f64, h: f64, dx: f64| {
        let wh = h / 0.75;
        [x + dx - wh / 4.0 + 15.0, y - wh / 8.0, wh / 2.0, wh, 1.0]
    };
    let dets = dir.path().join("d.jsonl");
    let boxes = vec![
        window(100.0, 100.0, 90.0, 0.0),
        window(500.0, 100.0, 90.0, 0.0),
        [650.0, 50.0, 64.0, 128.0, 1.0],
        window(300.0, 100.0, 96.0, 40.0),
    ];
    std::fs::write(&dets, format!("{}\n", serde_json::json!({"frame": 1, "boxes": boxes}))).unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "evaluate",
            "--detections",
            dets.to_str().unwrap(),
            "--annotations",
            gt.to_str().unwrap(),
            "--iou",
            "0.5",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = detector(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let all = run(&[]);
    assert_eq!(
        (all["people"].as_u64(), all["matched"].as_u64()),
        (Some(3), Some(2)),
        "{all}"
    );
    assert_eq!(all["detections"], 4);
    assert!(all["mean_matched_distance"].as_f64().unwrap() < 0.05, "{all}");
    // Person 3 need not be found: its detection is neither a hit nor a false alarm.
    let visible = run(&["--min-visibility", "0.5"]);
    assert_eq!(
        (visible["people"].as_u64(), visible["matched"].as_u64()),
        (Some(2), Some(1)),
        "{visible}"
    );
    assert_eq!(visible["detections"], 3);
    assert_eq!(visible["precision"], 1.0 / 3.0);
    // Without --iou the ground plane needs a calibration.
    let o = detector(&[
        "evaluate",
        "--detections",
        dets.to_str().unwrap(),
        "--annotations",
        gt.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--calibration"));
}

#[test]
fn train_wants_one_annotation_file_per_frame_folder() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = detector(&[
        "train",
        "--frames",
        d,
        "--frames",
        d,
        "--annotations",
        "a.txt",
        "--out",
        "m.yml",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("give one --annotations per --frames (2 --frames, 1 --annotations)"),
        "{err}"
    );
}

#[test]
fn absurd_options_and_a_model_with_nan_are_refused_before_detecting() {
    let dir = tempfile::tempdir().unwrap();
    let frames = copy_frames(dir.path(), "f", [1]);
    let out = dir.path().join("d.jsonl");
    let o = detector(&[
        "detect",
        "--frames",
        frames.to_str().unwrap(),
        "--upscale",
        "1000",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--upscale 1000: must be 1 to 8"),
        "{err}"
    );
    for (flag, value, named) in [
        ("--scale", "NaN", "--scale NaN: the pyramid step must be in (1, 2]"),
        ("--every", "0", "--every 0: must be at least 1"),
        ("--nms", "7", "--nms 7: the overlap must be in [0, 1]"),
    ] {
        let o = detector(&[
            "detect",
            "--frames",
            frames.to_str().unwrap(),
            flag,
            value,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(named), "{flag}: {err}");
    }
    // A model with a weight that is not a number is refused, naming the file and the value.
    let text =
        std::fs::read_to_string(crowdtrack_shared::data_paths::data_file("opencv/hog_default_people.yml").unwrap())
            .unwrap()
            .replacen("SVMDetector: [ 0.0535938591,", "SVMDetector: [ NaN,", 1);
    let model = dir.path().join("nan.yml");
    std::fs::write(&model, text).unwrap();
    let o = detector(&[
        "detect",
        "--frames",
        frames.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("nan.yml") && err.contains("SVMDetector value 0 is NaN"),
        "{err}"
    );
}

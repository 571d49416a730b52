//! A manifest view that names a video file: frames decoded by ffmpeg straight into shared
//! memory, numbered as frame folders are; a damaged frame is reported, counted and published
//! without pixels. On the real S2.L1 video (Debian's vtest.avi, cached by
//! scripts/get-pets2009-s2l1.sh).

mod common;

use std::path::{Path, PathBuf};

use common::*;
use crowdtrack_shared::data_paths::cache_dir;
use serde_json::Value;

fn single_view() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/pets2009-s2l1-single-view.toml")
}

/// The cached S2.L1 manifest for frames `first..=last`, its view read from `video` instead.
fn video_manifest(dir: &Path, video: &Path, first: u32, last: u32) -> PathBuf {
    let frames = s2l1_excerpt(dir, last);
    let text: String = std::fs::read_to_string(&frames)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("pattern = "))
        .map(|l| {
            if l.starts_with("frames = ") {
                format!("video = {:?}\n", video.display().to_string())
            } else if l.starts_with("first_frame = ") {
                format!("first_frame = {first}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let path = dir.join("video.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn vtest() -> PathBuf {
    let p = cache_dir().join("vtest.avi");
    assert!(
        p.exists(),
        "{} is missing: run scripts/get-pets2009-s2l1.sh",
        p.display()
    );
    p
}

fn run(sequence: &Path, out: &Path, prefix: &str) -> (Value, String) {
    let o = crowdtrack_run(&single_view(), sequence, out, prefix);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert_clean(prefix);
    (serde_json::from_slice(&o.stdout).unwrap(), err)
}

/// Ground-plane scores (1 m) of `tracks` against S2.L1's annotations of frames 1..=`last`.
fn scores(dir: &Path, tracks: &Path, last: u32) -> Value {
    let truth = dir.join("truth.csv");
    let o = crowdtrack(&[
        "ground-truth",
        "--annotations",
        data_file("pets2009/annotations/PETS2009-S2L1.xml")
            .unwrap()
            .to_str()
            .unwrap(),
        "--calibration",
        data_file("pets2009/calibration/View_001.xml")
            .unwrap()
            .to_str()
            .unwrap(),
        "--out",
        truth.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&truth).unwrap();
    let kept: String = text
        .lines()
        .filter(|l| {
            l.split(',')
                .next()
                .and_then(|f| f.parse::<u32>().ok())
                .is_none_or(|f| f <= last)
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&truth, kept).unwrap();
    scores_against(&truth, tracks)
}

fn boxes(path: &Path) -> Vec<(u32, [f64; 4])> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (f[0] as u32, [f[2], f[3], f[4], f[5]])
        })
        .collect()
}

fn iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let w = (a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0]);
    let h = (a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1]);
    let i = w.max(0.0) * h.max(0.0);
    i / (a[2] * a[3] + b[2] * b[3] - i)
}

#[test]
fn s2l1_from_its_video_tracks_as_from_its_extracted_frames() {
    const FRAMES: u32 = 200;
    let dir = tempfile::tempdir().unwrap();
    let from_frames = s2l1_excerpt(dir.path(), FRAMES);
    let from_video = video_manifest(dir.path(), &vtest(), 1, FRAMES);
    let (a, _) = run(&from_frames, &dir.path().join("frames"), &unique_prefix("vidframes"));
    let (b, _) = run(&from_video, &dir.path().join("video"), &unique_prefix("vidvideo"));
    assert_eq!(b["unusable_frames"], serde_json::json!([]), "{b}");
    assert_eq!(b["latency"]["frames_dropped"], 0, "{b}");
    assert_eq!(a["frames"], b["frames"]);
    // The extracted frames are JPEG re-encodings of the same video frames: about 1.5 grey
    // levels apart, so boxes move by a pixel here and there and the scores stay close.
    let det = |run: &str| boxes(&dir.path().join(run).join("views/View_001/detections.txt"));
    let (fa, fb) = (det("frames"), det("video"));
    let matched = |xs: &[(u32, [f64; 4])], ys: &[(u32, [f64; 4])]| {
        xs.iter()
            .filter(|(f, a)| ys.iter().any(|(g, b)| g == f && iou(a, b) >= 0.5))
            .count()
    };
    let (ab, ba) = (matched(&fa, &fb), matched(&fb, &fa));
    assert!(
        ab as f64 >= 0.95 * fa.len() as f64 && ba as f64 >= 0.9 * fb.len() as f64,
        "{ab} of {} frame-folder boxes have a video box at IoU 0.5, {ba} of {} video boxes a frame-folder box",
        fa.len(),
        fb.len()
    );
    let (sa, sb) = (
        scores(dir.path(), &dir.path().join("frames/tracks.csv"), FRAMES),
        scores(dir.path(), &dir.path().join("video/tracks.csv"), FRAMES),
    );
    for k in ["mota", "idf1"] {
        let (x, y) = (sa[k].as_f64().unwrap(), sb[k].as_f64().unwrap());
        assert!(x > 0.5 && (x - y).abs() <= 0.05, "{k}: frames {x}, video {y}");
    }
}

#[test]
fn a_damaged_video_frame_is_reported_counted_and_published_without_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("damaged.avi");
    let mut bytes = std::fs::read(vtest()).unwrap();
    // Scribble over 3 kB of one frame's packet in the middle of the file.
    for (i, b) in bytes[3_000_000..3_003_000].iter_mut().enumerate() {
        *b = (i * 37) as u8;
    }
    std::fs::write(&video, bytes).unwrap();
    let manifest = video_manifest(dir.path(), &video, 280, 295);
    let (summary, err) = run(&manifest, &dir.path().join("run"), &unique_prefix("viddamaged"));
    let unusable = summary["unusable_frames"].as_array().unwrap();
    assert_eq!(unusable.len(), 1, "{summary}");
    let frame = unusable[0]["frame"].as_u64().unwrap();
    assert!((280..=295).contains(&frame), "{summary}");
    let reason = unusable[0]["reason"].as_str().unwrap();
    assert!(
        reason.starts_with("damaged (") && reason.contains("decoder error"),
        "{reason}"
    );
    assert!(
        err.contains(&format!("view View_001, frame {frame}: damaged")) && err.contains("published without pixels"),
        "{err}"
    );
    // The detector counted it as a dropped input; the tracker tracked on without pixels.
    let latency = read_latency(&dir.path().join("run"));
    assert_eq!(
        latency_entry(&latency, "stages", "stage", "detector-View_001")["dropped"],
        1
    );
    assert_eq!(summary["frames"], 16);
    let log = std::fs::read_to_string(dir.path().join("run/logs/detector-View_001.log")).unwrap();
    assert!(log.contains(&format!("frame {frame}: no pixels")), "{log}");
}

#[test]
fn bad_video_views_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let missing = video_manifest(dir.path(), &dir.path().join("nope.avi"), 1, 5);
    let o = crowdtrack_run(
        &single_view(),
        &missing,
        &dir.path().join("a"),
        &unique_prefix("vidnope"),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("nope.avi") && err.contains("video of view View_001"),
        "{err}"
    );
    let not_video = dir.path().join("text.avi");
    std::fs::write(&not_video, "not a video\n").unwrap();
    let text = video_manifest(dir.path(), &not_video, 1, 5);
    let o = crowdtrack_run(&single_view(), &text, &dir.path().join("b"), &unique_prefix("vidtext"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("text.avi: not a readable video"),
        "{err}"
    );
    // Both a video and a frame folder, or neither.
    let both = std::fs::read_to_string(&text)
        .unwrap()
        .replace("video = ", "frames = \"img\"\nvideo = ");
    std::fs::write(dir.path().join("both.toml"), both).unwrap();
    let o = crowdtrack_run(
        &single_view(),
        &dir.path().join("both.toml"),
        &dir.path().join("c"),
        &unique_prefix("vidboth"),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("views[0].video") && err.contains("not both"),
        "{err}"
    );
}

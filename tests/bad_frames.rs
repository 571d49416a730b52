//! Damaged frames in a frame folder, as a real disk or copy leaves them (a truncated JPEG, one
//! with scribbled bytes, one missing): each is reported by name, counted as dropped and never
//! published as pixels, and the rest of the sequence is tracked. On the real S2.L1 frames
//! (cached by scripts/get-pets2009-s2l1.sh).

mod common;

use std::path::{Path, PathBuf};

use common::*;
use serde_json::Value;

const LAST: u32 = 16;
const TRUNCATED: u32 = 5;
const SCRIBBLED: u32 = 9;
const MISSING: u32 = 12;

/// The first `LAST` S2.L1 frames copied to `dir/img`, three of them damaged; the manifest.
fn damaged_sequence(dir: &Path) -> PathBuf {
    let manifest = s2l1_excerpt(dir, LAST);
    let text = std::fs::read_to_string(&manifest).unwrap();
    let frames_line = text.lines().find(|l| l.starts_with("frames = ")).unwrap();
    let source = PathBuf::from(frames_line.trim_start_matches("frames = ").trim_matches('"'));
    let img = dir.join("img");
    std::fs::create_dir_all(&img).unwrap();
    for f in 1..=LAST {
        let name = format!("{f:06}.jpg");
        let mut bytes = std::fs::read(source.join(&name)).unwrap();
        match f {
            TRUNCATED => bytes.truncate(bytes.len() * 6 / 10),
            SCRIBBLED => {
                let mid = bytes.len() / 2;
                for (i, b) in bytes[mid..mid + 500].iter_mut().enumerate() {
                    *b = (i * 37 + 11) as u8;
                }
            }
            MISSING => continue,
            _ => {}
        }
        std::fs::write(img.join(&name), bytes).unwrap();
    }
    std::fs::write(
        &manifest,
        text.replace(frames_line, &format!("frames = {:?}", img.display().to_string())),
    )
    .unwrap();
    manifest
}

#[test]
fn damaged_jpegs_are_reported_counted_and_never_published_as_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = damaged_sequence(dir.path());
    let pipeline = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines/pets2009-s2l1-single-view.toml");
    let out = dir.path().join("run");
    let prefix = unique_prefix("badjpeg");
    let o = crowdtrack_run(&pipeline, &manifest, &out, &prefix);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_clean(&prefix);
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    let unusable: Vec<(u64, String)> = summary["unusable_frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| (u["frame"].as_u64().unwrap(), u["reason"].as_str().unwrap().to_string()))
        .collect();
    assert_eq!(
        unusable.iter().map(|u| u.0).collect::<Vec<_>>(),
        vec![TRUNCATED as u64, SCRIBBLED as u64, MISSING as u64],
        "{summary}"
    );
    for (frame, reason) in &unusable {
        assert!(reason.contains(&format!("{frame:06}.jpg")), "{reason}");
        assert!(
            err.contains(&format!("view View_001, frame {frame}: ")) && err.contains("published without pixels"),
            "{err}"
        );
    }
    assert!(unusable[0].1.contains("JPEG"), "{:?}", unusable[0]);
    assert!(unusable[2].1.contains("frame is missing"), "{:?}", unusable[2]);
    // Every stage saw the three frames without pixels and counted them; the others were tracked.
    let latency = read_latency(&out);
    assert_eq!(
        latency_entry(&latency, "stages", "stage", "detector-View_001")["dropped"],
        3
    );
    assert_eq!(summary["frames"], LAST);
    let tracks = read_tracks(&out.join("tracks.csv"));
    let frames: std::collections::BTreeSet<u32> = tracks.iter().map(|t| t.0).collect();
    assert!(frames.contains(&LAST), "tracks end before the last frame: {frames:?}");
}

#[test]
fn detect_skips_damaged_frames_by_name_writes_the_rest_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    damaged_sequence(dir.path());
    let out = dir.path().join("detections.txt");
    let detector = PathBuf::from(env!("CARGO_BIN_EXE_crowdtrack")).with_file_name("detector");
    let o = std::process::Command::new(detector)
        .args(["detect", "--frames"])
        .arg(dir.path().join("img"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    for frame in [TRUNCATED, SCRIBBLED] {
        assert!(
            err.contains(&format!("frame {frame}: skipped: ")) && err.contains(&format!("{frame:06}.jpg")),
            "{err}"
        );
    }
    assert!(
        err.contains(&format!("2 of {} frames could not be decoded", LAST - 1)) && err.contains("frames 5, 9"),
        "{err}"
    );
    let written = std::fs::read_to_string(&out).unwrap();
    let frames: std::collections::BTreeSet<u32> = written
        .lines()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(!frames.contains(&TRUNCATED) && !frames.contains(&SCRIBBLED));
    assert!(frames.len() >= 10, "{frames:?}");
}

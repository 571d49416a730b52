//! The real PETS 2009 S2.L1 View_001 frames (fetched by `scripts/get-pets2009-s2l1.sh`):
//! every frame decodes into one caller-owned buffer, and the S2.L1 annotations fit the
//! pixels, with our frame numbering (PETS frame n = file n+1) the one that fits best.

use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::data_paths::pets2009_s2l1_manifest;
use crowdtrack_shared::sequence::{SequenceManifest, decode_frame_into, frame_dimensions};

const W: usize = 768;
const H: usize = 576;

fn manifest() -> SequenceManifest {
    let path = pets2009_s2l1_manifest();
    assert!(
        path.exists(),
        "{} is missing: run scripts/get-pets2009-s2l1.sh first (scripts/test.sh does)",
        path.display()
    );
    SequenceManifest::load(&path).unwrap()
}

fn grey(rgb: &[u8], out: &mut [u8]) {
    for (g, p) in out.iter_mut().zip(rgb.chunks_exact(3)) {
        *g = ((p[0] as u32 * 299 + p[1] as u32 * 587 + p[2] as u32 * 114) / 1000) as u8;
    }
}

#[test]
fn s2l1_frames_decode_and_the_annotations_fit_them() {
    let m = manifest();
    let view = m.view("View_001").unwrap();
    assert_eq!(m.num_frames(), 795);
    assert_eq!(
        frame_dimensions(&view.frame_path(1).unwrap()).unwrap(),
        (W as u32, H as u32)
    );

    // Decode every frame into the same buffer; keep a grey copy of each for the test below.
    let mut rgb = vec![0u8; W * H * 3];
    let mut frames = vec![vec![0u8; W * H]; m.num_frames() as usize];
    for (n, grey_frame) in m.frame_numbers().zip(frames.iter_mut()) {
        let info = decode_frame_into(&view.frame_path(n).unwrap(), W as u32, H as u32, &mut rgb).unwrap();
        assert_eq!(info.bytes, W * H * 3);
        grey(&rgb, grey_frame);
    }
    assert!(decode_frame_into(&view.frame_path(796).unwrap(), W as u32, H as u32, &mut rgb).is_err());

    // Background: the per-pixel median over every 15th frame (people keep moving).
    let samples: Vec<&Vec<u8>> = frames.iter().step_by(15).collect();
    let mut column = vec![0u8; samples.len()];
    let background: Vec<u8> = (0..W * H)
        .map(|i| {
            for (c, f) in column.iter_mut().zip(&samples) {
                *c = f[i];
            }
            column.sort_unstable();
            column[column.len() / 2]
        })
        .collect();

    let (annotations, _) = read_tracks(view.annotations.as_ref().unwrap()).unwrap();
    // Foreground share inside the annotated boxes of frame n + shift, against outside them.
    let fit = |shift: i64| -> (f64, f64) {
        let (mut fg_in, mut px_in, mut fg_out, mut px_out) = (0u64, 0u64, 0u64, 0u64);
        let mut inside = vec![false; W * H];
        for n in (1..=795i64).step_by(5) {
            let f = &frames[(n - 1) as usize];
            inside.fill(false);
            let Ok(frame) = u32::try_from(n + shift) else {
                continue;
            };
            for r in annotations.frame(frame) {
                let b = r.bbox.unwrap();
                let (x0, y0) = (b.x.max(0.0) as usize, b.y.max(0.0) as usize);
                let (x1, y1) = (
                    ((b.x + b.w).max(0.0) as usize).min(W),
                    ((b.y + b.h).max(0.0) as usize).min(H),
                );
                for y in y0..y1 {
                    inside[y * W + x0.min(x1)..y * W + x1].fill(true);
                }
            }
            for i in 0..W * H {
                let fg = (f[i] as i32 - background[i] as i32).abs() > 30;
                if inside[i] {
                    fg_in += fg as u64;
                    px_in += 1;
                } else {
                    fg_out += fg as u64;
                    px_out += 1;
                }
            }
        }
        (fg_in as f64 / px_in as f64, fg_out as f64 / px_out as f64)
    };
    let (inside, outside) = fit(0);
    eprintln!("S2.L1 foreground share: {inside:.3} inside annotated boxes, {outside:.4} outside");
    assert!(
        inside > 10.0 * outside,
        "annotations do not fit the frames: {inside} inside vs {outside} outside"
    );
    for shift in [-3, -1, 1, 3] {
        let (shifted, _) = fit(shift);
        assert!(
            inside > shifted,
            "annotations fit better shifted by {shift} frames ({shifted} vs {inside})"
        );
    }
}

#[test]
fn the_cached_sequence_stands_on_its_own() {
    // Several checkouts share the cache: its manifest names its own copies of the repository's
    // calibration and annotations, never a checkout's files.
    let path = pets2009_s2l1_manifest();
    let m = manifest();
    let view = m.view("View_001").unwrap();
    let folder = path.parent().unwrap();
    let annotations = view.annotations.clone().expect("S2.L1 has annotations");
    for (copy, original) in [
        (&view.calibration, "pets2009/calibration/View_001.xml"),
        (&annotations, "pets2009/annotations/PETS2009-S2L1.xml"),
    ] {
        assert!(
            copy.starts_with(folder),
            "{} is outside {}",
            copy.display(),
            folder.display()
        );
        let original = crowdtrack_shared::data_paths::data_file(original).unwrap();
        assert_eq!(
            std::fs::read(copy).unwrap(),
            std::fs::read(&original).unwrap(),
            "{}",
            copy.display()
        );
    }
}

//! Multi-scale detection against OpenCV's detectMultiScale on real S2.L1 frames, native and
//! upscaled 2x by pixel duplication (fixture from scripts/opencv/hog_detect_fixtures.py): boxes of each side must
//! match one of the other's at IoU >= 0.9.

use crowdtrack_shared::data_paths::{pets2009_s2l1_manifest, shared_data};
use crowdtrack_shared::geometry::BBox;
use crowdtrack_shared::sequence::{SequenceManifest, decode_frame_into};
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;
use detector::multiscale::{Detection, MultiScaleParams, Workspace, detect_multi_scale};

fn bbox(d: &[i64]) -> BBox {
    BBox::new(d[0] as f64, d[1] as f64, d[2] as f64, d[3] as f64)
}

#[test]
fn detections_match_opencv_detect_multi_scale() {
    let manifest_path = pets2009_s2l1_manifest();
    assert!(
        manifest_path.exists(),
        "{} is missing: run scripts/get-pets2009-s2l1.sh",
        manifest_path.display()
    );
    let manifest = SequenceManifest::load(&manifest_path).unwrap();
    let view = &manifest.views[0];
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/opencv/hog_detect_multiscale.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let hog = Hog::new(HogModel::load(shared_data("opencv/hog_default_people.yml")).unwrap());
    let mut ws = Workspace::default();
    let (mut rgb, mut big, mut found) = (vec![0u8; 768 * 576 * 3], Vec::new(), Vec::<Detection>::new());
    let (mut ours_total, mut ours_matched, mut theirs_total, mut theirs_matched) = (0, 0, 0, 0);
    for case in fixture["cases"].as_array().unwrap() {
        let frame = case["frame"].as_u64().unwrap() as u32;
        let upscale = case["upscale"].as_u64().unwrap() as usize;
        decode_frame_into(&view.frame_path(frame), 768, 576, &mut rgb).unwrap();
        // OpenCV's frames are BGR; the detector is told RGB. Same pixels either way.
        let native = ImageView {
            width: 768,
            height: 576,
            channels: 3,
            data: &rgb,
        };
        let img = if upscale == 1 {
            native
        } else {
            // Pixel duplication, as the fixture's cv2.resize(INTER_NEAREST).
            let (w, h) = (768 * upscale, 576 * upscale);
            big.resize(w * h * 3, 0);
            for y in 0..h {
                for x in 0..w {
                    let s = ((y / upscale) * 768 + x / upscale) * 3;
                    big[(y * w + x) * 3..][..3].copy_from_slice(&rgb[s..s + 3]);
                }
            }
            ImageView {
                width: w,
                height: h,
                channels: 3,
                data: &big,
            }
        };
        detect_multi_scale(&hog, &img, &MultiScaleParams::default(), &mut ws, &mut found);
        let theirs: Vec<BBox> = case["boxes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| {
                bbox(
                    &b.as_array()
                        .unwrap()
                        .iter()
                        .map(|v| v.as_i64().unwrap())
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        let ours: Vec<BBox> = found
            .iter()
            .map(|d| BBox::new(d.x as f64, d.y as f64, d.w as f64, d.h as f64))
            .collect();
        let matches = |a: &BBox, set: &[BBox]| set.iter().any(|b| a.iou(b) >= 0.9);
        ours_total += ours.len();
        theirs_total += theirs.len();
        ours_matched += ours.iter().filter(|a| matches(a, &theirs)).count();
        theirs_matched += theirs.iter().filter(|a| matches(a, &ours)).count();
        let best = |a: &BBox, set: &[BBox]| set.iter().map(|b| a.iou(b)).fold(0.0, f64::max);
        let ious: Vec<String> = ours.iter().map(|a| format!("{:.2}", best(a, &theirs))).collect();
        eprintln!(
            "frame {frame} x{upscale}: ours {} boxes, OpenCV {}; best IoU of ours: {}",
            ours.len(),
            theirs.len(),
            ious.join(" ")
        );
    }
    let (p, r) = (
        ours_matched as f64 / ours_total as f64,
        theirs_matched as f64 / theirs_total as f64,
    );
    eprintln!(
        "ours matching OpenCV at IoU >= 0.9: {ours_matched}/{ours_total} ({p:.3}); OpenCV matching ours: {theirs_matched}/{theirs_total} ({r:.3})"
    );
    assert!(ours_total > 10 && p >= 0.95 && r >= 0.95);
}

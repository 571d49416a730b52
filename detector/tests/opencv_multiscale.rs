//! Multi-scale detection against OpenCV's detectMultiScale on real S2.L1 frames, native and
//! upscaled 2x by pixel duplication (fixture from scripts/opencv/hog_detect_fixtures.py): boxes of each side must
//! match one of the other's at IoU >= 0.9.

use crowdtrack_shared::data_paths::{data_file, pets2009_s2l1_manifest};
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
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let mut ws = Workspace::default();
    let (mut rgb, mut big, mut found) = (vec![0u8; 768 * 576 * 3], Vec::new(), Vec::<Detection>::new());
    let (mut ours_total, mut ours_matched, mut theirs_total, mut theirs_matched) = (0, 0, 0, 0);
    for case in fixture["cases"].as_array().unwrap() {
        let frame = case["frame"].as_u64().unwrap() as u32;
        let upscale = case["upscale"].as_u64().unwrap() as usize;
        decode_frame_into(&view.frame_path(frame).unwrap(), 768, 576, &mut rgb).unwrap();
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

#[test]
fn the_confidence_map_is_high_at_detected_feet_and_low_elsewhere() {
    use detector::confidence::{ConfidenceMap, ConfidenceParams};
    use detector::multiscale::detect_with_confidence;
    let manifest = SequenceManifest::load(pets2009_s2l1_manifest()).unwrap();
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let mut rgb = vec![0u8; 768 * 576 * 3];
    decode_frame_into(&manifest.views[0].frame_path(201).unwrap(), 768, 576, &mut rgb).unwrap();
    let img = ImageView {
        width: 768,
        height: 576,
        channels: 3,
        data: &rgb,
    };
    let (mut ws, mut found, mut map) = (Workspace::default(), Vec::new(), ConfidenceMap::default());
    let p = ConfidenceParams::default();
    detect_with_confidence(
        &hog,
        &img,
        &MultiScaleParams::default(),
        Some((&mut map, p)),
        &mut ws,
        &mut found,
    );
    // The same detections as without the map.
    let mut plain = Vec::new();
    detect_multi_scale(&hog, &img, &MultiScaleParams::default(), &mut ws, &mut plain);
    assert_eq!(found, plain);
    assert_eq!((map.width, map.height, map.cell_px), (96, 72, 8));
    assert!(!found.is_empty());
    for d in &found {
        // Some window of the group had a score >= 0 with its foot within a cell or two.
        let (fx, fy) = (d.x as f64 + d.w as f64 / 2.0, (d.y + d.h) as f64);
        let best = (-2..=2)
            .flat_map(|i| (-2..=2).map(move |j| (i, j)))
            .map(|(i, j)| map.at(fx + 8.0 * i as f64, fy + 8.0 * j as f64))
            .fold(0.0f32, f32::max);
        assert!(best >= 0.5, "detection {d:?}: best nearby confidence {best}");
    }
    let high = map.cells.iter().filter(|&&c| c >= 0.5).count() as f64 / map.cells.len() as f64;
    assert!(map.cells.iter().all(|c| (0.0..=1.0).contains(c)));
    assert!(high < 0.03, "{high} of the map is above 0.5");
}

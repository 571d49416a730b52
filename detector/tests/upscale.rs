//! Detecting a frame as if upscaled by pixel duplication (`detect_upscaled`, which never makes
//! the larger image) gives exactly what detecting the upscaled image gives: every window's
//! score, the plan's windows and the confidence map, on a real frame.

use crowdtrack_shared::data_paths::{data_file, pets2009_s2l1_manifest};
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::sequence::{SequenceManifest, decode_frame_into};
use detector::confidence::{ConfidenceMap, ConfidenceParams};
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;
use detector::multiscale::{MultiScaleParams, Workspace, detect_planned, detect_upscaled};
use detector::plan::{DetectionPlan, PlanParams};

/// `rgb` (`w` x `h`) with every pixel repeated `k` times across and down.
fn duplicated(rgb: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(rgb.len() * k * k);
    for y in 0..h * k {
        for x in 0..w * k {
            out.extend_from_slice(&rgb[((y / k) * w + x / k) * 3..][..3]);
        }
    }
    out
}

#[test]
fn a_frame_read_as_upscaled_detects_as_the_upscaled_frame() {
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let manifest = SequenceManifest::load(pets2009_s2l1_manifest()).unwrap();
    let cam = TsaiCamera::from_xml_file(data_file("pets2009/calibration/View_001.xml").unwrap()).unwrap();
    let (w, h, k) = (768, 576, 2);
    let mut rgb = vec![0u8; w * h * 3];
    decode_frame_into(
        &manifest.views[0].frame_path(201).unwrap(),
        w as u32,
        h as u32,
        &mut rgb,
    )
    .unwrap();
    let native = ImageView {
        width: w,
        height: h,
        channels: 3,
        data: &rgb,
    };
    let big = duplicated(&rgb, w, h, k);
    let upscaled = ImageView {
        width: w * k,
        height: h * k,
        channels: 3,
        data: &big,
    };
    // Every window a hit (ungrouped), so that every score is compared.
    let params = MultiScaleParams {
        hit_threshold: -100.0,
        group_threshold: 0,
        ..MultiScaleParams::default()
    };
    let plan_params = PlanParams {
        upscale: k as f64,
        area: Some([-14.0696, -14.274, 4.9813, 1.7335]),
        ..PlanParams::default()
    };
    let plan = DetectionPlan::new(&hog, &cam, w * k, h * k, &params, &plan_params);
    let map_params = ConfidenceParams {
        cell_px: 16,
        ..ConfidenceParams::default()
    };
    let mut ws = Workspace::default();
    let full_windows = plan.full_windows();
    for plan in [None, Some(&plan)] {
        let (mut made, mut read) = (Vec::new(), Vec::new());
        let (mut made_map, mut read_map) = (ConfidenceMap::default(), ConfidenceMap::default());
        detect_planned(
            &hog,
            &upscaled,
            &params,
            plan,
            Some((&mut made_map, map_params)),
            &mut ws,
            &mut made,
        );
        detect_upscaled(
            &hog,
            &native,
            k,
            &params,
            plan,
            Some((&mut read_map, map_params)),
            &mut ws,
            &mut read,
        );
        assert_eq!(
            made.len(),
            plan.map_or(full_windows, |p| p.windows()),
            "every window scored is a hit"
        );
        assert_eq!(read, made, "plan: {}", plan.is_some());
        assert_eq!(read_map, made_map, "plan: {}", plan.is_some());
        assert!(made_map.cells.iter().any(|&c| c > 0.5), "an empty confidence map");
    }
}

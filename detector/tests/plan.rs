//! Calibration-aware detection: the plan keeps every window a standing person can fill and only
//! those (within its one-window margin), none on a camera that sees no ground, and scores kept
//! windows exactly as the full pyramid does.

use crowdtrack_shared::data_paths::{data_file, pets2009_s2l1_manifest};
use crowdtrack_shared::geometry::{ImagePoint, TsaiCamera};
use crowdtrack_shared::sequence::{SequenceManifest, decode_frame_into};
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;
use detector::multiscale::{Detection, MultiScaleParams, Workspace, detect_planned};
use detector::plan::{DetectionPlan, PlanParams};
use nalgebra::{Point3, Vector3};

fn hog() -> Hog {
    Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap())
}

/// A 640x480 camera 6 m up, 15 m back from the origin, looking down at it (people 80 to 250
/// pixels tall).
fn camera(forward: Vector3<f64>) -> TsaiCamera {
    TsaiCamera::looking_along(
        "synthetic".into(),
        Vector3::new(0.0, -15000.0, 6000.0),
        forward,
        640,
        480,
        1000.0,
    )
    .unwrap()
}

#[test]
fn every_person_of_the_height_range_standing_in_the_area_has_their_window_kept() {
    let hog = hog();
    let cam = camera(Vector3::new(0.0, 15000.0, -6000.0));
    let params = MultiScaleParams::default();
    let plan_params = PlanParams {
        area: Some([-8.0, -6.0, 8.0, 10.0]),
        slack: 1.1,
        ..PlanParams::default()
    };
    let plan = DetectionPlan::new(&hog, &cam, 640, 480, &params, &plan_params);
    assert!(
        plan.windows() > 0 && plan.windows() < plan.full_windows(),
        "{} of {}",
        plan.windows(),
        plan.full_windows()
    );
    let (wh, stride) = (128.0, params.win_stride.1 as f64);
    let mut checked = 0;
    for xi in -8..=8 {
        for yi in -6..=10 {
            for height in [1.5, 1.75, 2.0] {
                let (x, y) = (xi as f64 * 1000.0, yi as f64 * 1000.0);
                let (Some(foot), Some(head)) = (
                    cam.world_to_pixel(&Point3::new(x, y, 0.0)),
                    cam.world_to_pixel(&Point3::new(x, y, height * 1000.0)),
                ) else {
                    continue;
                };
                if !cam.in_image(&foot) || head.y < 0.0 {
                    continue;
                }
                // The pyramid level whose window holds a person of this image height best, and
                // the window row whose feet are nearest the person's.
                let person_px = foot.y - head.y;
                let level = plan
                    .levels
                    .iter()
                    .min_by(|a, b| {
                        let d = |l: &&detector::plan::LevelPlan| (0.75 * wh * l.scale / person_px).ln().abs();
                        d(a).total_cmp(&d(b))
                    })
                    .unwrap();
                // People smaller than the smallest window need an upscaled frame.
                if (0.75 * wh * level.scale / person_px).ln().abs() > 1.05f64.ln() {
                    continue;
                }
                let row = ((foot.y / level.scale - wh * (1.0 - 16.0 / 128.0)) / stride).round();
                let column = ((foot.x / level.scale - 32.0) / params.win_stride.0 as f64).round();
                if row < 0.0 || row as usize >= level.total_rows || column < 0.0 || column as usize >= level.columns {
                    continue;
                }
                assert!(
                    level.keeps(column as usize, row as usize),
                    "a {height} m person at ({xi}, {yi}) m: window ({column}, {row}) of the level at {:.3} not kept (rows {:?})",
                    level.scale,
                    level.window_rows
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 200, "{checked} people checked");
}

#[test]
fn every_kept_window_can_hold_a_person_of_the_height_range_standing_in_the_area() {
    let hog = hog();
    let cam = camera(Vector3::new(0.0, 15000.0, -6000.0));
    let params = MultiScaleParams::default();
    let area = [-4.0, -2.0, 4.0, 6.0];
    let plan_params = PlanParams {
        area: Some(area),
        ..PlanParams::default()
    };
    let plan = DetectionPlan::new(&hog, &cam, 640, 480, &params, &plan_params);
    let ground = |u: f64, v: f64| {
        cam.pixel_to_world(&ImagePoint::new(u, v), 0.0)
            .map(|g| (g.x / 1000.0, g.y / 1000.0))
    };
    let (mut kept, mut narrowed) = (0, 0);
    for level in &plan.levels {
        let s = level.scale;
        let step = params.win_stride.0 as f64 * s;
        for (k, columns) in level.row_columns.iter().enumerate() {
            let row = level.window_rows.start + k;
            narrowed += usize::from(!columns.is_empty() && columns.len() < level.columns);
            for c in columns.clone() {
                kept += 1;
                // The window's feet (16 of 128 pixels above its bottom) and its person's height
                // (96 of 128 pixels), in image pixels.
                let u = (c as f64 * 8.0 + 32.0) * s;
                let v = (row as f64 * 8.0 + 112.0) * s;
                let person_px = 96.0 * s;
                // Within one window step of the window (the plan's margin), some foot position
                // is on the area's ground and sees a 1.5-2.0 m person about that tall.
                let fits = [-1.0, 0.0, 1.0].iter().any(|&dv| {
                    [-1.0, 0.0, 1.0].iter().any(|&du| {
                        let (fu, fv) = (u + du * step, v + dv * step);
                        let Some((x, y)) = ground(fu, fv) else { return false };
                        let inside =
                            x >= area[0] - 0.5 && x <= area[2] + 0.5 && y >= area[1] - 0.5 && y <= area[3] + 0.5;
                        let height = |h: f64| {
                            cam.world_to_pixel(&Point3::new(x * 1000.0, y * 1000.0, h * 1000.0))
                                .map_or(0.0, |head| fv - head.y)
                        };
                        inside && person_px >= height(1.5) / 1.2 && person_px <= height(2.0) * 1.2
                    })
                });
                assert!(
                    fits,
                    "window ({c}, {row}) of the level at {s:.3}: feet at ({u:.0}, {v:.0}) px hold no person"
                );
            }
        }
    }
    assert!(
        kept > 100 && narrowed > 0,
        "{kept} windows kept, {narrowed} rows narrowed"
    );
}

#[test]
fn a_camera_looking_at_the_sky_keeps_no_windows() {
    let hog = hog();
    let cam = camera(Vector3::new(0.0, 15000.0, 9000.0));
    let plan = DetectionPlan::new(
        &hog,
        &cam,
        640,
        480,
        &MultiScaleParams::default(),
        &PlanParams::default(),
    );
    assert!(plan.full_windows() > 0);
    assert_eq!(plan.windows(), 0);
}

#[test]
fn kept_windows_score_exactly_as_in_the_full_pyramid_on_a_real_frame() {
    let hog = hog();
    let manifest = SequenceManifest::load(pets2009_s2l1_manifest()).unwrap();
    let cam = TsaiCamera::from_xml_file(data_file("pets2009/calibration/View_001.xml").unwrap()).unwrap();
    let mut rgb = vec![0u8; 768 * 576 * 3];
    decode_frame_into(&manifest.views[0].frame_path(201).unwrap(), 768, 576, &mut rgb).unwrap();
    let img = ImageView {
        width: 768,
        height: 576,
        channels: 3,
        data: &rgb,
    };
    // Every window a hit (ungrouped), so that all kept windows' scores are compared.
    let params = MultiScaleParams {
        hit_threshold: -100.0,
        group_threshold: 0,
        ..MultiScaleParams::default()
    };
    // The tracking area of PETS 2009 S2.L1's 3D ground truth (Milan et al.): rows keep only the
    // columns whose feet are on it.
    let area = PlanParams {
        area: Some([-14.0696, -14.274, 4.9813, 1.7335]),
        ..PlanParams::default()
    };
    let plan = DetectionPlan::new(&hog, &cam, 768, 576, &params, &area);
    assert!(
        plan.levels
            .iter()
            .any(|l| l.row_columns.iter().any(|c| !c.is_empty() && c.len() < l.columns)),
        "no row has its columns narrowed"
    );
    let (mut ws, mut full, mut planned) = (Workspace::default(), Vec::new(), Vec::new());
    detect_planned(&hog, &img, &params, None, None, &mut ws, &mut full);
    detect_planned(&hog, &img, &params, Some(&plan), None, &mut ws, &mut planned);
    assert_eq!(full.len(), plan.full_windows());
    assert_eq!(planned.len(), plan.windows());
    assert!(planned.len() < full.len(), "{} of {}", planned.len(), full.len());
    let kept = |d: &Detection| {
        plan.levels.iter().any(|l| {
            d.h == (128.0 * l.scale).round() as i32
                && l.window_rows.clone().any(|j| {
                    d.y == (j as f64 * 8.0 * l.scale).round() as i32
                        && (0..l.columns).any(|c| l.keeps(c, j) && d.x == (c as f64 * 8.0 * l.scale).round() as i32)
                })
        })
    };
    let expected: Vec<Detection> = full.iter().copied().filter(kept).collect();
    assert_eq!(planned, expected);
}

#[test]
#[should_panic(expected = "the plan is for another window stride or model geometry")]
fn a_plan_made_for_another_window_stride_is_refused() {
    // Its block columns cover the windows of its own stride only: kept windows of another
    // stride could read blocks that were never computed.
    let hog = hog();
    let cam = camera(Vector3::new(0.0, 15000.0, -6000.0));
    let plan = DetectionPlan::new(
        &hog,
        &cam,
        640,
        480,
        &MultiScaleParams::default(),
        &PlanParams::default(),
    );
    let pixels = vec![128u8; 640 * 480 * 3];
    let img = ImageView {
        width: 640,
        height: 480,
        channels: 3,
        data: &pixels,
    };
    let params = MultiScaleParams {
        win_stride: (16, 16),
        ..MultiScaleParams::default()
    };
    let (mut ws, mut out) = (Workspace::default(), Vec::new());
    detect_planned(&hog, &img, &params, Some(&plan), None, &mut ws, &mut out);
}

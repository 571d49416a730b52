//! The PETS 2009 camera model on the real calibrations and ground truth.

use crowdtrack_shared::annotations::{compare_ground, feet_on_ground, read_mot_csv, read_pets_xml};
use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::geometry::{BBox, GroundLine, GroundPoint, ImagePoint, TsaiCamera, principal_axis};
use nalgebra::Point3;

fn camera(view: u32) -> TsaiCamera {
    TsaiCamera::from_xml_file(data_file(&format!("pets2009/calibration/View_00{view}.xml")).unwrap()).unwrap()
}

#[test]
fn pixel_ground_pixel_round_trip_is_exact_over_every_view() {
    for view in 1..=4 {
        let cam = camera(view);
        let (mut worst, mut tested) = (0.0f64, 0);
        for v in (0..cam.height()).step_by(8) {
            for u in (0..cam.width()).step_by(8) {
                let p = ImagePoint::new(u as f64 + 0.5, v as f64 + 0.5);
                // Pixels at or above the horizon have no ground point.
                let Some(g) = cam.pixel_to_ground(&p) else {
                    continue;
                };
                let back = cam
                    .ground_to_pixel(&g)
                    .expect("a ground point seen by the camera projects back");
                worst = worst.max((back - p).norm());
                tested += 1;
            }
        }
        assert!(tested > 3000, "View_00{view}: only {tested} pixels see the ground");
        eprintln!("View_00{view}: {tested} pixels, worst round trip {worst:.2e} px");
        assert!(worst < 0.05, "View_00{view}: round trip off by {worst} px");
    }
}

#[test]
fn distortion_is_applied_and_inverted() {
    // kappa1 is far from zero in View_002; undistort then distort returns the pixel, and
    // the distorted and undistorted positions differ visibly in the image corners.
    let cam = camera(2);
    let corner = ImagePoint::new(5.0, 5.0);
    let u = cam.undistort_pixel(&corner);
    assert!(
        (u - corner).norm() > 5.0,
        "corner moved only {} px",
        (u - corner).norm()
    );
    assert!((cam.distort_pixel(&u).unwrap() - corner).norm() < 1e-6);
}

#[test]
fn calibration_homography_agrees_with_the_full_model_on_undistorted_pixels() {
    for view in 1..=4 {
        let cam = camera(view);
        let h = cam.ground_to_image_homography();
        for &(x, y) in &[(0.0, 0.0), (5.0, -3.0), (-10.0, 8.0), (12.0, 12.0)] {
            let g = GroundPoint::new(x, y);
            let Some(px) = cam.ground_to_pixel(&g) else {
                continue;
            };
            let via_h = h.apply(&ImagePoint::new(x, y)).unwrap();
            assert!(
                (via_h - cam.undistort_pixel(&px)).norm() < 1e-6,
                "View_00{view} at ({x},{y})"
            );
            let back = h.inverse().apply(&via_h).unwrap();
            assert!((back - ImagePoint::new(x, y)).norm() < 1e-9);
        }
    }
}

#[test]
fn s2l2_feet_agree_with_the_mot_ground_plane_columns() {
    let xml = read_pets_xml(data_file("pets2009/annotations/PETS2009-S2L2.xml").unwrap()).unwrap();
    let gt = read_mot_csv(data_file("pets2009/mot/PETS09-S2L2/gt/gt.txt").unwrap()).unwrap();
    assert_eq!(xml.len(), 10_292);
    let (ground, dropped) = feet_on_ground(&xml, &camera(1));
    assert_eq!(dropped, 0);
    let agreement = compare_ground(&ground, &gt);
    eprintln!("S2.L2 feet vs gt.txt metres: {agreement:?}");
    assert_eq!(
        agreement.matched, 10_292,
        "every XML box pairs with a gt.txt row: {agreement:?}"
    );
    assert!(agreement.mean_m < 0.2, "{agreement:?}");
}

/// A person standing at `foot` of height 1.75 m, as View `view` would box it: the box spans
/// the projections of the head and the feet (distorted pixels).
fn person_box(cam: &TsaiCamera, foot: &GroundPoint) -> BBox {
    let f = cam
        .world_to_pixel(&Point3::new(foot.x * 1e3, foot.y * 1e3, 0.0))
        .unwrap();
    let h = cam
        .world_to_pixel(&Point3::new(foot.x * 1e3, foot.y * 1e3, 1750.0))
        .unwrap();
    let height = f.y - h.y;
    BBox::from_centre(f.x, (f.y + h.y) / 2.0, 0.4 * height, height)
}

#[test]
fn principal_axes_of_two_views_meet_at_the_person() {
    let (v1, v2) = (camera(1), camera(2));
    let mut worst = 0.0f64;
    for &(x, y) in &[(2.0, 3.0), (-4.0, 6.0), (6.0, -2.0), (0.0, 10.0)] {
        let truth = GroundPoint::new(x, y);
        let a1 = principal_axis(&person_box(&v1, &truth), &v1).unwrap();
        let a2 = principal_axis(&person_box(&v2, &truth), &v2).unwrap();
        let meet = a1.intersect(&a2, 2f64.to_radians()).unwrap();
        worst = worst.max(meet.distance(&truth));
    }
    // The box's vertical axis passes through the feet pixel in every view, so the two ground
    // lines cross exactly at the person (the head's lean in the image does not matter).
    eprintln!("principal axes V1 x V2 meet within {worst:.2e} m of the person");
    assert!(worst < 1e-6, "axes meet {worst} m from the person");
}

#[test]
fn axes_of_one_view_are_near_parallel_for_the_same_person() {
    let v1 = camera(1);
    let p = GroundPoint::new(2.0, 3.0);
    let a = principal_axis(&person_box(&v1, &p), &v1).unwrap();
    let shifted = BBox {
        x: person_box(&v1, &p).x + 0.3,
        ..person_box(&v1, &p)
    };
    let b = principal_axis(&shifted, &v1).unwrap();
    assert!(a.intersect(&b, 2f64.to_radians()).is_err());
    assert!(GroundLine::through(&p, &p).is_none());
}

#[test]
fn feet_area_accuracy_is_full_for_the_annotations_own_feet_and_drops_when_tracks_drift() {
    use crowdtrack_shared::annotations::TrackRow;
    use crowdtrack_shared::eval::feet_accuracy;
    let xml = read_pets_xml(data_file("pets2009/annotations/PETS2009-S2L2.xml").unwrap()).unwrap();
    let cam = camera(1);
    let (ground, _) = feet_on_ground(&xml, &cam);
    let exact = feet_accuracy(&xml, &ground, &cam);
    assert_eq!((exact.tracked, exact.accurate), (10_292, 10_292));
    assert_eq!(exact.per_person.len(), 43);
    // A quarter metre off on the ground leaves the feet area of the far, small people only.
    let drifted = ground.map_rows(|r| TrackRow {
        ground: r.ground.map(|g| GroundPoint::new(g.x + 0.25, g.y)),
        ..r.clone()
    });
    let off = feet_accuracy(&xml, &drifted, &cam);
    eprintln!("feet-area accuracy with 0.25 m drift: {:.3}", off.pooled);
    assert!(off.pooled < 0.95 && off.pooled > 0.05, "{}", off.pooled);
}

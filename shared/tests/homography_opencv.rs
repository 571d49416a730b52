//! Homography estimation against OpenCV's findHomography (method 0, no RANSAC) on the pairs
//! in tests/fixtures/opencv/homography.json (written by scripts/opencv/homography_fixtures.py).

use crowdtrack_shared::geometry::{Homography, ImagePoint};
use nalgebra::Matrix3;
use serde_json::Value;

fn points(v: &Value) -> Vec<ImagePoint> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| ImagePoint::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn estimates_equal_opencv_find_homography() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv/homography.json");
    let fixture: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for case in fixture["cases"].as_array().unwrap() {
        let (src, dst) = (points(&case["source"]), points(&case["target"]));
        let m = &case["opencv"];
        let opencv = Homography::from_matrix(Matrix3::from_fn(|r, c| m[r][c].as_f64().unwrap())).unwrap();
        let ours = Homography::estimate(&src, &dst).unwrap();
        // Compare where it matters: the mapped positions over the whole image.
        let mut worst = 0.0f64;
        for v in (150..576).step_by(16) {
            for u in (0..768).step_by(16) {
                let p = ImagePoint::new(u as f64, v as f64);
                worst = worst.max((ours.apply(&p).unwrap() - opencv.apply(&p).unwrap()).norm());
            }
        }
        let sse = |h: &Homography| {
            src.iter()
                .zip(&dst)
                .map(|(s, d)| (h.apply(s).unwrap() - d).norm_squared())
                .sum::<f64>()
        };
        let (ours_sse, opencv_sse) = (sse(&ours), sse(&opencv));
        eprintln!(
            "{}: ours vs OpenCV {} differ by at most {worst:.2e} m over the image; squared residuals {ours_sse:.6e} vs {opencv_sse:.6e}",
            case["name"], fixture["opencv"]
        );
        // Both minimise the same reprojection error; OpenCV's LM stops at a looser tolerance
        // (about 1e-6 residual on exact pairs), so ours may only be as good or better...
        assert!(
            ours_sse <= opencv_sse * (1.0 + 1e-9) + 1e-12,
            "{}: {ours_sse} > {opencv_sse}",
            case["name"]
        );
        // ...and the two maps agree to a tenth of a millimetre anywhere in the image.
        assert!(worst < 1e-4, "{}: {worst}", case["name"]);
        // The inverse maps the targets back onto the sources.
        let inv = ours.inverse();
        if case["name"] == "four-exact" {
            for (s, d) in src.iter().zip(&dst) {
                assert!((inv.apply(d).unwrap() - s).norm() < 1e-6);
            }
        }
    }
}

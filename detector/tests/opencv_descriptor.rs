//! Our HOG descriptor against OpenCV 4.14's `HOGDescriptor::compute` on real S2.L1 windows
//! (fixtures from scripts/opencv/hog_fixtures.py), colour and grey, within 1e-4.

use crowdtrack_shared::data_paths::shared_data;
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;

#[test]
fn descriptors_equal_opencv_compute() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let fixture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/hog_compute.json")).unwrap()).unwrap();
    let hog = Hog::new(HogModel::load(shared_data("opencv/hog_default_people.yml")).unwrap());
    let mut worst = (0.0f32, 0.0f32);
    for case in fixture["cases"].as_array().unwrap() {
        let img = image::open(format!("{dir}/{}", case["image"].as_str().unwrap()))
            .unwrap()
            .to_rgb8();
        let colour = hog.compute(&ImageView {
            width: 64,
            height: 128,
            channels: 3,
            data: img.as_raw(),
        });
        let grey_px: Vec<u8> = case["grey_pixels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as u8)
            .collect();
        let grey = hog.compute(&ImageView {
            width: 64,
            height: 128,
            channels: 1,
            data: &grey_px,
        });
        for (ours, key, w) in [(&colour, "colour", &mut worst.0), (&grey, "grey", &mut worst.1)] {
            let theirs: Vec<f32> = case[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            assert_eq!(ours.len(), theirs.len());
            let d = ours
                .iter()
                .zip(&theirs)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            *w = w.max(d);
            assert!(d < 1e-4, "{} ({key}): max difference {d}", case["source"]);
        }
    }
    eprintln!(
        "largest difference from OpenCV: colour {:e}, grey {:e}",
        worst.0, worst.1
    );
}

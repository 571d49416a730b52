//! Our HOG descriptor against OpenCV 4.14's `HOGDescriptor::compute` on real S2.L1 windows
//! (fixtures from scripts/opencv/hog_fixtures.py), colour and grey, within 1e-4.

use crowdtrack_shared::data_paths::data_file;
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;

#[test]
fn descriptors_equal_opencv_compute() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let fixture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/hog_compute.json")).unwrap()).unwrap();
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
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

#[test]
fn shared_block_grid_gives_the_same_windows() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    // Four fixture windows side by side: a 256x128 image.
    let tiles: Vec<image::RgbImage> = (0..4)
        .map(|k| image::open(format!("{dir}/window{k}.png")).unwrap().to_rgb8())
        .collect();
    let mut data = vec![0u8; 256 * 128 * 3];
    for y in 0..128 {
        for x in 0..256 {
            data[(y * 256 + x) * 3..][..3].copy_from_slice(&tiles[x / 64].get_pixel((x % 64) as u32, y as u32).0);
        }
    }
    let img = ImageView {
        width: 256,
        height: 128,
        channels: 3,
        data: &data,
    };
    let mut grads = detector::hog::Gradients::default();
    hog.gradients(&img, (0, 0), &mut grads);
    let mut grid = detector::hog::BlockGrid::default();
    hog.block_grid(&grads, &mut grid);
    assert_eq!((grid.cols, grid.rows), (31, 15));
    let (mut direct, mut gathered) = (vec![0.0; 3780], vec![0.0; 3780]);
    for (c, r) in [(0, 0), (3, 0), (24, 0)] {
        hog.window(&grads, c * 8, r * 8, &mut direct);
        grid.window(&hog, c, r, &mut gathered);
        assert_eq!(direct, gathered);
    }
    // SVM scores from the grid equal the dot product of the direct descriptor.
    let mut scores = Vec::new();
    let (cols, rows) = hog.window_scores(&grid, (8, 8), &mut scores);
    assert_eq!((cols, rows), (25, 1));
    let svm = &hog.model().svm_detector;
    hog.window(&grads, 24, 0, &mut direct);
    let expected: f32 = direct.iter().zip(svm).map(|(a, b)| a * b).sum::<f32>() + svm[3780];
    assert!((scores[3] - expected).abs() < 1e-4, "{} vs {expected}", scores[3]);
}

#[test]
fn streaming_block_pass_equals_the_block_by_block_reference() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let img = image::open(format!("{dir}/scene.png")).unwrap().to_rgb8();
    let grey = image::DynamicImage::ImageRgb8(img.clone()).to_luma8();
    let mut scratch = detector::dense::DenseScratch::default();
    let mut worst = 0.0f32;
    // Colour and grey, with and without padding, and sizes that are not multiples of a cell.
    for (data, channels) in [(img.as_raw(), 3), (grey.as_raw(), 1)] {
        for (crop_w, pad) in [(img.width() as usize, (0, 0)), (203, (8, 8)), (150, (24, 16))] {
            let (w, h) = (crop_w, img.height() as usize - 5);
            let mut crop = Vec::new();
            for y in 0..h {
                crop.extend_from_slice(&data[y * img.width() as usize * channels..][..w * channels]);
            }
            let view = ImageView {
                width: w,
                height: h,
                channels,
                data: &crop,
            };
            let mut grads = detector::hog::Gradients::default();
            hog.gradients(&view, pad, &mut grads);
            let (mut reference, mut streamed) =
                (detector::hog::BlockGrid::default(), detector::hog::BlockGrid::default());
            hog.block_grid(&grads, &mut reference);
            hog.image_block_grid(&view, pad, &mut scratch, &mut streamed);
            assert_eq!((streamed.cols, streamed.rows), (reference.cols, reference.rows));
            assert_eq!(reference.cols, (w + 2 * pad.0 - 16) / 8 + 1);
            for c in 0..reference.cols {
                for r in 0..reference.rows {
                    for (a, b) in reference.block(c, r).iter().zip(streamed.block(c, r)) {
                        worst = worst.max((a - b).abs());
                    }
                }
            }
        }
    }
    eprintln!("largest difference between streamed and reference blocks: {worst:e}");
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn blocks_of_some_columns_equal_the_full_pass_and_read_only_the_pixels_they_name() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let img = image::open(format!("{dir}/scene.png")).unwrap().to_rgb8();
    let grey = image::DynamicImage::ImageRgb8(img.clone()).to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut scratch = detector::dense::DenseScratch::default();
    for (data, channels) in [(img.as_raw(), 3), (grey.as_raw(), 1)] {
        for pad in [(0, 0), (8, 8), (24, 16)] {
            let view = ImageView {
                width: w,
                height: h,
                channels,
                data,
            };
            let mut full = detector::hog::BlockGrid::default();
            hog.image_block_grid(&view, pad, &mut scratch, &mut full);
            // Per block row a column range that grows, shrinks, touches either edge or is empty.
            let rows = 3..full.rows - 2;
            let columns: Vec<std::ops::Range<usize>> = rows
                .clone()
                .map(|r| match r % 6 {
                    0 => 0..4,
                    1 => 2..9,
                    2 => 0..0,
                    3 => full.cols - 5..full.cols,
                    4 => 5..6,
                    _ => 1..full.cols - 1,
                })
                .collect();
            // Every pixel the pass does not claim to read is overwritten: it must not matter.
            let mut read = Vec::new();
            hog.pixels_read((w, h), pad, rows.clone(), Some(&columns), &mut read);
            let mut scrambled = data.clone();
            for (y, cols) in read.iter().enumerate() {
                for x in (0..w).filter(|x| !cols.contains(x)) {
                    for c in 0..channels {
                        scrambled[(y * w + x) * channels + c] = ((x * 31 + y * 17 + c * 5) % 256) as u8;
                    }
                }
            }
            assert!(read.iter().any(|c| c.len() < w), "no pixel left unread");
            let view = ImageView {
                data: &scrambled,
                ..view
            };
            let mut part = detector::hog::BlockGrid::default();
            hog.image_block_rows(&view, pad, rows.clone(), Some(&columns), &mut scratch, &mut part);
            assert_eq!((part.cols, part.rows), (full.cols, full.rows));
            for (r, cols) in rows.clone().zip(&columns) {
                for c in cols.clone() {
                    assert_eq!(
                        part.block(c, r),
                        full.block(c, r),
                        "block {c},{r}, pad {pad:?}, {channels} channels"
                    );
                }
            }
        }
    }
}

#[test]
fn window_scores_equal_opencv_detect_at_one_scale() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let fixture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/hog_detect.json")).unwrap()).unwrap();
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let img = image::open(format!("{dir}/{}", fixture["image"].as_str().unwrap()))
        .unwrap()
        .to_rgb8();
    let view = ImageView {
        width: img.width() as usize,
        height: img.height() as usize,
        channels: 3,
        data: img.as_raw(),
    };
    // The streaming block pass detection uses.
    let mut grid = detector::hog::BlockGrid::default();
    hog.image_block_grid(&view, (0, 0), &mut detector::dense::DenseScratch::default(), &mut grid);
    let mut scores = Vec::new();
    let (cols, rows) = hog.window_scores(&grid, (8, 8), &mut scores);
    let locations = fixture["locations"].as_array().unwrap();
    let theirs = fixture["scores"].as_array().unwrap();
    assert_eq!(locations.len(), cols * rows, "OpenCV scored every window");
    let mut worst = 0.0f32;
    for (loc, s) in locations.iter().zip(theirs) {
        let (x, y) = (loc[0].as_u64().unwrap() as usize, loc[1].as_u64().unwrap() as usize);
        let ours = scores[(y / 8) * cols + x / 8];
        worst = worst.max((ours - s.as_f64().unwrap() as f32).abs());
    }
    eprintln!(
        "{} windows, largest score difference from OpenCV {worst:e}",
        scores.len()
    );
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn pyramid_resize_equals_opencv_inter_linear_exact() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let scene = image::open(format!("{dir}/scene.png")).unwrap().to_rgb8();
    let view = ImageView {
        width: 320,
        height: 256,
        channels: 3,
        data: scene.as_raw(),
    };
    for (w, h) in [(305, 244), (227, 182)] {
        let theirs = image::open(format!("{dir}/scene_{w}x{h}.png")).unwrap().to_rgb8();
        let mut ours = Vec::new();
        detector::resize::resize_bilinear(&view, w, h, &mut ours);
        let differ = ours.iter().zip(theirs.as_raw()).filter(|(a, b)| a != b).count();
        let worst = ours
            .iter()
            .zip(theirs.as_raw())
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .max()
            .unwrap();
        eprintln!(
            "{w}x{h}: {differ} of {} values differ from OpenCV (largest by {worst})",
            ours.len()
        );
        assert_eq!(differ, 0);
    }
}

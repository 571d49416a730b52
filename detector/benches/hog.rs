//! HOG speed on a 768x576 frame built from the real S2.L1 fixture windows: gradients of the
//! whole frame, every window's descriptor at stride 8, the block grid both ways, window scores,
//! and a whole multi-scale detection. `detector bench` measures real frames against OpenCV.

use criterion::{Criterion, criterion_group, criterion_main};
use crowdtrack_shared::data_paths::data_file;
use detector::hog::{BlockGrid, Gradients, Hog, ImageView};
use detector::model::HogModel;

fn frame() -> Vec<u8> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/opencv");
    let tiles: Vec<image::RgbImage> = (0..8)
        .map(|k| image::open(format!("{dir}/window{k}.png")).unwrap().to_rgb8())
        .collect();
    let (w, h) = (768usize, 576usize);
    let mut out = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let t = &tiles[(x / 64 + y / 128) % 8];
            let p = t.get_pixel((x % 64) as u32, (y % 128) as u32);
            out[(y * w + x) * 3..][..3].copy_from_slice(&p.0);
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap());
    let data = frame();
    let img = ImageView {
        width: 768,
        height: 576,
        channels: 3,
        data: &data,
    };
    let mut grads = Gradients::default();
    c.bench_function("gradients 768x576 RGB", |b| {
        b.iter(|| hog.gradients(&img, (0, 0), &mut grads))
    });
    hog.gradients(&img, (0, 0), &mut grads);
    let mut desc = vec![0.0; hog.descriptor_len()];
    c.bench_function("all window descriptors, stride 8, 768x576", |b| {
        b.iter(|| {
            for y in (0..=576 - 128).step_by(8) {
                for x in (0..=768 - 64).step_by(8) {
                    hog.window(&grads, x, y, &mut desc);
                }
            }
        })
    });
    let mut grid = BlockGrid::default();
    c.bench_function("block grid 768x576 (every block once)", |b| {
        b.iter(|| hog.block_grid(&grads, &mut grid))
    });
    hog.block_grid(&grads, &mut grid);
    let mut scores = Vec::new();
    c.bench_function("SVM scores of every window, stride 8, 768x576", |b| {
        b.iter(|| hog.window_scores(&grid, (8, 8), &mut scores))
    });
    // What detection runs per level: the streaming block pass straight from the pixels.
    let mut scratch = detector::dense::DenseScratch::default();
    c.bench_function("streaming block pass 768x576 (gradients + blocks)", |b| {
        b.iter(|| hog.image_block_grid(&img, (0, 0), &mut scratch, &mut grid))
    });
    // The whole multi-scale detection of a frame (pyramid, scores, grouping), one thread.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (mut ws, mut found) = (detector::multiscale::Workspace::default(), Vec::new());
    let params = detector::multiscale::MultiScaleParams::default();
    c.bench_function("detect_multi_scale 768x576, 1 thread", |b| {
        b.iter(|| pool.install(|| detector::multiscale::detect_multi_scale(&hog, &img, &params, &mut ws, &mut found)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

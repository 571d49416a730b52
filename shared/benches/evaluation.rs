//! Evaluation speed on the real S2.L2 ground truth (10,292 boxes, 436 frames) against a
//! deterministic perturbed copy: IoU on boxes, and Euclidean on the ground plane.

use criterion::{Criterion, criterion_group, criterion_main};
use crowdtrack_shared::annotations::{TrackRow, TrackTable, feet_on_ground, read_pets_xml};
use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate};
use crowdtrack_shared::geometry::{BBox, GroundPoint, TsaiCamera};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Ground truth jittered by a few pixels, with one row in ten dropped and ids of every
/// seventh person swapped with the next, so matching has real work to do.
fn perturbed(gt: &TrackTable, seed: u64) -> TrackTable {
    let mut rng = StdRng::seed_from_u64(seed);
    let rows = gt
        .rows()
        .iter()
        .filter_map(|r| {
            if rng.random::<f64>() < 0.1 {
                return None;
            }
            let b = r.bbox.unwrap();
            let (dx, dy) = (rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
            let id = if r.id % 7 == 0 && r.frame > 200 { r.id + 1 } else { r.id };
            let ground = r.ground.map(|g| GroundPoint::new(g.x + dx * 0.02, g.y + dy * 0.02));
            Some(TrackRow {
                id,
                bbox: Some(BBox::new(b.x + dx, b.y + dy, b.w, b.h)),
                ground,
                ..r.clone()
            })
        })
        .collect::<Vec<_>>();
    // Ids must stay unique per frame after the swap.
    let mut seen = std::collections::HashSet::new();
    TrackTable::from_rows(rows.into_iter().filter(|r| seen.insert((r.frame, r.id))).collect())
}

fn bench(c: &mut Criterion) {
    let xml = read_pets_xml(data_file("pets2009/annotations/PETS2009-S2L2.xml").unwrap()).expect("S2.L2 annotations");
    let cam = TsaiCamera::from_xml_file(data_file("pets2009/calibration/View_001.xml").unwrap())
        .expect("View_001 calibration");
    let (gt, _) = feet_on_ground(&xml, &cam);
    let hyp = perturbed(&gt, 42);
    let options = EvalOptions::default();
    let mut group = c.benchmark_group("evaluate S2.L2 (10,292 gt rows)");
    group.bench_function("iou 0.5", |b| {
        b.iter(|| evaluate(&gt, &hyp, &Measure::Iou { min_iou: 0.5 }, &options).unwrap())
    });
    group.bench_function("ground 1.0 m", |b| {
        b.iter(|| evaluate(&gt, &hyp, &Measure::Euclidean { max_m: 1.0 }, &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

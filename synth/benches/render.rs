//! Rendering speed: one 768x576 frame of the S2.L2 twin's View_001 (about 20 people).
use criterion::{Criterion, criterion_group, criterion_main};
use crowdtrack_shared::builtin::{PETS2009_CALIBRATIONS, PETS2009_S2L2_GT};
use synth::appearance::appearance;
use synth::background::Surroundings;
use synth::render::{FrameScratch, SensorOptions, ViewRenderer};
use synth::scene::place_occluders;
use synth::trajectory::{Area, from_ground_table};

fn bench(c: &mut Criterion) {
    let gt = PETS2009_S2L2_GT.tracks().unwrap();
    let t = from_ground_table(&gt, "gt.txt", Some(100), 7.0).unwrap();
    let cam = PETS2009_CALIBRATIONS[0].camera().unwrap();
    let area = Area::bounding(t.positions());
    let occluders = place_occluders(&area, 3, 1);
    let world = Surroundings::new(&area, std::slice::from_ref(&cam));
    let r = ViewRenderer::new(cam, 0, &area, &world, &occluders, 1);
    let looks: Vec<_> = t.people.iter().map(|p| appearance(1, p.id)).collect();
    let mut scratch = FrameScratch::default();
    let mut boxes = Vec::new();
    let sensor = SensorOptions::default();
    c.bench_function("render a 768x576 frame of the S2.L2 twin (View_001, frame 50)", |b| {
        b.iter(|| {
            boxes.clear();
            r.render(50, &t, &looks, &sensor, &mut scratch, &mut boxes).len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

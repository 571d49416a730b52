//! One frame of the tracker with 40 walking people of 100 particles each (the budget:
//! 10 ms per view on one core).
use criterion::{Criterion, criterion_group, criterion_main};
use frame_tracker::{Detection, FrameTracker, TrackerConfig};

fn people(frame: u32, out: &mut Vec<Detection>) {
    out.clear();
    for k in 0..40 {
        let (col, row) = ((k % 8) as f32, (k / 8) as f32);
        let h = 60.0 + 8.0 * row;
        let x = 40.0 + col * 85.0 + ((frame as f32 * (0.5 + 0.1 * (k % 5) as f32)) % 60.0);
        let y = 120.0 + 90.0 * row;
        out.push(Detection {
            x: x - 0.2 * h,
            y: y - h,
            w: 0.4 * h,
            h,
            score: 1.0,
        });
    }
}

fn bench(c: &mut Criterion) {
    let mut tracker = FrameTracker::new(TrackerConfig::default(), 768, 576);
    let mut dets = Vec::new();
    let mut frame = 1;
    for _ in 0..10 {
        people(frame, &mut dets);
        tracker.step(frame, &dets, None, None);
        frame += 1;
    }
    assert_eq!(tracker.targets().len(), 40);
    c.bench_function("frame step, 40 targets x 100 particles", |b| {
        b.iter(|| {
            people(frame, &mut dets);
            frame += 1;
            tracker.step(frame, &dets, None, None).0.len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

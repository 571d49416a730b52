//! One frame of the tracker with 40 walking people of 100 particles each (the budget:
//! 10 ms per view on one core).
use criterion::{Criterion, criterion_group, criterion_main};
use frame_tracker::synthetic::walking_people;
use frame_tracker::{FrameTracker, TimeBase, TrackerConfig};

fn bench(c: &mut Criterion) {
    let mut tracker = FrameTracker::new(TrackerConfig::default(), 768, 576, TimeBase::new(7.0).unwrap());
    let mut dets = Vec::new();
    let mut frame = 1;
    for _ in 0..20 {
        walking_people(40, frame, &mut dets);
        tracker.step(frame, &dets, None, None);
        frame += 1;
    }
    assert_eq!(tracker.targets().len(), 40);
    c.bench_function("frame step, 40 targets x 100 particles", |b| {
        b.iter(|| {
            walking_people(40, frame, &mut dets);
            frame += 1;
            tracker.step(frame, &dets, None, None).0.len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

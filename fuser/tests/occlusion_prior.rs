//! The simulator as the occlusion prior (`coast_on_simulator`): a pedestrian no view supports
//! moves to the mean of the simulator's samples for it; without the switch, or without
//! samples for it, it coasts on its own velocity.

use crowdtrack_shared::geometry::GroundPoint;
use crowdtrack_shared::messages::{GroundSample, Particle};
use fuser::synthetic::{Cloud, cameras, inputs, person_particles, rng};
use fuser::{FrameSamples, Fuser, FuserConfig};

/// Three views' particles of one person at `g` (none when `g` is `None`).
fn particles(f: &Fuser, g: Option<GroundPoint>, seed: u64) -> Vec<Vec<Particle>> {
    let mut r = rng(seed);
    let cloud = Cloud {
        count: 50,
        spread_px: 1.0,
        weight: 0.5,
    };
    f.views()
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let mut out = Vec::new();
            if let Some(g) = &g {
                person_particles(view, 100 * v as u32, g, cloud, &mut r, &mut out);
            }
            out
        })
        .collect()
}

fn step(f: &mut Fuser, frame: u32, g: Option<GroundPoint>, samples: &[GroundSample], per: usize) {
    let ps = particles(f, g, frame as u64);
    f.step(
        frame,
        &inputs(&ps, 50),
        FrameSamples {
            samples,
            per_pedestrian: per,
        },
    );
}

/// A person walking along x at 1.2 m/s for 4 s at 7 frames/s, then seen by no view for one
/// frame while the simulator puts them at `sample`; where their pedestrian is then, and how
/// many pedestrians were moved to the simulator's prediction that frame.
fn walk_then_occluded(coast_on_simulator: bool, sample: Option<GroundPoint>) -> (GroundPoint, GroundPoint, u64) {
    let config = FuserConfig {
        coast_on_simulator,
        ..FuserConfig::default()
    };
    let mut f = Fuser::new(config, cameras(3));
    let at = |frame: u32| GroundPoint::new(-4.0 + 1.2 * frame as f64 / 7.0, 0.5);
    for frame in 1..=28 {
        step(&mut f, frame, Some(at(frame)), &[], 0);
    }
    let p = f.pedestrians().first().expect("the walker is tracked").clone();
    let predicted = p.predicted(29, 7.0);
    let samples: Vec<GroundSample> = sample
        .map(|q| {
            (0..4)
                .map(|i| GroundSample {
                    pedestrian_id: p.id,
                    _reserved: 0,
                    // Around q: their mean is q.
                    x: q.x + [0.1, -0.1, 0.0, 0.0][i],
                    y: q.y + [0.0, 0.0, 0.1, -0.1][i],
                })
                .collect()
        })
        .unwrap_or_default();
    step(&mut f, 29, None, &samples, if samples.is_empty() { 0 } else { 4 });
    let now = f
        .pedestrians()
        .iter()
        .find(|q| q.id == p.id)
        .expect("still remembered")
        .position;
    (now, predicted, f.last_output().stats.simulator_coasts)
}

#[test]
fn an_unsupported_pedestrian_moves_to_the_simulators_prediction_when_asked() {
    let q = GroundPoint::new(0.5, 1.5);
    let (now, predicted, moved) = walk_then_occluded(true, Some(q));
    assert!(
        (now.x - q.x).abs() < 1e-6 && (now.y - q.y).abs() < 1e-6,
        "{now:?} is not {q:?}"
    );
    assert!(
        (predicted.x - q.x).hypot(predicted.y - q.y) > 0.5,
        "the test needs a distinct prediction"
    );
    assert_eq!(moved, 1);
}

#[test]
fn without_the_switch_or_without_samples_it_coasts_on_its_velocity() {
    let q = GroundPoint::new(0.5, 1.5);
    for (switch, sample) in [(false, Some(q)), (true, None)] {
        let (now, predicted, moved) = walk_then_occluded(switch, sample);
        assert!(
            (now.x - predicted.x).abs() < 1e-9 && (now.y - predicted.y).abs() < 1e-9,
            "switch {switch}, samples {}: {now:?} is not the prediction {predicted:?}",
            sample.is_some()
        );
        assert_eq!(moved, 0);
    }
}

//! The simulator works in seconds: the same walk observed at 7 and at 2.33 frames/s (every
//! third frame, renumbered) gives the same velocities (m/s), accelerations (m/s^2), predicted
//! positions after the same time, and forgetting after the same absence.

use crowd_sim::models::{Model, Predictor};
use crowd_sim::orca::{Simulator, Vec2};
use crowd_sim::sampling::{History, Prediction, Sampler, SamplingConfig};

const FAST: f64 = 7.0;
const SLOW: f64 = 7.0 / 3.0;

/// A walk with constant acceleration: position at `t` seconds.
fn accelerating(t: f64) -> Vec2 {
    let (v0, a) = ((0.8, 0.2), (0.3, -0.2));
    Vec2::new(
        (0.5 + v0.0 * t + 0.5 * a.0 * t * t) as f32,
        (-1.0 + v0.1 * t + 0.5 * a.1 * t * t) as f32,
    )
}

fn steady(t: f64) -> Vec2 {
    Vec2::new((0.5 + 1.2 * t) as f32, (-1.0 - 0.4 * t) as f32)
}

/// Observes `walk` from 0 to 18/7 s at `fps` (frames 0, 1, ...); the history and the last time.
fn observed(walk: fn(f64) -> Vec2, fps: f64, config: &SamplingConfig) -> History {
    let mut h = History::default();
    let frames = (18.0 / 7.0 * fps).round() as u32;
    for f in 0..=frames {
        h.push(f, walk(f as f64 / fps), config.history + 2);
    }
    h
}

fn quiet(fps: f64) -> SamplingConfig {
    SamplingConfig {
        fps,
        samples: 8,
        noise_scale: 0.0,
        stop_fraction: 0.0,
        ..SamplingConfig::default()
    }
}

/// One pedestrian's samples after observing `walk` at `fps`, `horizon_s` seconds on.
fn predicted(walk: fn(f64) -> Vec2, fps: f64, horizon_s: f64) -> Vec<Vec2> {
    let config = quiet(fps);
    let mut sampler = Sampler::new(config, 3);
    let frames = (18.0 / 7.0 * fps).round() as u32;
    for f in 0..=frames {
        sampler.observe(f, [(1, walk(f as f64 / fps))]);
    }
    let mut out = Prediction::default();
    sampler.predict(horizon_s, &mut out);
    assert_eq!(out.ids, [1]);
    out.positions
}

fn close(a: Vec2, b: Vec2, tol: f32) -> bool {
    (a - b).abs() < tol
}

#[test]
fn velocities_are_metres_per_second_at_both_rates() {
    let v = Vec2::new(1.2, -0.4);
    for fps in [FAST, SLOW] {
        let h = observed(steady, fps, &quiet(fps));
        assert!(close(h.velocity(fps), v, 1e-4), "{fps}: {:?}", h.velocity(fps));
        // On the accelerating walk, the velocity over the last interval is the walker's at its
        // middle: 1/14 s before the last observation at 7 frames/s, 3/14 s at 2.33.
        let h = observed(accelerating, fps, &quiet(fps));
        let mid = 18.0 / 7.0 - 0.5 / fps;
        let truth = Vec2::new((0.8 + 0.3 * mid) as f32, (0.2 - 0.2 * mid) as f32);
        assert!(
            close(h.velocity(fps), truth, 1e-4),
            "{fps}: {:?} vs {truth:?}",
            h.velocity(fps)
        );
    }
}

#[test]
fn accelerations_are_metres_per_second_squared_at_both_rates() {
    let a = Vec2::new(0.3, -0.2);
    let mut out = Vec::new();
    for fps in [FAST, SLOW] {
        let config = quiet(fps);
        observed(accelerating, fps, &config).accelerations(fps, &mut out);
        assert_eq!(out.len(), config.history, "{fps}");
        assert!(out.iter().all(|x| close(*x, a, 2e-3)), "{fps}: {out:?}");
        observed(steady, fps, &config).accelerations(fps, &mut out);
        assert!(out.iter().all(|x| x.abs() < 2e-3), "{fps}: {out:?}");
    }
}

#[test]
fn the_same_time_ahead_gives_the_same_prediction_at_both_rates() {
    let h = 3.0 / 7.0;
    // A steady walk: both rates put every sample at the same place, 3/7 s on.
    let truth = steady(18.0 / 7.0 + h);
    for fps in [FAST, SLOW] {
        let samples = predicted(steady, fps, h);
        assert!(
            samples.iter().all(|p| close(*p, truth, 1e-3)),
            "{fps}: {samples:?} vs {truth:?}"
        );
    }
    // Accelerating: v' = v + a H is walked for H. The two rates' velocities differ by the lag
    // of their intervals' middles (see above); the acceleration's share, a H^2, does not.
    let a = Vec2::new(0.3, -0.2);
    let last = accelerating(18.0 / 7.0);
    for fps in [FAST, SLOW] {
        let v = observed(accelerating, fps, &quiet(fps)).velocity(fps);
        let expected = last + v * h as f32 + a * (h * h) as f32;
        let samples = predicted(accelerating, fps, h);
        assert!(
            samples.iter().all(|p| close(*p, expected, 1e-3)),
            "{fps}: {samples:?} vs {expected:?}"
        );
    }
}

#[test]
fn seven_frames_per_second_predicts_as_one_frame_did() {
    // Before time units, a desired velocity was v + (velocity change per frame) and ORCA took
    // one step of 1/7 s: at H = 1/7 s that is what v + a H gives.
    let config = quiet(FAST);
    let h = observed(accelerating, FAST, &config);
    let v = h.velocity(FAST);
    let last = accelerating(18.0 / 7.0);
    let before = accelerating(17.0 / 7.0);
    let earlier = accelerating(16.0 / 7.0);
    let change = (last - before) * 7.0 - (before - earlier) * 7.0;
    let one_frame = last + (v + change) * (1.0 / 7.0f32);
    let samples = predicted(accelerating, FAST, 1.0 / 7.0);
    assert!(
        samples.iter().all(|p| close(*p, one_frame, 1e-5)),
        "{samples:?} vs {one_frame:?}"
    );
}

#[test]
fn a_gap_of_k_frames_is_k_orca_steps_of_one_frame() {
    let fps = FAST;
    let config = SamplingConfig {
        max_step_s: 1.0 / fps,
        ..quiet(fps)
    };
    // Three walkers closing in on each other, so ORCA bends their paths.
    let walks: [(Vec2, Vec2); 3] = [
        (Vec2::new(-2.0, 0.0), Vec2::new(1.0, 0.0)),
        (Vec2::new(2.0, 0.1), Vec2::new(-1.0, 0.0)),
        (Vec2::new(0.0, -2.0), Vec2::new(0.0, 1.0)),
    ];
    let at = |j: usize, f: u32| walks[j].0 + walks[j].1 * (f as f64 / fps) as f32;
    let mut sampler = Sampler::new(config, 5);
    let mut histories = vec![History::default(); 3];
    for f in 0..=6u32 {
        sampler.observe(f, (0..3).map(|j| (j as u32 + 1, at(j, f))));
        for (j, h) in histories.iter_mut().enumerate() {
            h.push(f, at(j, f), config.history + 2);
        }
    }
    for k in 1..=3u32 {
        let mut out = Prediction::default();
        sampler.predict(k as f64 / fps, &mut out);
        let mut sim = Simulator::new((1.0 / fps) as f32, config.agent);
        for h in &histories {
            let v = h.velocity(fps);
            let i = sim.add_agent_with(h.last().unwrap().1, config.agent, v);
            sim.set_pref_velocity(i, v);
        }
        for _ in 0..k {
            sim.step();
        }
        let n = config.samples;
        for j in 0..3 {
            let free = at(j, 6 + k);
            assert!(
                k == 1 || !close(sim.position(j), free, 1e-3),
                "k {k}: ORCA did not bend {j}"
            );
            for s in &out.positions[j * n..(j + 1) * n] {
                assert!(
                    close(*s, sim.position(j), 1e-4),
                    "k {k}, walker {j}: {s:?} vs {:?}",
                    sim.position(j)
                );
            }
        }
    }
}

#[test]
fn a_pedestrian_unseen_for_the_same_time_is_forgotten_at_both_rates() {
    for fps in [FAST, SLOW, 2.333] {
        let config = SamplingConfig {
            samples: 4,
            ..quiet(fps)
        };
        // Frames at which 3/7 s and 6/7 s have passed since frame 0.
        let (kept, gone) = ((3.0 / 7.0 * fps).round() as u32, (6.0 / 7.0 * fps).round() as u32);
        let mut sampler = Sampler::new(config, 1);
        let mut constant = Predictor::new(Model::ConstantVelocity, config, 1);
        let mut out = Prediction::default();
        sampler.observe(0, [(1, Vec2::ZERO), (2, Vec2::ZERO)]);
        constant.step(0, &[(1, Vec2::ZERO), (2, Vec2::ZERO)], 1.0 / fps, &mut out);
        for f in 1..=gone {
            sampler.observe(f, [(2, Vec2::ZERO)]);
            constant.step(f, &[(2, Vec2::ZERO)], 1.0 / fps, &mut out);
            if f == kept {
                assert_eq!(sampler.pedestrians(), 2, "{fps}: forgotten after {} s", f as f64 / fps);
                assert_eq!(out.ids, [1, 2], "{fps}");
            }
        }
        assert_eq!(
            sampler.pedestrians(),
            1,
            "{fps}: still known after {} s",
            gone as f64 / fps
        );
        assert_eq!(out.ids, [2], "{fps}");
    }
}

#[test]
fn the_constant_velocity_model_predicts_over_the_horizon() {
    let h = 3.0 / 7.0;
    let truth = steady(18.0 / 7.0 + h);
    for fps in [FAST, SLOW] {
        let mut model = Predictor::new(Model::ConstantVelocity, quiet(fps), 1);
        let mut out = Prediction::default();
        let frames = (18.0 / 7.0 * fps).round() as u32;
        for f in 0..=frames {
            model.step(f, &[(7, steady(f as f64 / fps))], h, &mut out);
        }
        assert_eq!(out.ids, [7]);
        assert!(
            out.positions.iter().all(|p| close(*p, truth, 1e-4)),
            "{fps}: {:?}",
            out.positions
        );
    }
}

/// A pedestrian missing from the latest tracks (no view supported it) is predicted from where
/// its velocity has carried it since it was last seen, not from its last position: the horizon
/// counts from now, and the time it has been missing counts too.
#[test]
fn a_pedestrian_missing_from_the_latest_tracks_is_carried_to_now_first() {
    let mut sampler = Sampler::new(quiet(FAST), 3);
    let last = 18u32;
    for f in 0..=last {
        // Pedestrian 2 far away, so that ORCA leaves pedestrian 1 alone.
        sampler.observe(f, [(1, steady(f as f64 / FAST)), (2, Vec2::new(40.0, 40.0))]);
    }
    // Two frames without pedestrian 1 (within forget_after_s).
    for f in last + 1..=last + 2 {
        sampler.observe(f, [(2, Vec2::new(40.0, 40.0))]);
    }
    let mut out = Prediction::default();
    sampler.predict(1.0 / FAST, &mut out);
    let j = out.ids.iter().position(|&id| id == 1).expect("still known");
    let n = out.positions.len() / out.ids.len();
    let expected = steady((last + 3) as f64 / FAST);
    let stale = steady((last + 1) as f64 / FAST);
    for p in &out.positions[j * n..(j + 1) * n] {
        assert!(
            close(*p, expected, 0.05),
            "{p:?}, expected {expected:?} (from its last position: {stale:?})"
        );
    }
}

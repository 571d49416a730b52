//! The same walks seen at PETS 2009's 7 frames/s and at a third of it (2.33 frames/s, every
//! third frame): every window, noise and gate is in seconds, so the tracker starts, reports,
//! keeps and stops targets after the same times at both rates.

use super::tests::person;
use super::{FrameTracker, TrackOutput};
use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::time::TimeBase;

/// Box height of the walkers, pixels.
const H: f32 = 80.0;
/// 7 frames/s and every third frame of it.
const RATES: [f64; 2] = [7.0, 7.0 / 3.0];

/// A walker's foot at `t` seconds: 0.8 box heights per second to the right (1.4 m/s for a
/// 1.7 m person), the pace at which its boxes stop overlapping at 2.33 frames/s.
fn walker(t: f32) -> [f32; 2] {
    [100.0 + 0.8 * H * t, 300.0]
}

/// A detector's jitter for frame `f`, in [-1, 1], the same at every run.
fn jitter(f: u32) -> f32 {
    ((f.wrapping_mul(7919) % 13) as f32 - 6.0) / 6.0
}

/// The walker's detection at frame `f` (time `t`), jittered by up to 2 px and 2% in height.
fn detection(f: u32, t: f32) -> Detection {
    let [x, y] = walker(t);
    let h = H * (1.0 + 0.02 * jitter(f + 5));
    Detection {
        x: x + 2.0 * jitter(f) - 0.1875 * h,
        y: y - h,
        w: 0.375 * h,
        h,
        score: 1.0,
    }
}

/// What one step reported, at time `t`.
struct Step {
    t: f32,
    out: Vec<TrackOutput>,
    live: usize,
}

/// Tracks the walker at `fps` for `seconds`, detected while `detected(t)`; the tracker is
/// handed back with the steps.
fn track(fps: f64, seconds: f32, c: TrackerConfig, detected: impl Fn(f32) -> bool) -> (FrameTracker, Vec<Step>) {
    let time = TimeBase::new(fps).unwrap();
    let mut tr = FrameTracker::new(c, 768, 576, time);
    let mut steps = Vec::new();
    for f in 1.. {
        let t = time.seconds(f - 1);
        if t > seconds + 1e-4 {
            break;
        }
        let dets: Vec<Detection> = if detected(t) { vec![detection(f, t)] } else { vec![] };
        let (out, _) = tr.step(f, &dets, None, None);
        steps.push(Step {
            t,
            out: out.to_vec(),
            live: tr.targets().len(),
        });
    }
    (tr, steps)
}

/// Time of the first step that reports a target.
fn first_report(steps: &[Step]) -> Option<f32> {
    steps.iter().find(|s| !s.out.is_empty()).map(|s| s.t)
}

#[test]
fn a_chain_takes_the_same_time_at_both_rates() {
    let starts: Vec<f32> = RATES
        .iter()
        .map(|&fps| first_report(&track(fps, 3.0, TrackerConfig::default(), |_| true).1).unwrap())
        .collect();
    // 3/7 s: 4 detections at 7 frames/s, 2 at 2.33 (counted in frames, 4 would take 1.29 s).
    for s in &starts {
        assert!((s - 3.0 / 7.0).abs() < 1e-5, "{starts:?}");
    }
}

#[test]
fn a_target_missed_for_1_6_s_stops_at_both_rates_and_coasts_unreported() {
    for fps in RATES {
        let (_, steps) = track(fps, 6.0, TrackerConfig::default(), |t| t <= 3.0 + 1e-4);
        for s in steps.iter().filter(|s| s.t > 1.0) {
            let missed = s.t - 3.0;
            if missed < 1.45 {
                assert_eq!(s.live, 1, "{fps} frames/s, {missed:.3} s missed: still tracked");
            }
            if missed > 1.6 {
                assert_eq!(s.live, 0, "{fps} frames/s, {missed:.3} s missed: stopped");
            }
            // Reported while its last detection is at most 0.2 s old.
            if missed < 0.19 {
                assert_eq!(s.out.len(), 1, "{fps} frames/s at {:.3} s", s.t);
            } else {
                assert!(s.out.is_empty(), "{fps} frames/s at {:.3} s", s.t);
            }
        }
        // The wire's `missed`: the frames since the last detection, skipped frames included.
        let last = steps.iter().rfind(|s| !s.out.is_empty()).unwrap();
        assert_eq!(last.out[0].missed, if fps == 7.0 { 1 } else { 0 }, "{fps}");
    }
}

#[test]
fn the_noise_is_the_same_after_the_same_time_tracked_at_both_rates() {
    let c = TrackerConfig::default();
    let noise: Vec<(f32, f32, f32)> = RATES
        .iter()
        .map(|&fps| {
            let (tr, steps) = track(fps, 12.0 / 7.0, c.clone(), |_| true);
            assert!(steps.iter().all(|s| s.t < 0.4 || s.out.len() == 1), "{fps}");
            let t = &tr.targets()[0];
            let (sp, sv) = t.noise(&c, tr.time());
            (tr.time().seconds(t.tracked_frames), sp / t.height, sv / t.height)
        })
        .collect();
    let (a, b) = (noise[0], noise[1]);
    // Tracked 12/7 s since its first detection at both rates ...
    assert!(
        (a.0 - 12.0 / 7.0).abs() < 1e-5 && (b.0 - 12.0 / 7.0).abs() < 1e-5,
        "{a:?} {b:?}"
    );
    // ... so its noise has decayed alike (per tracked frame, 2.33 frames/s would keep 1.7x
    // as much).
    assert!(
        (a.1 - b.1).abs() < 1e-5 * a.1 && (a.2 - b.2).abs() < 1e-5 * a.2,
        "{a:?} {b:?}"
    );
    let expected = c.sigma_position_per_sqrt_s * c.sigma_decay_per_s.powf(12.0 / 7.0);
    assert!((a.1 - expected).abs() < 1e-5, "{a:?} vs {expected}");
}

#[test]
fn duplicates_stop_after_the_same_time_at_both_rates() {
    for fps in RATES {
        let time = TimeBase::new(fps).unwrap();
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, time);
        let d = person(300.0, 300.0);
        tr.add_target(1, 1, &d);
        tr.add_target(2, 1, &d);
        let mut alive = Vec::new();
        for f in 1..=8u32 {
            tr.step(f, &[d], None, None);
            alive.push((time.seconds(f - 1), tr.targets().len()));
        }
        for &(t, n) in &alive {
            // Overlapping for 0.25 s: the younger stops.
            if t < 0.2 {
                assert_eq!(n, 2, "{fps} frames/s at {t:.3} s: {alive:?}");
            }
            if t > 0.42 {
                assert_eq!(n, 1, "{fps} frames/s at {t:.3} s: {alive:?}");
            }
        }
        assert_eq!(tr.targets()[0].id, 1);
    }
}

#[test]
fn a_walker_at_2_33_fps_is_started_within_a_second_and_followed_with_one_id() {
    let slow = RATES[1];
    let (_, steps) = track(slow, 10.0, TrackerConfig::default(), |_| true);
    let start = first_report(&steps).unwrap();
    assert!(start < 1.0, "started at {start} s");
    let id = steps.iter().find(|s| !s.out.is_empty()).unwrap().out[0].id;
    for s in steps.iter().filter(|s| s.t >= start) {
        assert_eq!(s.out.len(), 1, "at {:.2} s", s.t);
        assert_eq!(s.out[0].id, id, "one id throughout, at {:.2} s", s.t);
        let (foot, truth) = (s.out[0].bbox.foot(), walker(s.t));
        let error = (foot[0] - truth[0]).hypot(foot[1] - truth[1]);
        assert!(error < 0.15 * H, "at {:.2} s: {foot:?} vs {truth:?}", s.t);
    }
    // Chains linked by overlap alone (what counting in frames had) never start it: its boxes
    // 0.34 box heights apart do not overlap enough.
    let iou_only = TrackerConfig {
        init_link_speed_per_s: 0.0,
        init_link_radius: 0.0,
        ..TrackerConfig::default()
    };
    let (_, steps) = track(slow, 10.0, iou_only.clone(), |_| true);
    assert_eq!(first_report(&steps), None);
    // At 7 frames/s the overlap alone starts it as before.
    assert!(first_report(&track(RATES[0], 3.0, iou_only, |_| true).1).is_some());
}

#[test]
fn at_7_fps_the_distance_link_reaches_no_further_than_the_overlap_link() {
    // So that chains form at 7 frames/s as when only overlaps linked them: within the
    // distance link's reach over 1/7 s and its height tolerance, boxes of the HOG person
    // boxes' shape (0.4 as wide as high) overlap with at least `init_iou`.
    let c = TrackerConfig::default();
    let reach = c.init_link_radius + c.init_link_speed_per_s / 7.0;
    let shaped = |foot: [f32; 2], h: f32| Detection {
        x: foot[0] - 0.2 * h,
        y: foot[1] - h,
        w: 0.4 * h,
        h,
        score: 1.0,
    };
    let last = shaped([300.0, 300.0], 100.0);
    let mut worst = f32::INFINITY;
    for step in 0..=20 {
        let ratio = 1.0 + c.init_link_height * (step as f32 / 10.0 - 1.0);
        for degrees in (0..360).step_by(3) {
            for k in 0..=20 {
                let (r, a) = (100.0 * reach * k as f32 / 20.0, (degrees as f32).to_radians());
                let d = shaped([300.0 + r * a.cos(), 300.0 + r * a.sin()], 100.0 * ratio);
                worst = worst.min(last.iou(&d));
            }
        }
    }
    assert!(worst >= c.init_iou, "worst overlap {worst}");
}

//! The fuser's parameters are times, not frame counts: the same walk seen at PETS 2009's 7
//! frames/s and at a third of that rate (every third frame, renumbered, as `crowdtrack synth
//! --frame-step 3` makes it) gives the same windows in seconds, the same velocities in m/s and
//! the same gates after the same time. Each check would fail if its parameter were applied per
//! frame.

use crowdtrack_shared::geometry::GroundPoint;
use crowdtrack_shared::messages::Particle;
use fuser::config::kept_share;
use fuser::synthetic::{Cloud, cameras, inputs, person_particles, rng};
use fuser::view::ViewGeometry;
use fuser::{FrameOutput, FrameSamples, Fuser, FuserConfig, Revision};

/// The two frame rates: PETS 2009's and a third of it (times on the slower one's grid, k 3/7 s,
/// are on both).
const RATES: [f64; 2] = [7.0, 7.0 / 3.0];

fn fuser_at(fps: f64, config: FuserConfig) -> (Fuser, Vec<ViewGeometry>) {
    let f = Fuser::new(FuserConfig { fps, ..config }, cameras(3));
    let views = f.views().to_vec();
    (f, views)
}

/// Each view's particles of `people` (person, position); view v's track of person i has id
/// `100 * v + i + offset(v)`, every particle's `missed` is `missed`.
fn scene(
    views: &[ViewGeometry],
    people: &[(u32, GroundPoint)],
    seed: u64,
    offset: impl Fn(usize) -> u32,
    missed: u32,
) -> Vec<Vec<Particle>> {
    let mut r = rng(seed);
    let cloud = Cloud {
        count: 50,
        spread_px: 1.0,
        weight: 0.5,
    };
    views
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let mut out = Vec::new();
            for (i, g) in people {
                person_particles(view, 100 * v as u32 + i + offset(v), g, cloud, &mut r, &mut out);
            }
            for p in &mut out {
                p.missed = missed;
            }
            out
        })
        .collect()
}

fn step<'a>(f: &'a mut Fuser, frame: u32, particles: &[Vec<Particle>]) -> &'a FrameOutput {
    f.step(frame, &inputs(particles, 50), FrameSamples::NONE)
}

/// What one walk showed, in seconds and metres per second.
#[derive(Debug)]
struct Walk {
    /// From the first frame the person was seen to the first frame they were reported.
    birth_delay_s: f64,
    /// The reported velocity at the last frame they were seen.
    velocity: [f64; 2],
    /// Their pedestrian's speed 6/7 s after they were last seen, over the speed then.
    coasting_speed_share: f64,
    /// From the last frame they were seen to the frame their pedestrian ended.
    end_delay_s: f64,
}

/// A person walking along x at 1.2 m/s, seen by three views for 27/7 s, then gone.
fn walk(fps: f64) -> Walk {
    let (mut f, views) = fuser_at(fps, FuserConfig::default());
    let seen_until = 27.0 / 7.0;
    let (mut born, mut last, mut ended) = (None, None, None);
    let mut speed_then = 0.0;
    let mut coasting_speed_share = None;
    for frame in 1..=(8.0 * fps) as u32 {
        let t = frame as f64 / fps;
        let seen = t <= seen_until + 1e-9;
        let people = if seen {
            vec![(0, GroundPoint::new(-4.0 + 1.2 * t, 0.5))]
        } else {
            vec![]
        };
        let out = step(&mut f, frame, &scene(&views, &people, frame as u64, |_| 0, 0));
        if born.is_none() && !out.tracks.is_empty() {
            born = Some(t);
        }
        if seen {
            last = out.tracks.first().map(|r| (t, [r.vx, r.vy]));
            speed_then = last.map_or(0.0, |(_, v)| v[0].hypot(v[1]));
        } else if let Some(p) = f.pedestrians().first() {
            if (t - seen_until - 6.0 / 7.0).abs() < 1e-9 {
                coasting_speed_share = Some(p.velocity[0].hypot(p.velocity[1]) / speed_then);
            }
        } else if ended.is_none() {
            ended = Some(t);
        }
    }
    let (last_t, velocity) = last.expect("reported until the last frame seen");
    Walk {
        birth_delay_s: born.expect("born") - 1.0 / fps,
        velocity,
        coasting_speed_share: coasting_speed_share.expect("coasting 6/7 s after"),
        end_delay_s: ended.expect("ended") - last_t,
    }
}

#[test]
fn the_same_walk_at_two_frame_rates_gives_the_same_times_and_velocities() {
    let c = FuserConfig::default();
    let walks = RATES.map(walk);
    for (fps, w) in RATES.iter().zip(&walks) {
        let frame = 1.0 / fps;
        // A track waits birth_s (from its first frame) and ends end_s after its last support,
        // to the next frame: the same time at both rates, up to a frame.
        assert!(
            w.birth_delay_s >= c.birth_s && w.birth_delay_s < c.birth_s + frame,
            "{fps} frames/s: {w:?}"
        );
        assert!(
            w.end_delay_s > c.end_s && w.end_delay_s <= c.end_s + frame + 1e-9,
            "{fps} frames/s: {w:?}"
        );
        // Metres per second, from the displacement over the time between frames.
        assert!(
            (w.velocity[0] - 1.2).abs() < 0.15 && w.velocity[1].abs() < 0.15,
            "{fps} frames/s: {w:?}"
        );
        // An unseen pedestrian's velocity decays per second.
        let expected = c.lost_velocity_decay_per_s.powf(6.0 / 7.0);
        assert!(
            (w.coasting_speed_share - expected).abs() < 1e-9,
            "{fps} frames/s: {w:?}, expected {expected}"
        );
    }
    let [fast, slow] = &walks;
    assert!((fast.velocity[0] - slow.velocity[0]).abs() < 0.1, "{walks:?}");
}

#[test]
fn a_lost_pedestrians_gate_has_the_same_size_after_the_same_time() {
    // Someone standing still drops out of every view for 12/7 s (long enough to end), and a
    // new track appears `d` metres away; it is born 2 or 3/7 s later, when the lost gate has
    // grown to 2.4-2.5 m at either rate (at a third of the rate, counted per frame, 1.5 m).
    let at = GroundPoint::new(-1.0, 1.0);
    for fps in RATES {
        for (d, returns) in [(2.2, true), (2.7, false)] {
            let (mut f, views) = fuser_at(fps, FuserConfig::default());
            let frames_of = |s: f64| (s * fps).round() as u32;
            let last_seen = frames_of(18.0 / 7.0);
            let back = last_seen + frames_of(12.0 / 7.0);
            for frame in 1..=back + frames_of(6.0 / 7.0) {
                let people = match frame {
                    f if f <= last_seen => vec![(0, at)],
                    f if f >= back => vec![(0, GroundPoint::new(at.x + d, at.y))],
                    _ => vec![],
                };
                let offset = |_| if frame >= back { 50 } else { 0 };
                step(&mut f, frame, &scene(&views, &people, frame as u64, offset, 0));
            }
            let t = f.totals().totals;
            let ids: Vec<u32> = f.pedestrians().iter().map(|p| p.id).collect();
            assert_eq!(t.ends, 1, "{fps} frames/s, {d} m: {t:?}");
            if returns {
                assert_eq!((t.births, t.returns, ids), (1, 1, vec![1]), "{fps} frames/s, {d} m");
            } else {
                assert_eq!((t.births, t.returns, ids), (2, 0, vec![2]), "{fps} frames/s, {d} m");
            }
        }
    }
}

#[test]
fn a_prediction_further_ahead_gets_a_wider_link_gate() {
    // A runner (2.5 m/s: 1.07 m a frame at 7/3 frames/s) seen by three views; view 2's tracker
    // restarts every frame, so its track must join the pedestrian through the link gate. The
    // frame after the birth the pedestrian's velocity is still 0, so its prediction is a
    // whole step behind: beyond the 1 m gate of a 1/7 s step, within the gate grown for a 3/7 s
    // step.
    let linked_in_view_2 = |fps: f64, growth: f64| {
        let config = FuserConfig {
            link_gate_growth_mps: growth,
            ..FuserConfig::default()
        };
        let (mut f, views) = fuser_at(fps, config);
        let mut linked = Vec::new();
        for frame in 1..=6u32 {
            let t = frame as f64 / fps;
            let people = [(0, GroundPoint::new(-2.0 + 2.5 * t, -1.0))];
            let offset = |v| if v == 2 { 10 * frame } else { 0 };
            let out = step(&mut f, frame, &scene(&views, &people, frame as u64, offset, 0));
            if !out.tracks.is_empty() {
                linked.push(out.links.iter().any(|l| l.view == 2));
            }
        }
        assert!(
            linked.len() >= 4,
            "{fps} frames/s: reported from frame {}",
            7 - linked.len()
        );
        linked
    };
    let slow = RATES[1];
    assert!(
        linked_in_view_2(slow, 0.7).iter().all(|&l| l),
        "{:?}",
        linked_in_view_2(slow, 0.7)
    );
    // Without the growth the step after the birth misses it ...
    assert!(!linked_in_view_2(slow, 0.0)[1], "{:?}", linked_in_view_2(slow, 0.0));
    // ... while at 7 frames/s the step is short and the gate as it was.
    assert!(linked_in_view_2(RATES[0], 0.0).iter().all(|&l| l));
}

#[test]
fn a_tracks_support_depends_on_how_old_its_last_detection_is_in_seconds() {
    // Every view's track of a standing person reports one frame without a detection: 1/7 s
    // old at 7 frames/s (within support_missed_s, the person is placed), 3/7 s at a third of
    // the rate (beyond it: nobody places the person, who is not reported).
    for (fps, placed) in [(RATES[0], true), (RATES[1], false)] {
        let (mut f, views) = fuser_at(fps, FuserConfig::default());
        let at = [(0, GroundPoint::new(1.0, -1.0))];
        for frame in 1..=5 {
            step(&mut f, frame, &scene(&views, &at, frame as u64, |_| 0, 0));
        }
        let out = step(&mut f, 6, &scene(&views, &at, 6, |_| 0, 1));
        assert_eq!(out.tracks.len() == 1, placed, "{fps} frames/s: {:?}", out.stats);
        assert_eq!(out.links.len(), if placed { 3 } else { 0 }, "{fps} frames/s");
    }
}

#[test]
fn the_revision_lag_is_the_same_time_at_both_rates() {
    let c = FuserConfig::default();
    for fps in RATES {
        let mut r = Revision::new(&FuserConfig { fps, ..c.clone() }, 1);
        let out = FrameOutput {
            boxes: vec![Vec::new()],
            ..FrameOutput::default()
        };
        let mut delays = Vec::new();
        for now in 1..=(30.0 * fps) as u32 {
            r.push(now, &out, |w| delays.push((now - w.frame) as f64 / fps));
        }
        assert!(!delays.is_empty());
        for d in delays {
            assert!(
                d >= c.report_lag_s - 1e-9 && d < c.report_lag_s + 1.0 / fps,
                "{fps} frames/s: {d} s"
            );
        }
        assert_eq!(
            r.stats().lag_frames,
            (c.report_lag_s * fps).round() as u32,
            "{fps} frames/s"
        );
    }
}

#[test]
fn the_defaults_at_7_frames_per_second_are_the_frame_counts_they_replace() {
    let c = FuserConfig::default();
    let frames = |n: u32| n as f64 / 7.0;
    // "More than n frames" (a time compared with >): n/7 <= value < (n + 1)/7.
    for (name, value, n) in [
        ("support_missed_s", c.support_missed_s, 1),
        ("end_s", c.end_s, 10),
        ("return_s", c.return_s, 40),
        ("report_unsupported_s", c.report_unsupported_s, 0),
        ("reid_window_s", c.reid_window_s, 60),
        ("reid_memory_s", c.reid_memory_s, 1000),
        ("backfill_s", c.backfill_s, 3),
        ("fill_gap_s", c.fill_gap_s, 6),
        ("duplicate_s", c.duplicate_s, 10),
    ] {
        assert!(
            frames(n) <= value && value < frames(n + 1),
            "{name} = {value}: {n} frames"
        );
    }
    // "At least n frames" (a time from the first frame, compared with >=): (n - 1)/7 < value
    // <= n/7, n counting the frames after the first.
    for (name, value, n) in [
        ("birth_s", c.birth_s, 2),
        ("break_s", c.break_s, 2),
        ("merge_s", c.merge_s, 1),
        ("static_s", c.static_s, 100),
    ] {
        assert!(
            frames(n - 1) < value && value <= frames(n),
            "{name} = {value}: {n} frames"
        );
    }
    // A fragment is "fewer than 15 rows", a row lasting a frame.
    assert!(frames(14) < c.min_track_s && c.min_track_s <= frames(15));
    assert_eq!(fuser::revision::frames_lasting(c.report_lag_s, 7.0), 63);
    // Per-frame factors became rates and time constants that keep, over a frame, what the
    // factor kept ...
    let frame = 1.0 / 7.0;
    for (name, kept, per_frame) in [
        ("ghost_memory_s", kept_share(frame, c.ghost_memory_s), 0.8),
        ("velocity_smoothing_s", kept_share(frame, c.velocity_smoothing_s), 0.5),
        (
            "lost_velocity_decay_per_s",
            c.lost_velocity_decay_per_s.powf(frame),
            0.8,
        ),
    ] {
        assert!((kept - per_frame).abs() < 1e-12, "{name}: {kept}");
    }
    // ... and keep the same over the same time at either rate (3 s: 21 or 7 frames).
    let slow = RATES[1];
    let over_3_s = |fps: f64| kept_share(1.0 / fps, c.ghost_memory_s).powi((3.0 * fps).round() as i32);
    assert!((over_3_s(7.0) - over_3_s(slow)).abs() < 1e-12);
    assert!((over_3_s(slow) - kept_share(3.0, c.ghost_memory_s)).abs() < 1e-12);
    // Speeds were metres per frame.
    assert!((c.lost_gate_growth_mps - 0.1 * 7.0).abs() < 1e-12);
    assert!((c.reid_speed_mps - 0.3 * 7.0).abs() < 1e-12);
    assert!(
        (c.link_gate_at(0.0, frame) - c.link_gate_m).abs() < 1e-12,
        "the 1 m gate at 1/7 s"
    );
}

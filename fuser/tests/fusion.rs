//! The fuser on generated and real cameras: principal axes meet at the person, Eqs. 10-13,
//! the simulator's term, one-view and near-parallel fallbacks, identities across views.

use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use crowdtrack_shared::messages::{Appearance, GroundSample, Particle};
use fuser::intersection::{AxisSet, PairScratch, PairSettings, intersect_views};
use fuser::synthetic::{Cloud, cameras, inputs, person_particles, plain_signature, rng, samples_around};
use fuser::view::ViewGeometry;
use fuser::{Correspondence, FrameSamples, Fuser, FuserConfig, ViewParticles};
use nalgebra::Vector3;
use rand::SeedableRng;

/// Particles of `people` (id, position) in every view where their feet are in the image; view
/// v's track of person i has id `100 * v + i` (view-local ids, as automatic correspondence
/// expects) unless `shared_ids`.
fn scene(
    views: &[ViewGeometry],
    people: &[(u32, GroundPoint)],
    spread_px: f64,
    seed: u64,
    shared_ids: bool,
) -> Vec<Vec<Particle>> {
    let mut r = rng(seed);
    views
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let mut out = Vec::new();
            for (i, g) in people {
                let id = if shared_ids { *i } else { 100 * v as u32 + i };
                person_particles(
                    view,
                    id,
                    g,
                    Cloud {
                        count: 50,
                        spread_px,
                        weight: 0.5,
                    },
                    &mut r,
                    &mut out,
                );
            }
            out
        })
        .collect()
}

fn one_particle(view: &ViewGeometry, g: &GroundPoint, weight: f32) -> Particle {
    let mut out = Vec::new();
    person_particles(
        view,
        1,
        g,
        Cloud {
            count: 1,
            spread_px: 0.0,
            weight,
        },
        &mut rng(1),
        &mut out,
    );
    out[0]
}

/// A fuser with `config` over `n` generated cameras, and their geometry for building scenes.
fn fuser_over(n: usize, config: FuserConfig) -> (Fuser, Vec<ViewGeometry>) {
    let f = Fuser::new(config, cameras(n));
    let views = f.views().to_vec();
    (f, views)
}

#[test]
fn axes_of_two_distorted_views_meet_at_the_person() {
    let mut cams = cameras(2);
    for c in &mut cams {
        c.intrinsic.kappa1 = 4.0e-3; // about PETS View_001's distortion at the image corners
    }
    let views: Vec<ViewGeometry> = cams.into_iter().map(ViewGeometry::new).collect();
    for truth in [
        GroundPoint::new(1.3, -2.1),
        GroundPoint::new(-6.0, 5.5),
        GroundPoint::new(4.0, 6.0),
    ] {
        let a = one_particle(&views[0], &truth, 1.0);
        let b = one_particle(&views[1], &truth, 1.0);
        let la = views[0].axis(a.x as f64, a.y as f64, a.box_h as f64).unwrap();
        let lb = views[1].axis(b.x as f64, b.y as f64, b.box_h as f64).unwrap();
        // The particles hold f32 pixels: the crossing is exact up to that rounding.
        let g = la.intersect(&lb, 5f64.to_radians()).unwrap();
        let exact_pixels = |view: &ViewGeometry| {
            let p = view.project(&truth).unwrap();
            let h = view.person_box(&truth, 1.75, 0.4).unwrap().h;
            view.axis(p.x, p.y, h).unwrap()
        };
        let exact = exact_pixels(&views[0])
            .intersect(&exact_pixels(&views[1]), 5f64.to_radians())
            .unwrap();
        assert!(exact.distance(&truth) < 1e-6, "{exact:?} vs {truth:?}");
        assert!(g.distance(&truth) < 1e-3, "{g:?} vs {truth:?}");
    }
}

#[test]
fn axes_through_the_real_pets_calibrations_meet_at_the_person() {
    let cam = |v: &str| {
        let path = crowdtrack_shared::data_paths::data_file(&format!("pets2009/calibration/{v}.xml")).unwrap();
        ViewGeometry::new(TsaiCamera::from_xml_file(path).unwrap())
    };
    let (v1, v2) = (cam("View_001"), cam("View_002"));
    let truth = GroundPoint::new(2.0, -3.0);
    let axis = |view: &ViewGeometry| {
        let p = view.project(&truth).unwrap();
        view.axis(p.x, p.y, view.person_box(&truth, 1.75, 0.4).unwrap().h)
            .unwrap()
    };
    let g = axis(&v1).intersect(&axis(&v2), 5f64.to_radians()).unwrap();
    assert!(g.distance(&truth) < 1e-6, "{g:?}");
}

#[test]
fn eq_10_weighs_each_crossing_by_the_product_of_its_particles_weights() {
    let views: Vec<ViewGeometry> = cameras(2).into_iter().map(ViewGeometry::new).collect();
    let truth = GroundPoint::new(0.5, 0.5);
    let mut a = AxisSet::default();
    let mut b = AxisSet::default();
    a.fill(&views[0], &[one_particle(&views[0], &truth, 0.5)]);
    b.fill(&views[1], &[one_particle(&views[1], &truth, 0.4)]);
    let mut out = Vec::new();
    let counts = intersect_views(
        &a,
        &b,
        &PairSettings {
            pairs: 4,
            min_angle: 0.1,
            angle_weight: false,
        },
        &mut rand::rngs::StdRng::seed_from_u64(1),
        &mut PairScratch::default(),
        &mut out,
    );
    assert_eq!(counts.intersections, 4);
    assert_eq!(out.len(), 4);
    for p in &out {
        assert!((p.w0 - 0.2).abs() < 1e-7, "w0 = 0.5 x 0.4, got {}", p.w0);
        assert!(GroundPoint::new(p.x, p.y).distance(&truth) < 1e-3);
    }
    // Drawn by weight: a particle of weight 0 is never drawn while another has weight.
    let far = GroundPoint::new(5.0, -5.0);
    a.fill(
        &views[0],
        &[one_particle(&views[0], &truth, 1.0), one_particle(&views[0], &far, 0.0)],
    );
    b.fill(
        &views[1],
        &[one_particle(&views[1], &far, 0.0), one_particle(&views[1], &truth, 0.3)],
    );
    out.clear();
    intersect_views(
        &a,
        &b,
        &PairSettings {
            pairs: 50,
            min_angle: 0.1,
            angle_weight: false,
        },
        &mut rand::rngs::StdRng::seed_from_u64(2),
        &mut PairScratch::default(),
        &mut out,
    );
    assert_eq!(out.len(), 50);
    assert!(
        out.iter()
            .all(|p| (p.w0 - 0.3).abs() < 1e-7 && GroundPoint::new(p.x, p.y).distance(&truth) < 1e-3)
    );
}

/// Two views of one person whose particles scatter (an unsure tracker), and the simulator's
/// samples 0.6 m to the side.
fn unsure_person_with_samples() -> (
    Vec<TsaiCamera>,
    Vec<Vec<Particle>>,
    Vec<GroundSample>,
    GroundPoint,
    GroundPoint,
) {
    let cams = cameras(2);
    let views: Vec<ViewGeometry> = cams.iter().cloned().map(ViewGeometry::new).collect();
    let truth = GroundPoint::new(0.0, 0.0);
    let particles = scene(&views, &[(1, truth)], 12.0, 3, true);
    let q = GroundPoint::new(0.6, 0.0);
    let mut samples = Vec::new();
    samples_around(1, &q, 100, 0.05, &mut rng(4), &mut samples);
    (cams, particles, samples, truth, q)
}

fn fuse_once(
    config: FuserConfig,
    cams: &[TsaiCamera],
    particles: &[Vec<Particle>],
    samples: &[GroundSample],
) -> GroundPoint {
    let mut f = Fuser::new(
        FuserConfig {
            correspondence: Correspondence::Annotations,
            ..config
        },
        cams.to_vec(),
    );
    let out = f.step(
        1,
        &inputs(particles, 50),
        FrameSamples {
            samples,
            per_pedestrian: 100,
        },
    );
    assert_eq!(out.tracks.len(), 1);
    GroundPoint::new(out.tracks[0].x, out.tracks[0].y)
}

#[test]
fn delta_zero_is_the_vision_only_estimate_exactly() {
    let (cams, particles, samples, _, _) = unsure_person_with_samples();
    let with_samples = fuse_once(
        FuserConfig {
            delta: 0.0,
            ..FuserConfig::default()
        },
        &cams,
        &particles,
        &samples,
    );
    let without = fuse_once(FuserConfig::default(), &cams, &particles, &[]);
    assert_eq!(with_samples, without);
}

#[test]
fn the_simulators_samples_pull_the_estimate_towards_them() {
    let (cams, particles, samples, truth, q) = unsure_person_with_samples();
    let vision = fuse_once(FuserConfig::default(), &cams, &particles, &[]);
    assert!(vision.distance(&truth) < 0.3, "{vision:?}");
    let mut last = vision.distance(&q);
    for delta in [2.0 / 23.0, 0.5, 5.0] {
        let g = fuse_once(
            FuserConfig {
                delta,
                ..FuserConfig::default()
            },
            &cams,
            &particles,
            &samples,
        );
        let d = g.distance(&q);
        assert!(d < last - 0.005, "delta {delta}: {d} m from the samples, was {last}");
        last = d;
    }
}

#[test]
fn a_pedestrian_only_one_view_sees_is_placed_by_its_feet() {
    let (mut f, views) = fuser_over(3, FuserConfig::default());
    let truth = GroundPoint::new(-2.0, 3.0);
    let mut particles = scene(&views, &[(1, truth)], 2.0, 5, false);
    particles[1].clear();
    particles[2].clear();
    let mut last = None;
    for frame in 1..=4 {
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        last = out.tracks.first().map(|t| (GroundPoint::new(t.x, t.y), out.stats));
    }
    let (g, stats) = last.expect("born after birth_s");
    assert_eq!((stats.one_view, stats.by_axes), (1, 0));
    assert!(g.distance(&truth) < 0.1, "{g:?}");
}

#[test]
fn near_parallel_axes_are_skipped_counted_and_the_feet_used() {
    // Two cameras on one line through the person: their axes coincide on the ground.
    let truth = GroundPoint::new(0.0, 0.0);
    let cam = |name: &str, d: f64| {
        let centre = Vector3::new(d * 1000.0, 0.0, 8000.0);
        TsaiCamera::looking_along(name.into(), centre, -centre, 768, 576, 600.0).unwrap()
    };
    let cams = vec![cam("near", 12.0), cam("far", 20.0)];
    let views: Vec<ViewGeometry> = cams.iter().cloned().map(ViewGeometry::new).collect();
    let particles = scene(&views, &[(1, truth)], 0.0, 6, true);
    let mut f = Fuser::new(
        FuserConfig {
            correspondence: Correspondence::Annotations,
            ..FuserConfig::default()
        },
        cams,
    );
    let out = f.step(1, &inputs(&particles, 50), FrameSamples::NONE);
    assert_eq!(out.stats.parallel_fallback, 1);
    assert_eq!(out.stats.pairs.intersections, 0);
    assert_eq!(out.stats.pairs.near_parallel, 100, "2N pairs, all skipped");
    let g = GroundPoint::new(out.tracks[0].x, out.tracks[0].y);
    assert!(g.distance(&truth) < 0.05, "{g:?}");
}

/// Ten people walking in three views, each view with its own track ids.
fn walkers(frame: u32) -> Vec<(u32, GroundPoint)> {
    (0..10u32)
        .map(|i| {
            let row = (i / 5) as f64;
            let x = -6.0 + 2.5 * (i % 5) as f64 + 0.12 * frame as f64 * if row == 0.0 { 1.0 } else { -1.0 };
            (i, GroundPoint::new(x, -2.0 + 4.0 * row))
        })
        .collect()
}

#[test]
fn automatic_correspondence_gives_each_person_one_id_across_views() {
    let (mut f, views) = fuser_over(3, FuserConfig::default());
    let mut ids_of = std::collections::BTreeMap::new();
    for frame in 1..=30 {
        let people = walkers(frame);
        let particles = scene(&views, &people, 2.0, frame as u64, false);
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        if frame < 3 {
            continue;
        }
        assert_eq!(out.tracks.len(), 10, "frame {frame}");
        for t in &out.tracks {
            let g = GroundPoint::new(t.x, t.y);
            let (person, d) = people
                .iter()
                .map(|(i, p)| (*i, p.distance(&g)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(d < 0.2, "frame {frame}: pedestrian {} is {d} m from anyone", t.id);
            assert_eq!(
                *ids_of.entry(person).or_insert(t.id),
                t.id,
                "person {person} changed id"
            );
        }
        // Feedback: each view's track of a person gets its own pedestrian's position.
        for (v, fb) in out.feedback.iter().enumerate() {
            assert_eq!(fb.len(), 10, "frame {frame} view {v}");
            for b in fb {
                let person = b.track_id - 100 * v as u32;
                assert_eq!(
                    ids_of[&person],
                    out.tracks.iter().find(|t| t.x == b.x && t.y == b.y).unwrap().id
                );
            }
        }
    }
    assert_eq!(ids_of.len(), 10);
    let totals = f.totals().totals;
    assert_eq!((totals.relinks, totals.merges), (0, 0));
    assert_eq!(totals.births, 10);
}

/// The most frames at the configuration's frame rate that last at most `seconds`.
fn frames_within(config: &FuserConfig, seconds: f64) -> u32 {
    (seconds * config.fps + 1e-6).floor() as u32
}

#[test]
fn a_person_who_leaves_is_no_longer_reported_and_ends() {
    let config = FuserConfig::default();
    let end_frames = frames_within(&config, config.end_s);
    let (mut f, views) = fuser_over(2, config);
    for frame in 1..=40 {
        let mut people = walkers(frame);
        if frame > 10 {
            people.retain(|(i, _)| *i != 3);
        }
        let particles = scene(&views, &people, 2.0, frame as u64, false);
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        if frame > 10 {
            assert_eq!(out.tracks.len(), 9, "frame {frame}");
        }
        if frame > 11 + end_frames {
            assert_eq!(f.pedestrians().len(), 9, "frame {frame}");
        }
    }
    assert_eq!(f.totals().totals.ends, 1);
}

#[test]
fn annotated_ids_are_the_pedestrians_ids() {
    let (mut f, views) = fuser_over(
        3,
        FuserConfig {
            correspondence: Correspondence::Annotations,
            ..FuserConfig::default()
        },
    );
    let people: Vec<(u32, GroundPoint)> = walkers(1).into_iter().map(|(i, g)| (i + 40, g)).collect();
    let out = f.step(
        1,
        &inputs(&scene(&views, &people, 2.0, 9, true), 50),
        FrameSamples::NONE,
    );
    let ids: Vec<u32> = out.tracks.iter().map(|t| t.id).collect();
    assert_eq!(ids, (40..50).collect::<Vec<_>>());
    assert_eq!(out.stats.by_axes, 10);
}

#[test]
fn the_same_inputs_give_the_same_tracks() {
    let run = || {
        let (mut f, views) = fuser_over(3, FuserConfig::default());
        let mut all = Vec::new();
        let mut samples = Vec::new();
        for frame in 1..=15 {
            let particles = scene(&views, &walkers(frame), 6.0, frame as u64, false);
            let out = f.step(
                frame,
                &inputs(&particles, 50),
                FrameSamples {
                    samples: &samples,
                    per_pedestrian: 100,
                },
            );
            all.extend(out.tracks.iter().copied());
            samples.clear();
            for t in &out.tracks {
                samples_around(
                    t.id,
                    &GroundPoint::new(t.x + t.vx / 7.0, t.y + t.vy / 7.0),
                    100,
                    0.1,
                    &mut rng(frame as u64),
                    &mut samples,
                );
            }
        }
        all
    };
    let a = run();
    assert!(a.len() > 100);
    assert_eq!(a, run());
}

#[test]
fn nobody_is_started_or_reported_outside_the_tracked_area() {
    // Only the part of the ground with x < 0 is tracked.
    let (mut f, views) = fuser_over(
        3,
        FuserConfig {
            area: Some([-10.0, -10.0, 0.0, 10.0]),
            ..FuserConfig::default()
        },
    );
    let mut reported = std::collections::BTreeSet::new();
    for frame in 1..=10 {
        let people = walkers(1);
        let particles = scene(&views, &people, 2.0, frame as u64, false);
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        for t in &out.tracks {
            assert!(t.x <= 0.0, "frame {frame}: pedestrian {} at x = {}", t.id, t.x);
            reported.insert(t.id);
        }
    }
    let inside = walkers(1).iter().filter(|(_, g)| g.x <= 0.0).count();
    assert_eq!(reported.len(), inside);
    assert!(inside > 0 && inside < 10);
    assert_eq!(f.pedestrians().len(), inside, "the others were never started");
}

#[test]
fn a_person_lost_for_longer_than_end_s_comes_back_with_their_id() {
    let config = FuserConfig::default();
    let (end, remember) = (
        frames_within(&config, config.end_s),
        frames_within(&config, config.return_s),
    );
    let (mut f, views) = fuser_over(3, config);
    let at = |frame: u32| vec![(0u32, GroundPoint::new(-3.0 + 0.05 * frame as f64, 1.0))];
    let mut first_id = None;
    let gap = end + 5;
    assert!(gap < remember);
    for frame in 1..=40 {
        let hidden = (11..11 + gap).contains(&frame);
        let people = if hidden { Vec::new() } else { at(frame) };
        let mut particles = scene(&views, &people, 2.0, frame as u64, false);
        if frame >= 11 + gap {
            // The view trackers started new tracks for the person: new view-local ids.
            for p in particles.iter_mut().flatten() {
                p.track_id += 50;
            }
        }
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        if let Some(t) = out.tracks.first() {
            assert_eq!(*first_id.get_or_insert(t.id), t.id, "frame {frame}");
        }
    }
    assert!(first_id.is_some());
    let totals = f.totals().totals;
    assert_eq!((totals.births, totals.returns, totals.ends), (1, 1, 1), "{totals:?}");
}

#[test]
fn something_that_never_moves_from_birth_is_hidden_as_clutter_but_a_walker_who_stops_is_not() {
    let (mut f, views) = fuser_over(
        3,
        FuserConfig {
            // 30 frames at 7 frames/s (29/7 < 4.2 <= 30/7 s).
            static_s: 4.2,
            ..FuserConfig::default()
        },
    );
    // Person 0 stands still from the start (a tree the detector fires on); person 1 walks
    // 3 m and then waits where they stopped.
    let people = |frame: u32| {
        let walked = (0.1 * frame.min(30) as f64).min(3.0);
        vec![
            (0u32, GroundPoint::new(-2.0, -2.0)),
            (1u32, GroundPoint::new(-1.0 + walked, 2.0)),
        ]
    };
    let reported_near =
        |out: &fuser::FrameOutput, x: f64, y: f64| out.tracks.iter().any(|t| (t.x - x).hypot(t.y - y) < 0.5);
    let mut hidden_from = None;
    for frame in 1..=80 {
        let particles = scene(&views, &people(frame), 2.0, frame as u64, false);
        let out = f.step(frame, &inputs(&particles, 50), FrameSamples::NONE);
        let still_seen = reported_near(out, -2.0, -2.0);
        if frame > 45 {
            assert!(!still_seen, "frame {frame}: clutter reported");
            let p = people(frame)[1].1;
            assert!(
                reported_near(out, p.x, p.y),
                "frame {frame}: the waiting walker is hidden"
            );
        } else if !still_seen && hidden_from.is_none() && frame > 5 {
            hidden_from = Some(frame);
        }
    }
    let h = hidden_from.expect("clutter hidden");
    assert!((30..=40).contains(&h), "hidden from frame {h}");
    assert!(f.totals().totals.static_clutter > 0);
}

#[test]
fn a_view_track_on_someone_else_is_left_out_where_two_views_agree() {
    let views = fuser_over(3, FuserConfig::default()).1;
    let (truth, elsewhere) = (GroundPoint::new(0.0, 0.0), GroundPoint::new(1.8, 1.2));
    // Views 0 and 1 track person 7 where they stand; view 2's track 7 swapped onto someone else.
    let particles: Vec<Vec<Particle>> = views
        .iter()
        .enumerate()
        .map(|(v, view)| {
            let mut out = Vec::new();
            let at = if v == 2 { &elsewhere } else { &truth };
            let cloud = Cloud {
                count: 50,
                spread_px: 1.0,
                weight: 0.5,
            };
            person_particles(view, 7, at, cloud, &mut rng(v as u64), &mut out);
            out
        })
        .collect();
    let fused = |reject_outliers: bool| {
        let config = FuserConfig {
            correspondence: Correspondence::Annotations,
            reject_outliers,
            ..FuserConfig::default()
        };
        let (mut f, _) = fuser_over(3, config);
        let out = f.step(1, &inputs(&particles, 50), FrameSamples::NONE);
        let t = out.tracks[0];
        (GroundPoint::new(t.x, t.y).distance(&truth), out.stats.outlier_tracks)
    };
    let (kept_error, kept) = fused(false);
    let (left_out_error, left_out) = fused(true);
    assert_eq!((kept, left_out), (0, 1));
    assert!(left_out_error < 0.05, "{left_out_error} m with the outlier left out");
    assert!(
        kept_error > 3.0 * left_out_error.max(0.02),
        "{kept_error} m with it kept"
    );
}

/// The colour signatures of every track in `particles` (one per track), each track's look
/// given by `look(track_id)`.
fn signatures_of(particles: &[Vec<Particle>], look: impl Fn(u32) -> (usize, usize)) -> Vec<Vec<Appearance>> {
    particles
        .iter()
        .map(|view| {
            let mut ids: Vec<u32> = view.iter().map(|p| p.track_id).collect();
            ids.dedup();
            ids.into_iter()
                .map(|track_id| {
                    let (top, legs) = look(track_id);
                    Appearance {
                        track_id,
                        _reserved: 0,
                        signature: plain_signature(top, legs),
                    }
                })
                .collect()
        })
        .collect()
}

/// The fuser's input: each view's particles (50 per tracker) with its tracks' signatures.
fn with_signatures<'a>(particles: &'a [Vec<Particle>], sigs: &'a [Vec<Appearance>]) -> Vec<ViewParticles<'a>> {
    particles
        .iter()
        .zip(sigs)
        .map(|(p, s)| ViewParticles {
            particles: p,
            per_tracker: 50,
            signatures: s,
        })
        .collect()
}

#[test]
fn a_person_back_long_after_leaving_is_recognised_by_their_colours_and_a_stranger_is_not() {
    for (returning_look, recognised) in [((5, 10), true), ((40, 20), false)] {
        let config = FuserConfig::default();
        // Longer than the distance-based return remembers, and back 5 m from where they went.
        let gap = frames_within(&config, config.return_s) + 60;
        let (mut f, views) = fuser_over(3, config);
        let back = 31 + gap;
        let people = |frame: u32| {
            let mut p = vec![(1u32, GroundPoint::new(0.0, -5.0 + 0.02 * frame as f64))];
            if frame <= 30 {
                p.push((0, GroundPoint::new(-3.0 + 0.05 * frame as f64, 1.0)));
            } else if frame >= back {
                p.push((0, GroundPoint::new(2.0 + 0.05 * (frame - back) as f64, -2.5)));
            }
            p
        };
        let (mut first, mut last) = (None, None);
        for frame in 1..=back + 30 {
            let mut particles = scene(&views, &people(frame), 2.0, frame as u64, false);
            for p in particles.iter_mut().flatten() {
                // The view trackers start new tracks for the returning person.
                if frame >= back && p.track_id % 100 == 0 {
                    p.track_id += 50;
                }
            }
            let sigs = signatures_of(&particles, |id| match id % 100 {
                0 => (5, 10),
                50 => returning_look,
                _ => (30, 50),
            });
            let out = f.step(frame, &with_signatures(&particles, &sigs), FrameSamples::NONE);
            let id_near = |x: f64, y: f64| out.tracks.iter().find(|t| (t.x - x).hypot(t.y - y) < 0.5).map(|t| t.id);
            if frame == 30 {
                first = id_near(-1.5, 1.0);
            }
            if frame == back + 30 {
                last = id_near(3.5, -2.5);
            }
        }
        let (first, last) = (
            first.expect("seen before leaving"),
            last.expect("seen after coming back"),
        );
        let totals = f.totals().totals;
        if recognised {
            assert_eq!(first, last, "{totals:?}");
            assert_eq!(totals.reidentified, 1, "{totals:?}");
        } else {
            assert_ne!(first, last, "a stranger took the id: {totals:?}");
            assert_eq!(totals.reidentified, 0, "{totals:?}");
        }
        assert_eq!(totals.returns, 0, "too far and too late for the distance-based return");
    }
}

#[test]
fn a_person_back_where_someone_else_left_is_judged_by_colours_not_taken_for_them() {
    // Two people walk 3 m side by side (farther than static clutter stays) and leave; one comes
    // back soon, where the other was last seen. By position alone the nearest lost pedestrian
    // is the other one.
    for reid in [true, false] {
        let config = FuserConfig {
            reid,
            ..FuserConfig::default()
        };
        let gap = frames_within(&config, config.end_s) + 10;
        assert!(gap < frames_within(&config, config.return_s));
        let (mut f, views) = fuser_over(3, config);
        let back = 31 + gap;
        let people = |frame: u32| {
            let x = -3.0 + 0.1 * frame.min(30) as f64;
            if frame <= 30 {
                vec![(0u32, GroundPoint::new(x, 1.0)), (1, GroundPoint::new(x, 2.5))]
            } else if frame >= back {
                vec![(0, GroundPoint::new(x + 0.1 * (frame - back) as f64, 2.6))]
            } else {
                Vec::new()
            }
        };
        let (mut ids, mut last) = (Vec::new(), None);
        for frame in 1..=back + 30 {
            let mut particles = scene(&views, &people(frame), 2.0, frame as u64, false);
            for p in particles.iter_mut().flatten() {
                if frame >= back {
                    p.track_id += 50;
                }
            }
            let sigs = signatures_of(&particles, |id| match id % 100 {
                0 | 50 => (5, 10),
                _ => (30, 50),
            });
            let out = f.step(frame, &with_signatures(&particles, &sigs), FrameSamples::NONE);
            let id_near = |x: f64, y: f64| out.tracks.iter().find(|t| (t.x - x).hypot(t.y - y) < 0.5).map(|t| t.id);
            if frame == 30 {
                ids = vec![id_near(0.0, 1.0), id_near(0.0, 2.5)];
            }
            if frame == back + 30 {
                last = id_near(3.0, 2.6);
            }
        }
        let (own, other) = (ids[0].expect("person 0 seen"), ids[1].expect("person 1 seen"));
        let last = last.expect("seen after coming back");
        let totals = f.totals().totals;
        if reid {
            assert_eq!(last, own, "{totals:?}");
            assert_eq!((totals.returns, totals.reidentified), (0, 1), "{totals:?}");
        } else {
            // Without colours the position is all there is.
            assert_eq!(last, other, "{totals:?}");
            assert_eq!(totals.returns, 1, "{totals:?}");
        }
    }
}

#[test]
fn something_that_never_moved_comes_back_by_position_even_with_colours() {
    // A post the detectors fire on drops out for longer than end_s and comes back where it
    // was: by position it is the same thing, whatever its colours say (it keeps its birth, so
    // the static-clutter rule goes on judging it).
    let config = FuserConfig::default();
    let gap = frames_within(&config, config.end_s) + 10;
    let (mut f, views) = fuser_over(3, config);
    let post = GroundPoint::new(-2.0, -2.0);
    let mut ids = Vec::new();
    for frame in 1..=60 + gap {
        let hidden = (41..41 + gap).contains(&frame);
        let people = if hidden { Vec::new() } else { vec![(0u32, post)] };
        let mut particles = scene(&views, &people, 2.0, frame as u64, false);
        for p in particles.iter_mut().flatten() {
            if frame >= 41 + gap {
                p.track_id += 50;
            }
        }
        let sigs = signatures_of(&particles, |_| (5, 10));
        f.step(frame, &with_signatures(&particles, &sigs), FrameSamples::NONE);
        ids.extend(f.pedestrians().iter().map(|p| p.id));
    }
    ids.dedup();
    let totals = f.totals().totals;
    assert_eq!(ids.len(), 1, "{ids:?} {totals:?}");
    assert_eq!((totals.returns, totals.reidentified), (1, 0), "{totals:?}");
}

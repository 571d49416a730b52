//! Starting and stopping targets: manual initialisation from annotations, initialisation from
//! chains of unassociated detections, and termination of lost, departed or duplicate targets.

use crowdtrack_shared::annotations::TrackRow;

use super::{FrameTracker, MAX_PREDICTED_S};
use crate::detection::Detection;
use crate::target::Target;

/// An unassociated detection chain that may become a target.
pub(super) struct Candidate {
    last: Detection,
    last_frame: u32,
    first_foot: [f32; 2],
    first_frame: u32,
    hits: u32,
    extended: bool,
}

impl FrameTracker {
    /// Starts a target with a given id at a box (the paper's manual initialisation from
    /// annotations, which gives a person the same id in every view).
    pub fn add_target(&mut self, id: i64, frame: u32, d: &Detection) {
        self.targets.push(Target::new(id, frame, d, [0.0, 0.0], &self.config));
        self.next_id = self.next_id.max(id + 1);
        self.annotated.insert(id);
    }

    /// The paper's manual initialisation over a sequence: of `frame`'s annotated boxes, starts a
    /// target for each id not started before (at its first annotated box).
    pub fn start_annotated(&mut self, frame: u32, rows: &[TrackRow]) {
        for r in rows {
            if let Some(b) = r.bbox
                && !self.annotated.contains(&r.id)
            {
                self.add_target(r.id, frame, &Detection::from_bbox(&b, 1.0));
            }
        }
    }

    /// Notes for each target since when it has overlapped an older one, then stops duplicates
    /// (the younger of two targets overlapping for `duplicate_s`), targets missed too long and
    /// targets whose foot left the image by more than a box height. Returns how many stopped.
    pub(super) fn stop_lost_and_duplicates(&mut self, frame: u32) -> usize {
        let c = &self.config;
        let time = self.time;
        // Duplicates: the younger of two targets overlapping for a while stops.
        for i in 0..self.targets.len() {
            let mut overlapping = false;
            for j in 0..self.targets.len() {
                let older = self.targets[j].born < self.targets[i].born
                    || (self.targets[j].born == self.targets[i].born && j < i);
                if j != i && older && self.targets[i].bbox().iou(&self.targets[j].bbox()) > c.duplicate_iou {
                    overlapping = true;
                    break;
                }
            }
            let t = &mut self.targets[i];
            t.overlap_since = if overlapping {
                Some(t.overlap_since.unwrap_or(frame))
            } else {
                None
            };
        }
        let before = self.targets.len();
        let (w, h) = (self.width, self.height);
        self.targets.retain(|t| {
            let margin = t.height;
            let inside =
                t.estimate.x > -margin && t.estimate.x < w + margin && t.estimate.y > 0.0 && t.estimate.y < h + margin;
            // A target the fuser keeps placing (other views see the person) waits longer.
            let patience = if t.fed_back {
                c.max_missed_fed_back_s
            } else {
                c.max_missed_s
            };
            let duplicate = t
                .overlap_since
                .is_some_and(|since| time.at_least(frame.saturating_sub(since), c.duplicate_s));
            time.within(t.missed_frames, patience) && !duplicate && inside
        });
        for t in &mut self.targets {
            t.fed_back = false;
        }
        before - self.targets.len()
    }

    /// Initialisation from detection chains of unassociated detections: extends each chain by
    /// the best overlapping detection of `frame` no target took, or else by the nearest one of
    /// similar height within the distance a walker covers since the chain's last detection,
    /// starts chains of new ones, drops chains not extended, and starts a target for each chain
    /// spanning `init_span_s` with `init_detections`. Returns how many started.
    pub(super) fn start_from_chains(&mut self, frame: u32) -> usize {
        let c = &self.config;
        let time = self.time;
        let mut started = 0;
        if !c.auto_init {
            self.candidates.clear();
        }
        for cand in self.candidates.iter_mut() {
            cand.extended = false;
        }
        for (k, d) in self.dets.iter().enumerate() {
            if self.taken[k] || !c.auto_init {
                continue;
            }
            // Not a second target on someone already tracked.
            if self.targets.iter().any(|t| t.bbox().iou(d) > 0.5) {
                continue;
            }
            let overlapping = self
                .candidates
                .iter()
                .enumerate()
                .filter(|(_, cd)| !cd.extended)
                .map(|(i, cd)| (cd.last.iou(d), i))
                .filter(|(iou, _)| *iou >= c.init_iou)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, i)| i);
            let best = overlapping.or_else(|| {
                let foot = d.foot();
                self.candidates
                    .iter()
                    .enumerate()
                    .filter(|(_, cd)| !cd.extended && (d.h - cd.last.h).abs() <= c.init_link_height * cd.last.h)
                    .filter_map(|(i, cd)| {
                        let dt = time.seconds(frame.saturating_sub(cd.last_frame)).min(MAX_PREDICTED_S);
                        let reach = (c.init_link_radius + c.init_link_speed_per_s * dt) * cd.last.h;
                        let last = cd.last.foot();
                        let distance = (foot[0] - last[0]).hypot(foot[1] - last[1]);
                        (distance <= reach).then_some((distance, i))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, i)| i)
            });
            match best {
                Some(i) => {
                    let cd = &mut self.candidates[i];
                    cd.last = *d;
                    cd.last_frame = frame;
                    cd.hits += 1;
                    cd.extended = true;
                }
                None => self.candidates.push(Candidate {
                    last: *d,
                    last_frame: frame,
                    first_foot: d.foot(),
                    first_frame: frame,
                    hits: 1,
                    extended: true,
                }),
            }
        }
        self.candidates.retain(|cd| cd.extended);
        let mut k = 0;
        while k < self.candidates.len() {
            let span = frame.saturating_sub(self.candidates[k].first_frame);
            if self.candidates[k].hits >= c.init_detections && time.at_least(span, c.init_span_s) {
                let cd = self.candidates.swap_remove(k);
                let f = cd.last.foot();
                // Pixels per second over the chain's span, skipped frames included.
                let span_s = time.seconds(span);
                let v = if span_s > 0.0 {
                    [(f[0] - cd.first_foot[0]) / span_s, (f[1] - cd.first_foot[1]) / span_s]
                } else {
                    [0.0, 0.0]
                };
                let id = self.next_id;
                self.next_id += 1;
                let mut t = Target::new(id, frame, &cd.last, v, c);
                t.tracked_frames = span;
                self.targets.push(t);
                started += 1;
            } else {
                k += 1;
            }
        }
        started
    }
}

#[cfg(test)]
mod tests {
    use crate::config::TrackerConfig;
    use crate::tracker::FrameTracker;
    use crate::tracker::tests::{person, pets};

    #[test]
    fn a_moving_person_is_started_followed_and_stopped() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
        let mut first_seen = None;
        for f in 1..=45u32 {
            let (x, y) = (100.0 + 4.0 * f as f32, 300.0 + 1.0 * f as f32);
            // Detections until frame 30, then none.
            let dets = if f <= 30 { vec![person(x, y)] } else { vec![] };
            let (out, _) = tr.step(f, &dets, None, None);
            if (4..=30).contains(&f) {
                assert_eq!(out.len(), 1, "frame {f}");
                let b = out[0].bbox;
                let foot = b.foot();
                assert!(
                    (foot[0] - x).abs() < 4.0 && (foot[1] - y).abs() < 4.0,
                    "frame {f}: {foot:?} vs {x},{y}"
                );
                first_seen.get_or_insert(out[0].id);
                assert_eq!(Some(out[0].id), first_seen, "one id throughout");
            }
            if f < 4 {
                assert!(out.is_empty(), "not before {} s", tr.config().init_span_s);
            }
            if f == 31 {
                // Coasting on its velocity, still reported.
                assert_eq!(out.len(), 1, "frame {f}");
                assert!((out[0].bbox.foot()[0] - x).abs() < 10.0);
            }
        }
        assert!(
            tr.targets().is_empty(),
            "stopped after max_missed frames without detections"
        );
    }

    #[test]
    fn manual_initialisation_keeps_the_given_ids_and_starts_nothing_else() {
        let c = TrackerConfig {
            auto_init: false,
            ..TrackerConfig::default()
        };
        let mut tr = FrameTracker::new(c, 768, 576, pets());
        tr.add_target(42, 1, &person(200.0, 300.0));
        for f in 1..=10u32 {
            let dets = [person(200.0 + 3.0 * f as f32, 300.0), person(600.0, 300.0)];
            let (out, _) = tr.step(f, &dets, None, None);
            assert_eq!(out.iter().map(|o| o.id).collect::<Vec<_>>(), vec![42], "frame {f}");
            assert!((out[0].bbox.foot()[0] - (200.0 + 3.0 * f as f32)).abs() < 4.0);
        }
    }

    #[test]
    fn lone_false_alarms_never_become_targets() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
        for f in 1..=20u32 {
            // A detection in a different place every frame.
            let d = person(50.0 + 37.0 * (f % 7) as f32, 200.0 + 53.0 * (f % 5) as f32);
            let (out, _) = tr.step(f, &[d], None, None);
            assert!(out.is_empty(), "frame {f}");
        }
    }

    #[test]
    fn feedback_keeps_an_undetected_target_alive_longer() {
        // At 7 frames/s: 1.5 s is 10 frames, 7.2 s is 50.
        let (short, long) = (10, 50);
        let survives = |fed: bool, frames: u32| {
            let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
            tr.add_target(3, 1, &person(300.0, 300.0));
            tr.step(1, &[person(300.0, 300.0)], None, None);
            for f in 2..2 + frames {
                if fed {
                    assert!(tr.feedback(3, [300.0, 300.0]));
                }
                tr.step(f, &[], None, None);
            }
            !tr.targets().is_empty()
        };
        assert!(survives(false, short), "not stopped after {short} missed frames");
        assert!(!survives(false, short + 1), "stopped after {} missed frames", short + 1);
        assert!(survives(true, short + 5), "fed back, it waits");
        assert!(survives(true, long), "{long} frames");
        assert!(!survives(true, long + 1), "but not forever");
    }
}

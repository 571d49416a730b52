//! One view's tracker: every frame, predict each target, associate detections, weigh and
//! resample particles, then start targets from detection chains and stop lost or duplicate ones.

use crate::association::{AssignScratch, TrackerView, assign, gate, gauss, score};
use crowdtrack_shared::annotations::TrackRow;
use crowdtrack_shared::appearance::{Signature, colour_signature};

use crate::boosting::{BoostingParams, OnlineBoosting, Patch};
use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::observation::{ConfidenceMap, Observation, occlusion_term, weigh};
use crate::target::Target;

/// A reported target in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackOutput {
    pub id: i64,
    /// Box around the estimate (foot point at its bottom centre).
    pub bbox: Detection,
    /// Frames since the last associated detection (0: associated this frame).
    pub missed: u32,
}

/// Particles' classifier patches are taken at positions rounded to this many pixels (a fraction
/// of a classifier grid cell for people 24 pixels wide or more).
const PATCH_QUANTUM_PX: f32 = 2.0;

/// A frame's pixels: packed RGB, row-major.
#[derive(Clone, Copy)]
pub struct Pixels<'a> {
    pub rgb: &'a [u8],
    pub width: usize,
    pub height: usize,
}

impl Pixels<'_> {
    fn patch(&self, b: [f32; 4]) -> Patch {
        Patch::from_rgb(self.rgb, self.width, self.height, b)
    }
}

fn box_of(d: &Detection) -> [f32; 4] {
    [d.x, d.y, d.w, d.h]
}

/// Trains target `t`'s classifier on its box (positive) and background around it: the box
/// shifted by one width to either side and by half its height up, and the boxes of `others`.
fn train_classifier(t: &mut Target, px: &Pixels, others: &[[f32; 4]], c: &TrackerConfig) {
    let b = box_of(&t.bbox());
    let cls = t.classifier.get_or_insert_with(|| {
        OnlineBoosting::new(
            BoostingParams {
                selectors: c.boosting_selectors,
                pool: c.boosting_pool,
            },
            c.seed ^ (t.id as u64).rotate_left(29),
        )
    });
    cls.update(&px.patch(b), true);
    let shifts = [
        [-b[2], 0.0],
        [b[2], 0.0],
        [0.0, -0.5 * b[3]],
        [-1.5 * b[2], 0.0],
        [1.5 * b[2], 0.0],
    ];
    let mut n = 0;
    for o in others {
        if n >= c.classifier_negatives {
            break;
        }
        cls.update(&px.patch(*o), false);
        n += 1;
    }
    for s in shifts.iter().take(c.classifier_negatives.saturating_sub(n)) {
        cls.update(&px.patch([b[0] + s[0], b[1] + s[1], b[2], b[3]]), false);
    }
}

/// An unassociated detection chain that may become a target.
struct Candidate {
    last: Detection,
    first_foot: [f32; 2],
    first_frame: u32,
    hits: u32,
    extended: bool,
}

/// What a frame's step reports besides the tracks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    pub detections: usize,
    pub associated: usize,
    pub started: usize,
    pub stopped: usize,
}

/// The frame tracker of one view.
pub struct FrameTracker {
    config: TrackerConfig,
    targets: Vec<Target>,
    candidates: Vec<Candidate>,
    next_id: i64,
    /// Ids started with [`Self::add_target`] (manual initialisation starts each once).
    annotated: std::collections::HashSet<i64>,
    /// Image size: targets whose foot leaves it by more than a box height stop.
    width: f32,
    height: f32,
    // Per-frame buffers, reused.
    dets: Vec<Detection>,
    scores: Vec<f32>,
    assign_scratch: AssignScratch,
    near: Vec<[f32; 4]>,
    pairs: Vec<(usize, usize)>,
    det_of: Vec<Option<usize>>,
    taken: Vec<bool>,
    associated_feet: Vec<[f32; 2]>,
    weights: Vec<f32>,
    particle_scores: Vec<f32>,
    score_cache: Vec<(i32, i32, f32)>,
    boxes: Vec<[f32; 4]>,
    signatures: Vec<(i64, Signature)>,
    out: Vec<TrackOutput>,
    /// The frame of the last step: targets are predicted over the frames since.
    last_frame: Option<u32>,
}

/// The most frames one prediction spans: after a longer gap (frames skipped under overload) a
/// target is predicted this far and no farther, as constant velocity stops being a guess
/// worth its spread.
pub const MAX_PREDICTED_FRAMES: u32 = 10;

impl FrameTracker {
    pub fn new(config: TrackerConfig, width: u32, height: u32) -> FrameTracker {
        FrameTracker {
            config,
            targets: Vec::new(),
            candidates: Vec::new(),
            next_id: 1,
            annotated: std::collections::HashSet::new(),
            width: width as f32,
            height: height as f32,
            dets: Vec::new(),
            scores: Vec::new(),
            assign_scratch: AssignScratch::default(),
            near: Vec::new(),
            pairs: Vec::new(),
            det_of: Vec::new(),
            taken: Vec::new(),
            associated_feet: Vec::new(),
            weights: Vec::new(),
            particle_scores: Vec::new(),
            score_cache: Vec::new(),
            boxes: Vec::new(),
            signatures: Vec::new(),
            out: Vec::new(),
            last_frame: None,
        }
    }

    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// The live targets (particles and weights of the last update included).
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The last step's colour signatures: (target id, signature of its detection's box) for
    /// each target with a detection that no nearer person covered (needs pixels and
    /// [`TrackerConfig::signatures`]).
    pub fn signatures(&self) -> &[(i64, Signature)] {
        &self.signatures
    }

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

    /// Feedback (the last step of the paper's Section III.C): reweights target `id`'s particles
    /// with a Gaussian around `foot` (the fused ground position projected into this view); the
    /// next prediction resamples them. Returns whether the target exists.
    pub fn feedback(&mut self, id: i64, foot: [f32; 2]) -> bool {
        let sigma_share = self.config.sigma_feedback;
        let Some(t) = self.targets.iter_mut().find(|t| t.id == id) else {
            return false;
        };
        let sigma = sigma_share * t.height;
        t.reweigh(|p| gauss((p.x - foot[0]).hypot(p.y - foot[1]), sigma));
        t.fed_back = true;
        true
    }

    /// One frame: `detections` of this frame, optionally its pixels (for the targets'
    /// classifiers) and the detector's confidence map. Returns the reported targets.
    pub fn step(
        &mut self,
        frame: u32,
        detections: &[Detection],
        pixels: Option<&Pixels>,
        confidence: Option<&dyn ConfidenceMap>,
    ) -> (&[TrackOutput], StepStats) {
        let c = &self.config;
        let frame_pixels = pixels.filter(|_| c.signatures);
        let pixels = pixels.filter(|_| c.classifier);
        self.dets.clear();
        self.dets.extend(
            detections
                .iter()
                .filter(|d| d.score >= c.min_detection_score && d.h > 1.0),
        );
        let mut stats = StepStats {
            detections: self.dets.len(),
            ..StepStats::default()
        };
        // Frames since the last step: 1 unless frames were skipped (a live run under load).
        let dt = self
            .last_frame
            .map_or(1, |last| frame.saturating_sub(last).clamp(1, MAX_PREDICTED_FRAMES)) as f32;
        self.last_frame = Some(frame);
        for t in &mut self.targets {
            t.predict(c, dt);
        }
        // Association (Eqs. 3-4).
        let (nt, nd) = (self.targets.len(), self.dets.len());
        self.scores.clear();
        for t in &self.targets {
            let view = TrackerView {
                foot: [t.estimate.x, t.estimate.y],
                velocity: [t.estimate.u, t.estimate.v],
                height: t.height,
                particles: &t.particles,
            };
            for d in &self.dets {
                let g = gate(&view, d, c);
                // c_tr(d): only for pairs the gate lets through (the classifier is the dear part).
                let cls = match (&t.classifier, pixels) {
                    (Some(cl), Some(px)) if g > 1e-3 => cl.score(&px.patch(box_of(d))),
                    _ => 0.0,
                };
                self.scores.push(score(&view, d, g, cls, c));
            }
        }
        assign(&self.scores, nt, nd, c, &mut self.assign_scratch, &mut self.pairs);
        self.det_of.clear();
        self.det_of.resize(nt, None);
        self.taken.clear();
        self.taken.resize(nd, false);
        for &(t, d) in &self.pairs {
            self.det_of[t] = Some(d);
            self.taken[d] = true;
        }
        stats.associated = self.pairs.len();
        self.associated_feet.clear();
        for (t, d) in self.det_of.iter().enumerate() {
            if d.is_some() {
                self.associated_feet
                    .push([self.targets[t].estimate.x, self.targets[t].estimate.y]);
            }
        }
        // Observation (Eqs. 5-6), estimate, resampling.
        for (k, t) in self.targets.iter_mut().enumerate() {
            let det = self.det_of[k].map(|d| self.dets[d]);
            let foot = [t.estimate.x, t.estimate.y];
            let scored = match (&t.classifier, pixels) {
                (Some(cl), Some(px)) => {
                    // Particles within a quantum of each other stand for the same patch once
                    // it is resampled to the classifier's grid: score each position once.
                    self.particle_scores.clear();
                    self.score_cache.clear();
                    let (w, h) = (t.width, t.height);
                    let q = PATCH_QUANTUM_PX;
                    for p in &t.particles {
                        let key = ((p.x / q).round() as i32, (p.y / q).round() as i32);
                        let s = match self.score_cache.iter().find(|e| (e.0, e.1) == key) {
                            Some(e) => e.2,
                            None => {
                                let (x, y) = (key.0 as f32 * q, key.1 as f32 * q);
                                let s = cl.score(&px.patch([x - w / 2.0, y - h, w, h]));
                                self.score_cache.push((key.0, key.1, s));
                                s
                            }
                        };
                        self.particle_scores.push(s);
                    }
                    true
                }
                _ => false,
            };
            let obs = Observation {
                detection: det.map(|d| d.foot()),
                occlusion: occlusion_term(foot, det.is_some(), &self.associated_feet, c.sigma_particle * t.height),
                confidence,
                classifier: scored.then_some(self.particle_scores.as_slice()),
            };
            weigh(&t.particles, &obs, t.height, c, &mut self.weights);
            std::mem::swap(&mut t.weights, &mut self.weights);
            t.update();
            match det {
                Some(d) => t.associated(&d),
                None => t.missed += 1,
            }
        }
        self.signatures.clear();
        if let Some(px) = frame_pixels {
            collect_signatures(c, &self.targets, &self.dets, &self.det_of, px, &mut self.signatures);
        }
        // Classifier updates: associated targets learn their new box against the background.
        if let Some(px) = pixels {
            self.boxes.clear();
            self.boxes.extend(self.targets.iter().map(|t| box_of(&t.bbox())));
            for (k, t) in self.targets.iter_mut().enumerate() {
                if self.det_of[k].is_some() || t.classifier.is_none() {
                    let me = self.boxes[k];
                    self.near.clear();
                    self.near.extend(
                        self.boxes
                            .iter()
                            .enumerate()
                            .filter(|&(j, o)| {
                                j != k && (o[0] - me[0]).abs() < 2.0 * me[2] && (o[1] - me[1]).abs() < me[3]
                            })
                            .map(|(_, o)| *o),
                    );
                    train_classifier(t, px, &self.near, c);
                }
            }
        }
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
            t.overlapping = if overlapping { t.overlapping + 1 } else { 0 };
        }
        let before = self.targets.len();
        let (w, h) = (self.width, self.height);
        self.targets.retain(|t| {
            let margin = t.height;
            let inside =
                t.estimate.x > -margin && t.estimate.x < w + margin && t.estimate.y > 0.0 && t.estimate.y < h + margin;
            // A target the fuser keeps placing (other views see the person) waits longer.
            let patience = if t.fed_back {
                c.max_missed_fed_back
            } else {
                c.max_missed
            };
            t.missed <= patience && t.overlapping < c.duplicate_frames && inside
        });
        for t in &mut self.targets {
            t.fed_back = false;
        }
        stats.stopped = before - self.targets.len();
        // Initialisation from detection chains of unassociated detections.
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
            let best = self
                .candidates
                .iter_mut()
                .filter(|cd| !cd.extended)
                .map(|cd| (cd.last.iou(d), cd))
                .filter(|(iou, _)| *iou >= c.init_iou)
                .max_by(|a, b| a.0.total_cmp(&b.0));
            match best {
                Some((_, cd)) => {
                    cd.last = *d;
                    cd.hits += 1;
                    cd.extended = true;
                }
                None => self.candidates.push(Candidate {
                    last: *d,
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
            if self.candidates[k].hits >= c.init_frames {
                let cd = self.candidates.swap_remove(k);
                let f = cd.last.foot();
                // Per frame, also across skipped frames.
                let n = frame.saturating_sub(cd.first_frame).max(1) as f32;
                let v = [(f[0] - cd.first_foot[0]) / n, (f[1] - cd.first_foot[1]) / n];
                let id = self.next_id;
                self.next_id += 1;
                let mut t = Target::new(id, frame, &cd.last, v, c);
                t.tracked = cd.hits;
                self.targets.push(t);
                stats.started += 1;
            } else {
                k += 1;
            }
        }
        self.out.clear();
        for t in &self.targets {
            if t.missed <= c.report_missed {
                self.out.push(TrackOutput {
                    id: t.id,
                    bbox: t.bbox(),
                    missed: t.missed,
                });
            }
        }
        (&self.out, stats)
    }
}

/// Signatures of the associated targets' detections that no nearer person covers (a box whose
/// foot is lower in the image stands in front).
fn collect_signatures(
    c: &TrackerConfig,
    targets: &[Target],
    dets: &[Detection],
    det_of: &[Option<usize>],
    px: &Pixels,
    out: &mut Vec<(i64, Signature)>,
) {
    for (k, t) in targets.iter().enumerate() {
        let Some(d) = det_of[k].map(|d| dets[d]) else {
            continue;
        };
        let foot = d.y + d.h;
        let area = d.w * d.h;
        let covered = |o: &[f32; 4]| o[1] + o[3] > foot && overlap_area(&box_of(&d), o) > c.signature_cover * area;
        let in_front = dets
            .iter()
            .enumerate()
            .any(|(j, o)| Some(j) != det_of[k] && covered(&box_of(o)))
            || targets
                .iter()
                .enumerate()
                .any(|(j, o)| j != k && covered(&box_of(&o.bbox())));
        if in_front {
            continue;
        }
        if let Some(s) = colour_signature(px.rgb, px.width, px.height, box_of(&d)) {
            out.push((t.id, s));
        }
    }
}

/// Area shared by boxes (x, y, w, h).
fn overlap_area(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = (a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0]);
    let h = (a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1]);
    w.max(0.0) * h.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn person(x: f32, y: f32) -> Detection {
        Detection {
            x: x - 15.0,
            y: y - 80.0,
            w: 30.0,
            h: 80.0,
            score: 1.0,
        }
    }

    #[test]
    fn a_moving_person_is_started_followed_and_stopped() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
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
                assert!(out.is_empty(), "not before {} frames", tr.config().init_frames);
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
    fn a_prediction_spans_the_frames_skipped_since_the_last_step() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
        let at = |f: u32| (100.0 + 8.0 * f as f32, 300.0);
        for f in 1..=9u32 {
            let (x, y) = at(f);
            tr.step(f, &[person(x, y)], None, None);
        }
        // Frames 10 and 11 skipped; frame 12 stepped without a detection: the target coasts
        // three frames on its velocity, not one (which would leave it 16 px behind).
        let (out, _) = tr.step(12, &[], None, None);
        assert_eq!(out.len(), 1);
        let foot = out[0].bbox.foot();
        let (x, y) = at(12);
        // Along the motion within 6 px; across it the filter's own velocity error shows.
        assert!(
            (foot[0] - x).abs() < 6.0 && (foot[1] - y).abs() < 10.0,
            "{foot:?} vs {x},{y}"
        );
        // Gaps longer than MAX_PREDICTED_FRAMES are predicted that far only.
        let before = tr.targets()[0].estimate;
        tr.step(12 + 100, &[], None, None);
        let after = tr.targets()[0].estimate;
        assert!(
            (after.x - before.x).abs() < before.u.abs() * (MAX_PREDICTED_FRAMES as f32 + 3.0),
            "{before:?} -> {after:?}"
        );
    }

    #[test]
    fn signatures_come_from_associated_people_no_one_nearer_covers() {
        let (w, h) = (768usize, 576usize);
        let mut rgb = vec![90u8; w * h * 3];
        let mut paint = |d: &Detection, top: [u8; 3], legs: [u8; 3]| {
            for y in d.y as usize..(d.y + d.h) as usize {
                for x in d.x as usize..(d.x + d.w) as usize {
                    let c = if (y as f32) < d.y + 0.53 * d.h { top } else { legs };
                    rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
                }
            }
        };
        // Person 1 stands behind person 2 (whose feet are lower in the image); person 3 alone.
        let (behind, front, alone) = (person(200.0, 300.0), person(210.0, 315.0), person(500.0, 300.0));
        paint(&behind, [200, 30, 30], [20, 20, 90]);
        paint(&front, [30, 180, 40], [60, 60, 60]);
        paint(&alone, [220, 200, 40], [20, 20, 90]);
        let c = TrackerConfig {
            auto_init: false,
            ..TrackerConfig::default()
        };
        let mut tr = FrameTracker::new(c, w as u32, h as u32);
        for (id, d) in [(1, behind), (2, front), (3, alone)] {
            tr.add_target(id, 1, &d);
        }
        let px = Pixels {
            rgb: &rgb,
            width: w,
            height: h,
        };
        tr.step(1, &[behind, front, alone], Some(&px), None);
        let ids: Vec<i64> = tr.signatures().iter().map(|s| s.0).collect();
        assert_eq!(ids, vec![2, 3], "the covered person has no signature");
        let own = colour_signature(&rgb, w, h, box_of(&alone)).unwrap();
        let sent = tr.signatures()[1].1;
        assert!(crowdtrack_shared::appearance::similarity(&own, &sent) > 0.999);
        // Without detections nobody is observed.
        tr.step(2, &[], Some(&px), None);
        assert!(tr.signatures().is_empty());
    }

    #[test]
    fn manual_initialisation_keeps_the_given_ids_and_starts_nothing_else() {
        let c = TrackerConfig {
            auto_init: false,
            ..TrackerConfig::default()
        };
        let mut tr = FrameTracker::new(c, 768, 576);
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
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
        for f in 1..=20u32 {
            // A detection in a different place every frame.
            let d = person(50.0 + 37.0 * (f % 7) as f32, 200.0 + 53.0 * (f % 5) as f32);
            let (out, _) = tr.step(f, &[d], None, None);
            assert!(out.is_empty(), "frame {f}");
        }
    }

    #[test]
    fn feedback_pulls_particles_towards_the_fed_position() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
        tr.add_target(7, 1, &person(300.0, 300.0));
        tr.step(1, &[person(300.0, 300.0)], None, None);
        let mean_x = |tr: &FrameTracker| {
            let t = &tr.targets()[0];
            t.particles.iter().map(|p| p.x).sum::<f32>() / t.particles.len() as f32
        };
        let before = tr.targets()[0].estimate.x;
        assert!(tr.feedback(7, [before + 6.0, 300.0]));
        let after = tr.targets()[0].estimate.x;
        assert!(after - before > 1.0 && after < before + 6.0, "{before} -> {after}");
        // The next prediction resamples around the pulled estimate.
        tr.step(2, &[], None, None);
        assert!(mean_x(&tr) - before > 1.0, "{} vs {before}", mean_x(&tr));
        assert!(!tr.feedback(8, [0.0, 0.0]));
    }

    #[test]
    fn feedback_keeps_an_undetected_target_alive_longer() {
        let c = TrackerConfig::default();
        let (short, long) = (c.max_missed, c.max_missed_fed_back);
        let survives = |fed: bool, frames: u32| {
            let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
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
        assert!(!survives(false, short + 1), "stopped after {short} missed frames");
        assert!(survives(true, short + 5), "fed back, it waits");
        assert!(!survives(true, long + 1), "but not forever");
    }

    #[test]
    fn the_same_seed_gives_the_same_tracks() {
        let run = || {
            let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576);
            let mut all = Vec::new();
            for f in 1..=15u32 {
                let dets = [
                    person(100.0 + 5.0 * f as f32, 300.0),
                    person(500.0, 200.0 + 3.0 * f as f32),
                ];
                all.extend(tr.step(f, &dets, None, None).0.iter().copied());
            }
            all
        };
        let a = run();
        assert!(a.len() > 20);
        assert_eq!(a, run());
    }
}

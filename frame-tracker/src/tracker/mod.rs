//! One view's tracker: every frame, predict each target, associate detections, weigh and
//! resample particles, then start targets from detection chains and stop lost or duplicate ones.
//!
//! This module holds the tracker and its step (prediction, association, observation) and the
//! feedback of fused positions; its submodules hold the frame's pixels, the targets'
//! classifiers, the colour signatures, and the starting and stopping of targets.

mod classifiers;
mod lifecycle;
mod pixels;
#[cfg(test)]
mod rates;
mod signatures;

use crowdtrack_shared::appearance::Signature;

use crate::association::{AssignScratch, TrackerView, assign, gate, gauss, score};
use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::observation::{ConfidenceMap, Observation, occlusion_term, weigh};
use crate::target::Target;
use crate::time::TimeBase;
use classifiers::score_particles;
use lifecycle::Candidate;
pub use pixels::Pixels;
use pixels::box_of;
use signatures::collect_signatures;

/// A reported target in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackOutput {
    /// The target's id.
    pub id: i64,
    /// Box around the estimate (foot point at its bottom centre).
    pub bbox: Detection,
    /// Frames since the last associated detection (0: associated this frame; the
    /// frame-number difference, so skipped frames count).
    pub missed: u32,
}

/// What a frame's step reports besides the tracks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Detections the step kept (by score and height).
    pub detections: usize,
    /// Detections associated to a target.
    pub associated: usize,
    /// Targets started from detection chains.
    pub started: usize,
    /// Targets stopped (lost, out of the image or duplicates).
    pub stopped: usize,
}

/// The frame tracker of one view.
pub struct FrameTracker {
    config: TrackerConfig,
    /// The sequence's frame rate: frame numbers to seconds.
    time: TimeBase,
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
    /// The frame of the last step: targets are predicted over the time since.
    last_frame: Option<u32>,
    /// This step's frames since the last step (1 on the first step) ...
    step_frames: u32,
    /// ... and the seconds its prediction spans (at most [`MAX_PREDICTED_S`]).
    step_s: f32,
}

/// The most seconds one prediction spans: after a longer gap (frames skipped under overload,
/// or missing) a target is predicted this far and no farther, as constant velocity stops being
/// a guess worth its spread. 1.5 s: as long as an unfed target coasts before it stops
/// (`max_missed_s`), about the old 10 frames at 7 frames/s.
pub const MAX_PREDICTED_S: f32 = 1.5;

impl FrameTracker {
    /// A tracker without targets for a view of `width` x `height` pixels of a sequence with
    /// time base `time` (its frame rate).
    pub fn new(config: TrackerConfig, width: u32, height: u32, time: TimeBase) -> FrameTracker {
        FrameTracker {
            config,
            time,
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
            step_frames: 1,
            step_s: 0.0,
        }
    }

    /// The sequence's time base.
    pub fn time(&self) -> &TimeBase {
        &self.time
    }

    /// The parameters it tracks with.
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
    /// classifiers) and the detector's confidence map. Targets are predicted over the time
    /// since the last step, `(frame - last_frame) / fps` seconds (one frame period on the first
    /// step). Returns the reported targets.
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
        // Frames since the last step: 1 unless frames were skipped (a live run under load) or
        // are missing.
        self.step_frames = self.last_frame.map_or(1, |last| frame.saturating_sub(last).max(1));
        self.step_s = self.time.seconds(self.step_frames).min(MAX_PREDICTED_S);
        self.last_frame = Some(frame);
        for t in &mut self.targets {
            t.predict(c, &self.time, self.step_s);
        }
        stats.associated = self.associate(pixels);
        self.observe(pixels, confidence);
        self.signatures.clear();
        if let Some(px) = frame_pixels {
            collect_signatures(
                &self.config,
                &self.targets,
                &self.dets,
                &self.det_of,
                px,
                &mut self.signatures,
            );
        }
        if let Some(px) = pixels {
            self.train_classifiers(px);
        }
        stats.stopped = self.stop_lost_and_duplicates(frame);
        stats.started = self.start_from_chains(frame);
        let c = &self.config;
        self.out.clear();
        for t in &self.targets {
            if self.time.within(t.missed_frames, c.report_missed_s) {
                self.out.push(TrackOutput {
                    id: t.id,
                    bbox: t.bbox(),
                    missed: t.missed_frames,
                });
            }
        }
        (&self.out, stats)
    }

    /// Association (Eqs. 3-4): scores every target against every detection, assigns, and
    /// notes which detection each target took, which detections are taken and the feet of the
    /// associated targets. Returns the number of associated pairs.
    fn associate(&mut self, pixels: Option<&Pixels>) -> usize {
        let c = &self.config;
        let (nt, nd) = (self.targets.len(), self.dets.len());
        self.scores.clear();
        for t in &self.targets {
            let view = TrackerView {
                foot: [t.estimate.x, t.estimate.y],
                velocity: [t.estimate.u, t.estimate.v],
                height: t.height,
                particles: &t.particles,
                elapsed_s: self.step_s,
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
        let associated = self.pairs.len();
        self.associated_feet.clear();
        for (t, d) in self.det_of.iter().enumerate() {
            if d.is_some() {
                self.associated_feet
                    .push([self.targets[t].estimate.x, self.targets[t].estimate.y]);
            }
        }
        associated
    }

    /// Observation (Eqs. 5-6), estimate, resampling: weighs each target's particles by its
    /// associated detection, the occlusion term, the confidence map and its classifier, updates
    /// its estimate and counts it associated or missed over this step's frames.
    fn observe(&mut self, pixels: Option<&Pixels>, confidence: Option<&dyn ConfidenceMap>) {
        let c = &self.config;
        for (k, t) in self.targets.iter_mut().enumerate() {
            let det = self.det_of[k].map(|d| self.dets[d]);
            let foot = [t.estimate.x, t.estimate.y];
            let scored = match (&t.classifier, pixels) {
                (Some(cl), Some(px)) => {
                    score_particles(cl, px, t, &mut self.score_cache, &mut self.particle_scores);
                    true
                }
                _ => false,
            };
            let obs = Observation {
                detection: det.map(|d| d.foot()),
                occlusion: occlusion_term(foot, det.is_some(), &self.associated_feet, c.sigma_occlusion * t.height),
                confidence,
                classifier: scored.then_some(self.particle_scores.as_slice()),
            };
            weigh(&t.particles, &obs, t.height, c, &mut self.weights);
            std::mem::swap(&mut t.weights, &mut self.weights);
            t.update();
            match det {
                Some(d) => t.associated(&d, self.step_frames, c),
                None => t.not_associated(self.step_frames),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A standing person's box, foot point at (x, y).
    pub(super) fn person(x: f32, y: f32) -> Detection {
        Detection {
            x: x - 15.0,
            y: y - 80.0,
            w: 30.0,
            h: 80.0,
            score: 1.0,
        }
    }

    /// PETS 2009's frame rate.
    pub(super) fn pets() -> TimeBase {
        TimeBase::new(7.0).unwrap()
    }

    #[test]
    fn a_prediction_spans_the_frames_skipped_since_the_last_step() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
        let at = |f: u32| (100.0 + 8.0 * f as f32, 300.0);
        for f in 1..=9u32 {
            let (x, y) = at(f);
            tr.step(f, &[person(x, y)], None, None);
        }
        // Frames 10 and 11 skipped; frame 12 stepped without a detection: the target coasts
        // three frames (3/7 s) on its velocity, not one (which would leave it 16 px behind).
        // Its last detection is 3 frames old: tracked, not reported.
        let (out, _) = tr.step(12, &[], None, None);
        assert!(out.is_empty());
        assert_eq!(tr.targets().len(), 1);
        assert_eq!(tr.targets()[0].missed_frames, 3);
        let foot = tr.targets()[0].bbox().foot();
        let (x, y) = at(12);
        // Along the motion within 6 px; across it the filter's own velocity error shows.
        assert!(
            (foot[0] - x).abs() < 6.0 && (foot[1] - y).abs() < 10.0,
            "{foot:?} vs {x},{y}"
        );
        // The velocity is in pixels per second: 8 px per frame at 7 frames/s.
        let u = tr.targets()[0].estimate.u;
        assert!((u - 56.0).abs() < 12.0, "{u}");
        // Gaps longer than MAX_PREDICTED_S are predicted that far only (30 frames: 4.3 s; fed
        // back where it is, so that it waits for 7.2 s).
        let before = tr.targets()[0].estimate;
        assert!(tr.feedback(tr.targets()[0].id, [before.x, before.y]));
        tr.step(12 + 30, &[], None, None);
        let after = tr.targets()[0].estimate;
        assert!(
            (after.x - before.x).abs() < before.u.abs() * (MAX_PREDICTED_S + 0.4),
            "{before:?} -> {after:?}"
        );
        assert!((after.x - before.x).abs() > before.u.abs() * (MAX_PREDICTED_S - 0.4));
        // The missed frames count the gap; unfed, 4.7 s without a detection stop it.
        assert_eq!(tr.targets()[0].missed_frames, 33);
        tr.step(43, &[], None, None);
        assert!(tr.targets().is_empty());
    }

    #[test]
    fn feedback_pulls_particles_towards_the_fed_position() {
        let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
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
    fn the_same_seed_gives_the_same_tracks() {
        let run = || {
            let mut tr = FrameTracker::new(TrackerConfig::default(), 768, 576, pets());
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

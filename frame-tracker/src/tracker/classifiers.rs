//! The targets' online boosting classifiers at work on a frame's pixels: each particle's
//! classifier score, and training every associated target on its box against the background.

use super::FrameTracker;
use super::pixels::{Pixels, box_of};
use crate::boosting::{BoostingParams, OnlineBoosting};
use crate::config::TrackerConfig;
use crate::target::Target;

/// Particles' classifier patches are taken at positions rounded to this many pixels (a fraction
/// of a classifier grid cell for people 24 pixels wide or more).
const PATCH_QUANTUM_PX: f32 = 2.0;

/// Classifier `cl`'s score of each of target `t`'s particles, in particle order, into `scores`.
/// Particles within a quantum of each other stand for the same patch once it is resampled to
/// the classifier's grid: each rounded position is scored once (`cache` holds those scores).
pub(super) fn score_particles(
    cl: &OnlineBoosting,
    px: &Pixels,
    t: &Target,
    cache: &mut Vec<(i32, i32, f32)>,
    scores: &mut Vec<f32>,
) {
    scores.clear();
    cache.clear();
    let (w, h) = (t.width, t.height);
    let q = PATCH_QUANTUM_PX;
    for p in &t.particles {
        let key = ((p.x / q).round() as i32, (p.y / q).round() as i32);
        let s = match cache.iter().find(|e| (e.0, e.1) == key) {
            Some(e) => e.2,
            None => {
                let (x, y) = (key.0 as f32 * q, key.1 as f32 * q);
                let s = cl.score(&px.patch([x - w / 2.0, y - h, w, h]));
                cache.push((key.0, key.1, s));
                s
            }
        };
        scores.push(s);
    }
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

impl FrameTracker {
    /// Classifier updates: associated targets (and targets without a classifier yet) learn
    /// their new box against the background, the boxes of targets near them included.
    pub(super) fn train_classifiers(&mut self, px: &Pixels) {
        let c = &self.config;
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
                        .filter(|&(j, o)| j != k && (o[0] - me[0]).abs() < 2.0 * me[2] && (o[1] - me[1]).abs() < me[3])
                        .map(|(_, o)| *o),
                );
                train_classifier(t, px, &self.near, c);
            }
        }
    }
}

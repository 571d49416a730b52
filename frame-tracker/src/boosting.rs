//! The online boosting classifier of Grabner and Bischof (CVPR 2006), one per target: selectors
//! each choose, among a shared pool of weak classifiers on Haar-like and colour features, the
//! one with the lowest estimated error; every update passes a sample with importance lambda
//! through the selectors in turn (AdaBoost's reweighting, online), and each selector replaces
//! its worst weak classifier by a fresh random one. Patches are resampled to a fixed grid so
//! features cost the same at every scale.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Side of the grid a patch is resampled to: width x height cells.
pub const GRID_W: usize = 12;
pub const GRID_H: usize = 24;

const INTEGRAL_LEN: usize = (GRID_W + 1) * (GRID_H + 1);

/// A patch resampled to the grid, with per-channel integral images for O(1) rectangle sums
/// (fixed size: no allocation per patch).
pub struct Patch {
    /// (GRID_W + 1) x (GRID_H + 1) integrals of R, G and B, row-major (grey is their mean, so
    /// its rectangle sums follow from theirs).
    integral: [[f32; INTEGRAL_LEN]; 3],
}

impl Patch {
    /// Samples box (x, y, w, h) of an RGB image (nearest pixel per grid cell centre; outside
    /// the image: the nearest edge pixel).
    pub fn from_rgb(rgb: &[u8], width: usize, height: usize, b: [f32; 4]) -> Patch {
        const S: usize = GRID_W + 1;
        let mut integral = [[0.0f32; INTEGRAL_LEN]; 3];
        // Source columns of the grid's cells, once per patch.
        let mut cols = [0usize; GRID_W];
        for (gx, c) in cols.iter_mut().enumerate() {
            *c = 3 * (b[0] + (gx as f32 + 0.5) * b[2] / GRID_W as f32).clamp(0.0, width as f32 - 1.0) as usize;
        }
        const K: f32 = 1.0 / 255.0;
        for gy in 0..GRID_H {
            let sy = (b[1] + (gy as f32 + 0.5) * b[3] / GRID_H as f32).clamp(0.0, height as f32 - 1.0) as usize;
            let row_px = &rgb[sy * width * 3..(sy + 1) * width * 3];
            let mut acc = [0.0f32; 3];
            let (above, here) = (gy * S, (gy + 1) * S);
            for (gx, &c) in cols.iter().enumerate() {
                let p = &row_px[c..c + 3];
                for ch in 0..3 {
                    acc[ch] += p[ch] as f32 * K;
                    integral[ch][here + gx + 1] = integral[ch][above + gx + 1] + acc[ch];
                }
            }
        }
        Patch { integral }
    }

    /// Mean of channel `c` (0-2: R, G, B; 3: grey) over grid cells [x0, x1) x [y0, y1).
    fn mean(&self, c: usize, r: [u8; 4]) -> f32 {
        let s = GRID_W + 1;
        let (x0, y0, x1, y1) = (r[0] as usize, r[1] as usize, r[2] as usize, r[3] as usize);
        let sum = |i: &[f32; INTEGRAL_LEN]| i[y1 * s + x1] - i[y0 * s + x1] - i[y1 * s + x0] + i[y0 * s + x0];
        let total = if c == 3 {
            (sum(&self.integral[0]) + sum(&self.integral[1]) + sum(&self.integral[2])) / 3.0
        } else {
            sum(&self.integral[c])
        };
        total / ((x1 - x0) * (y1 - y0)) as f32
    }
}

/// A feature of a patch.
#[derive(Clone, Copy, Debug)]
enum Feature {
    /// Haar-like: grey mean of one rectangle minus another's (edges, lines, centre-surround).
    Haar { a: [u8; 4], b: [u8; 4] },
    /// Colour: mean of one channel over a rectangle, relative to the rectangle's grey mean
    /// (chromaticity, robust to brightness).
    Colour { channel: u8, r: [u8; 4] },
}

impl Feature {
    fn random(rng: &mut StdRng) -> Feature {
        let rect = |rng: &mut StdRng| {
            let (w, h) = (rng.random_range(2..=GRID_W / 2), rng.random_range(2..=GRID_H / 2));
            let (x, y) = (rng.random_range(0..=GRID_W - w), rng.random_range(0..=GRID_H - h));
            [x as u8, y as u8, (x + w) as u8, (y + h) as u8]
        };
        if rng.random_bool(0.5) {
            // Two rectangles anywhere in the patch: edge, line and centre-surround contrasts.
            Feature::Haar {
                a: rect(rng),
                b: rect(rng),
            }
        } else {
            Feature::Colour {
                channel: rng.random_range(0..3u8),
                r: rect(rng),
            }
        }
    }

    fn value(&self, p: &Patch) -> f32 {
        match *self {
            Feature::Haar { a, b } => p.mean(3, a) - p.mean(3, b),
            Feature::Colour { channel, r } => p.mean(channel as usize, r) - p.mean(3, r),
        }
    }
}

/// A weak classifier: one feature, a Gaussian per class estimated online (Kalman-style running
/// mean and variance), decision by the nearer class mean in units of its deviation.
#[derive(Clone, Copy, Debug)]
struct Weak {
    feature: Feature,
    mean: [f32; 2],
    var: [f32; 2],
    seen: [u32; 2],
}

impl Weak {
    fn new(feature: Feature) -> Weak {
        Weak {
            feature,
            mean: [0.0; 2],
            var: [0.01; 2],
            seen: [0; 2],
        }
    }

    /// +1 (target) or -1 (background).
    fn classify(&self, v: f32) -> f32 {
        if self.seen[0] == 0 || self.seen[1] == 0 {
            return 0.0;
        }
        let d = |k: usize| (v - self.mean[k]).abs() / self.var[k].sqrt().max(1e-3);
        if d(1) <= d(0) { 1.0 } else { -1.0 }
    }

    fn learn(&mut self, v: f32, positive: bool) {
        let k = positive as usize;
        self.seen[k] += 1;
        // Running estimates that forget slowly (appearance changes): the gain never drops
        // below 1/20.
        let gain = (1.0 / self.seen[k] as f32).max(0.05);
        let delta = v - self.mean[k];
        self.mean[k] += gain * delta;
        self.var[k] = ((1.0 - gain) * (self.var[k] + gain * delta * delta)).max(1e-4);
    }
}

/// Classifier sizes (Grabner and Bischof use 50 selectors over a pool of 250 features; the
/// tracker's defaults are in its config).
#[derive(Clone, Copy, Debug)]
pub struct BoostingParams {
    pub selectors: usize,
    pub pool: usize,
}

impl Default for BoostingParams {
    fn default() -> Self {
        BoostingParams {
            selectors: 50,
            pool: 250,
        }
    }
}

/// One selector: its own error estimate of every weak classifier of the pool (importance
/// weighted counts of right and wrong answers), the one it chose and its vote weight.
#[derive(Clone)]
struct Selector {
    correct: Vec<f32>,
    wrong: Vec<f32>,
    chosen: usize,
    alpha: f32,
}

/// One target's online boosting classifier. The weak classifiers form one pool shared by every
/// selector (features are computed and class models updated once per sample, as in Grabner and
/// Bischof's implementation); error estimates are per selector, since each sees the sample
/// with its own importance.
pub struct OnlineBoosting {
    pool: Vec<Weak>,
    selectors: Vec<Selector>,
    rng: StdRng,
    /// Feature values and votes of the sample being learnt (reused).
    values: Vec<f32>,
    votes: Vec<f32>,
}

impl OnlineBoosting {
    pub fn new(params: BoostingParams, seed: u64) -> OnlineBoosting {
        let mut rng = StdRng::seed_from_u64(seed);
        let pool: Vec<Weak> = (0..params.pool).map(|_| Weak::new(Feature::random(&mut rng))).collect();
        let selector = Selector {
            correct: vec![1.0; params.pool],
            wrong: vec![1.0; params.pool],
            chosen: 0,
            alpha: 0.0,
        };
        OnlineBoosting {
            pool,
            selectors: vec![selector; params.selectors],
            rng,
            values: Vec::with_capacity(params.pool),
            votes: Vec::with_capacity(params.pool),
        }
    }

    /// One online boosting update with a labelled patch (positive: the target).
    pub fn update(&mut self, patch: &Patch, positive: bool) {
        let y = if positive { 1.0 } else { -1.0 };
        self.values.clear();
        self.votes.clear();
        for w in &mut self.pool {
            let v = w.feature.value(patch);
            w.learn(v, positive);
            self.values.push(v);
            self.votes.push(w.classify(v));
        }
        let mut lambda = 1.0f32;
        // The weak classifier the first selector (importance 1: the plain error) finds worst,
        // as (index, wrong, total); compared by cross-multiplication, no divisions.
        let mut worst = (usize::MAX, 0.0f32, 1.0f32);
        for (k, s) in self.selectors.iter_mut().enumerate() {
            let mut best = (0usize, 1.0f32, 1.0f32);
            for i in 0..self.pool.len() {
                if self.votes[i] == y {
                    s.correct[i] += lambda;
                } else {
                    s.wrong[i] += lambda;
                }
                let (wr, tot) = (s.wrong[i], s.correct[i] + s.wrong[i]);
                if wr * best.2 < best.1 * tot {
                    best = (i, wr, tot);
                }
                if k == 0 && wr * worst.2 > worst.1 * tot {
                    worst = (i, wr, tot);
                }
            }
            let (i, e) = (best.0, (best.1 / best.2).clamp(1e-4, 0.5 - 1e-4));
            s.chosen = i;
            s.alpha = 0.5 * ((1.0 - e) / e).ln();
            lambda *= if self.votes[i] == y {
                1.0 / (2.0 * (1.0 - e))
            } else {
                1.0 / (2.0 * e)
            };
        }
        // Exchange it for a new random one unless a selector uses it.
        let i = worst.0;
        if i != usize::MAX && self.selectors.iter().all(|s| s.chosen != i) {
            self.pool[i] = Weak::new(Feature::random(&mut self.rng));
            for s in &mut self.selectors {
                s.correct[i] = 1.0;
                s.wrong[i] = 1.0;
            }
        }
    }

    /// Confidence that `patch` is the target, in [0, 1]: the boosted vote
    /// `sum alpha_n h_n(x) / sum alpha_n` mapped from [-1, 1].
    pub fn score(&self, patch: &Patch) -> f32 {
        let total: f32 = self.selectors.iter().map(|s| s.alpha).sum();
        if total <= 0.0 {
            return 0.5;
        }
        let vote: f32 = self
            .selectors
            .iter()
            .map(|s| {
                let w = &self.pool[s.chosen];
                s.alpha * w.classify(w.feature.value(patch))
            })
            .sum();
        0.5 * (1.0 + vote / total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64x64 image: a red person-like blob on grey at (x, y), textured.
    fn image(red: bool, shift: usize) -> Vec<u8> {
        let mut img = vec![0u8; 64 * 64 * 3];
        for y in 0..64 {
            for x in 0..64 {
                let inside = (16..48).contains(&x) && (4..60).contains(&y);
                let n = ((x * 7 + y * 13 + shift * 5) % 11) as u8;
                let c = if inside {
                    if red { [200, 40 + n, 40] } else { [40, 60 + n, 200] }
                } else {
                    [120 + n, 120 + n, 120 + n]
                };
                img[3 * (y * 64 + x)..3 * (y * 64 + x) + 3].copy_from_slice(&c);
            }
        }
        img
    }

    #[test]
    fn the_classifier_separates_two_differently_coloured_patches_after_a_few_updates() {
        let mut c = OnlineBoosting::new(BoostingParams::default(), 3);
        let b = [12.0, 2.0, 40.0, 60.0];
        for k in 0..5 {
            c.update(&Patch::from_rgb(&image(true, k), 64, 64, b), true);
            c.update(&Patch::from_rgb(&image(false, k), 64, 64, b), false);
            // Background beside the target is a negative too.
            c.update(
                &Patch::from_rgb(&image(true, k), 64, 64, [40.0, 2.0, 40.0, 60.0]),
                false,
            );
        }
        let red = c.score(&Patch::from_rgb(&image(true, 9), 64, 64, b));
        let blue = c.score(&Patch::from_rgb(&image(false, 9), 64, 64, b));
        assert!(red > 0.8 && blue < 0.2, "red {red} blue {blue}");
    }

    #[test]
    fn an_untrained_classifier_is_undecided() {
        let c = OnlineBoosting::new(BoostingParams::default(), 1);
        let p = Patch::from_rgb(&image(true, 0), 64, 64, [0.0, 0.0, 64.0, 64.0]);
        assert_eq!(c.score(&p), 0.5);
    }
}

//! Eq. 10: candidate ground positions of a pedestrian where the principal axes of particles
//! from two views cross, each weighted by the product of the two particles' weights; and the
//! one-view fallback, the particles' feet on the ground.

use crowdtrack_shared::geometry::{GroundLine, GroundPoint};
use crowdtrack_shared::messages::Particle;
use rand::seq::SliceRandom;
use rand::{Rng, RngExt};

use crate::view::ViewGeometry;

/// One candidate ground position g of a pedestrian and its vision weight w0 (Eq. 10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedPoint {
    pub x: f64,
    pub y: f64,
    pub w0: f64,
}

/// One tracker's particles in one view as the fuser needs them: each particle's principal
/// axis on the ground and weight, and the weights' running sum for drawing by weight.
#[derive(Clone, Debug, Default)]
pub struct AxisSet {
    /// `None` for a particle whose axis cannot be placed (degenerate box).
    pub lines: Vec<Option<GroundLine>>,
    /// Each particle's weight: its Eq. 5 weight as a share of Eq. 5's maximum, in [0, 1].
    pub weights: Vec<f64>,
    cumulative: Vec<f64>,
}

impl AxisSet {
    /// Refills the set from one tracker's particles in `view` (buffers are reused).
    pub fn fill(&mut self, view: &ViewGeometry, particles: &[Particle]) {
        self.lines.clear();
        self.weights.clear();
        self.cumulative.clear();
        let mut total = 0.0;
        for p in particles {
            self.lines.push(view.axis(p.x as f64, p.y as f64, p.box_h as f64));
            let w = if p.weight.is_finite() {
                p.weight.max(0.0) as f64
            } else {
                0.0
            };
            self.weights.push(w);
            total += w;
            self.cumulative.push(total);
        }
    }

    pub fn len(&self) -> usize {
        self.lines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The sum of the weights.
    pub fn total(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// `n` particle indices drawn by weight with systematic (low-variance) sampling from the
    /// offset `u0` in [0, 1); uniformly when every weight is 0.
    pub fn draw(&self, n: usize, u0: f64, out: &mut Vec<u32>) {
        out.clear();
        let len = self.len();
        if len == 0 || n == 0 {
            return;
        }
        let total = self.total();
        if total <= 0.0 {
            out.extend((0..n).map(|k| ((k * len) / n) as u32));
            return;
        }
        let step = total / n as f64;
        let mut i = 0;
        for k in 0..n {
            let u = (u0 + k as f64) * step;
            while i + 1 < len && self.cumulative[i] <= u {
                i += 1;
            }
            out.push(i as u32);
        }
    }
}

/// What pairing two views' axes gave.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PairCounts {
    /// Pairs whose axes crossed: candidate positions made.
    pub intersections: u64,
    /// Pairs skipped because their axes met at less than the minimum angle.
    pub near_parallel: u64,
    /// Pairs skipped because a particle had no axis.
    pub no_axis: u64,
}

impl PairCounts {
    pub fn add(&mut self, o: &PairCounts) {
        self.intersections += o.intersections;
        self.near_parallel += o.near_parallel;
        self.no_axis += o.no_axis;
    }
}

/// How Eq. 10 pairs two views' particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSettings {
    /// Pairs to draw (the paper: 2N).
    pub pairs: usize,
    /// Axes meeting at less than this (radians) are skipped.
    pub min_angle: f64,
    /// Weigh each crossing by sin^2 of its angle too.
    pub angle_weight: bool,
}

/// Index buffers reused by [`intersect_views`].
#[derive(Debug, Default)]
pub struct PairScratch {
    a: Vec<u32>,
    b: Vec<u32>,
}

/// Eq. 10 for one pedestrian seen in two views: `settings.pairs` particle pairs, each view's
/// particle drawn by weight (systematic sampling, the two draws paired in random order), the
/// two principal axes intersected, the crossing weighted `w0 = w(tr1, p1) w(tr2, p2)`. Axes
/// meeting at less than the minimum angle are skipped and counted, never extrapolated.
pub fn intersect_views(
    a: &AxisSet,
    b: &AxisSet,
    settings: &PairSettings,
    rng: &mut impl Rng,
    scratch: &mut PairScratch,
    out: &mut Vec<WeightedPoint>,
) -> PairCounts {
    let mut counts = PairCounts::default();
    a.draw(settings.pairs, rng.random::<f64>(), &mut scratch.a);
    b.draw(settings.pairs, rng.random::<f64>(), &mut scratch.b);
    scratch.b.shuffle(rng);
    for (&i, &j) in scratch.a.iter().zip(&scratch.b) {
        let (i, j) = (i as usize, j as usize);
        let (Some(la), Some(lb)) = (a.lines[i], b.lines[j]) else {
            counts.no_axis += 1;
            continue;
        };
        match la.intersect(&lb, settings.min_angle) {
            Ok(g) if g.x.is_finite() && g.y.is_finite() => {
                counts.intersections += 1;
                let sin = la.a * lb.b - la.b * lb.a;
                let geometry = if settings.angle_weight { sin * sin } else { 1.0 };
                out.push(WeightedPoint {
                    x: g.x,
                    y: g.y,
                    w0: a.weights[i] * b.weights[j] * geometry,
                });
            }
            _ => counts.near_parallel += 1,
        }
    }
    counts
}

/// The one-view fallback: every particle's foot point on the ground, weighted by the
/// particle's weight (a pedestrian only one view sees, or whose axes are all near-parallel).
/// Returns how many particles could not be placed (at or above the horizon).
pub fn feet_on_ground(view: &ViewGeometry, particles: &[Particle], out: &mut Vec<WeightedPoint>) -> usize {
    let mut missed = 0;
    for p in particles {
        match view.foot(p.x as f64, p.y as f64) {
            Some(GroundPoint { x, y }) => out.push(WeightedPoint {
                x,
                y,
                w0: if p.weight.is_finite() {
                    p.weight.max(0.0) as f64
                } else {
                    0.0
                },
            }),
            None => missed += 1,
        }
    }
    missed
}

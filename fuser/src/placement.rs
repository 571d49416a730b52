//! The seed paper's Sec. III.C for one pedestrian: the principal axes of its view tracks'
//! particles crossed pairwise between views (Eq. 10), or its particles' feet when no pair
//! crosses; each candidate weighed with the simulator's term (Eq. 11) into its final weight
//! (Eq. 12); their weighted mean G (Eq. 13) becomes the pedestrian's position.

use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::config::{FuserConfig, kept_share};
use crate::estimate::{Estimate, fuse};
use crate::frame::{FrameContext, FrameSamples};
use crate::identity::pedestrian::Pedestrian;
use crate::intersection::{PairScratch, PairSettings, WeightedPoint, feet_on_ground, intersect_views};
use crate::simulation::SampleIndex;
use crate::stats::FrameStats;
use crowdtrack_shared::geometry::GroundPoint;

/// How a pedestrian was placed this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Placement {
    Axes,
    OneView,
    ParallelFallback,
}

/// What placing pedestrians needs besides the frame: the simulator's samples of the frame
/// (Eq. 11's Q_k) and buffers reused from one placement to the next.
#[derive(Debug)]
pub(crate) struct Placer {
    samples: SampleIndex,
    /// The view tracks (observation indices) the next [`Placer::place`] uses, filled by its
    /// caller; the outlier check may take one out.
    pub group: Vec<usize>,
    /// The candidate positions g of Eq. 10 (or the feet) and their weights w0.
    points: Vec<WeightedPoint>,
    pair_scratch: PairScratch,
}

impl Placer {
    /// A placer for this configuration (its samples merged in cells of sigma / 5, see
    /// [`crate::simulation`]).
    pub fn new(config: &FuserConfig) -> Placer {
        Placer {
            samples: SampleIndex::new(config.sigma_sim_m / 5.0),
            group: Vec::new(),
            points: Vec::new(),
            pair_scratch: PairScratch::default(),
        }
    }

    /// This frame's samples from the simulator: every pedestrian's possible positions Q_k.
    pub fn take_samples(&mut self, samples: FrameSamples) {
        self.samples.fill(samples.samples, samples.per_pedestrian);
    }

    /// The mean of the simulator's samples for pedestrian `id` this frame, if it gave any.
    pub fn sample_mean(&self, id: u32) -> Option<GroundPoint> {
        let (x, y) = self.samples.of(id)?.mean()?;
        Some(GroundPoint { x, y })
    }

    /// Eqs. 10-13 for pedestrian `p` from the observations in `self.group`; updates its state.
    /// How it was placed, or `None` if nothing placed it.
    pub fn place(&mut self, ctx: &FrameContext, p: &mut Pedestrian, stats: &mut FrameStats) -> Option<Placement> {
        let (mut estimate, mut placement) = self.estimate_group(ctx, p.id, stats)?;
        // A track on someone else (its tracker swapped people) while two or more views agree:
        // placed without it.
        if ctx.config.reject_outliers && self.group.len() >= 3 && placement == Placement::Axes {
            let worst = self
                .group
                .iter()
                .enumerate()
                .filter_map(|(i, &o)| {
                    ctx.observations[o]
                        .gated_distance(&estimate.position, ctx.config.link_gate_m)
                        .map(|d| (d, i))
                })
                .max_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((d, i)) = worst
                && d > 1.0
            {
                self.group.remove(i);
                stats.outlier_tracks += 1;
                if let Some(again) = self.estimate_group(ctx, p.id, stats) {
                    (estimate, placement) = again;
                }
            }
        }
        if estimate.mean_sim > 0.0 {
            stats.sim_placements += 1;
            stats.sim_shift_sum_m += estimate.sim_shift_m;
            if estimate.sim_shift_m > 0.1 {
                stats.sim_shifts_over_10cm += 1;
            }
            if estimate.mean_w0 < 0.05 {
                stats.weak_vision_placements += 1;
                stats.weak_vision_shift_sum_m += estimate.sim_shift_m;
            }
        }
        update(ctx.config, ctx.frame, p, &estimate);
        Some(placement)
    }

    /// Eqs. 10-13 over the observations in `self.group` for pedestrian `id`: Eq. 10's
    /// crossings of every two of them (the one-view fallback, their feet, if none crosses),
    /// then Eqs. 11-13 with its samples.
    fn estimate_group(&mut self, ctx: &FrameContext, id: u32, stats: &mut FrameStats) -> Option<(Estimate, Placement)> {
        let c = ctx.config;
        self.points.clear();
        let min_angle = c.min_axis_angle_deg.to_radians();
        let mut placement = Placement::OneView;
        if self.group.len() >= 2 {
            for a in 0..self.group.len() {
                for b in a + 1..self.group.len() {
                    let (oa, ob) = (self.group[a], self.group[b]);
                    let (va, vb) = (ctx.observations[oa].view, ctx.observations[ob].view);
                    let n = ctx.observations[oa].len.max(ctx.observations[ob].len);
                    let mut rng = StdRng::seed_from_u64(pair_seed(c.seed, ctx.frame, id, va, vb));
                    let settings = PairSettings {
                        pairs: c.pairs_per_particle * n,
                        min_angle,
                        angle_weight: c.angle_weighting,
                    };
                    let counts = intersect_views(
                        &ctx.axes[oa],
                        &ctx.axes[ob],
                        &settings,
                        &mut rng,
                        &mut self.pair_scratch,
                        &mut self.points,
                    );
                    stats.pairs.add(&counts);
                }
            }
            placement = if self.points.is_empty() {
                Placement::ParallelFallback
            } else {
                Placement::Axes
            };
        }
        if self.points.is_empty() {
            // Several views' feet: each weighs by how precisely its foot pixel places the person
            // in depth (a far view's pixel spans metres), relative to the most precise view.
            let sharpest = self
                .group
                .iter()
                .map(|&o| ctx.observations[o].along_m.max(0.05))
                .fold(f64::INFINITY, f64::min);
            for &o in &self.group {
                let ob = ctx.observations[o];
                let particles = &ctx.input[ob.view].particles[ob.start..ob.start + ob.len];
                let first = self.points.len();
                feet_on_ground(&ctx.views[ob.view], particles, &mut self.points);
                let precision = (sharpest / ob.along_m.max(0.05)).powi(2);
                for p in &mut self.points[first..] {
                    p.w0 *= precision;
                }
            }
        }
        fuse(&self.points, self.samples.of(id), c.delta, c.sigma_sim_m).map(|e| (e, placement))
    }
}

/// Eq. 13's G becomes the pedestrian's position; velocity (metres per second) from the fused
/// history: the displacement over the time since its previous position, smoothed with the
/// time constant `velocity_smoothing_s` over that time.
fn update(config: &FuserConfig, frame: u32, p: &mut Pedestrian, e: &Estimate) {
    if p.born < frame {
        // A second placement in one frame (a merge) counts as a frame's time.
        let dt = config.elapsed_s(p.frame, frame).max(1.0 / config.fps);
        let s = kept_share(dt, config.velocity_smoothing_s);
        let step = [(e.position.x - p.position.x) / dt, (e.position.y - p.position.y) / dt];
        p.velocity = [
            s * p.velocity[0] + (1.0 - s) * step[0],
            s * p.velocity[1] + (1.0 - s) * step[1],
        ];
    }
    p.position = e.position;
    p.frame = frame;
    p.last_seen = frame;
}

/// A seed for the pair draws of one pedestrian, frame and pair of views, so that results do
/// not depend on the order pedestrians are processed in (SplitMix64 finaliser of the inputs).
fn pair_seed(seed: u64, frame: u32, id: u32, va: usize, vb: usize) -> u64 {
    let mut z = seed
        ^ (frame as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (id as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ ((va as u64) << 48 | (vb as u64) << 56);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

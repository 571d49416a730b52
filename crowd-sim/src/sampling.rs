//! The seed paper's desired-velocity sampling (Sec. III.B) and the simulator's prediction of
//! where each pedestrian may be a horizon of H seconds on.
//!
//! For pedestrian k with accelerations a^{t-1}, ..., a^{t-m} (m/s^2) of its last m observations:
//! - weights w^{t-i} = (m - i + 1) / sum(1..m) (Eq. 8), the most recent largest;
//! - n accelerations a'_{k,i} drawn from them by those weights (importance sampling);
//! - desired velocities v'_{k,i} = v_k + a'_{k,i} H + eps, eps ~ N(0, sigma^2) per axis with
//!   sigma = `noise_scale` * max_{i,j} |a^{t-i} - a^{t-j}| * H (Eq. 9; the paper says the spread
//!   is proportional to that difference without giving the factor; the paper's per-frame
//!   accelerations are a H with H one frame);
//! - n/5 of the n desired velocities replaced by 0 (sudden stops), at random indices.
//!
//! The i-th desired velocities of all pedestrians form the joint set C_i; ORCA run over H from
//! the current positions and velocities for each C_i, in sub-steps of at most `max_step_s`,
//! gives every pedestrian its n possible positions Q_k. Frame numbers become seconds through
//! `fps`, so frames that were skipped or are missing count.

use std::collections::BTreeMap;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::orca::{AgentParams, Simulator, Vec2, sub_steps};

/// Sampling and simulation settings (ground plane, metres and seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplingConfig {
    /// m: accelerations kept per pedestrian. A count of observations, not a time: Eq. 8 weighs
    /// the last m accelerations whatever their spacing.
    pub history: usize,
    /// n: samples per pedestrian (the paper uses 2N, N the tracker's particle count).
    pub samples: usize,
    /// sigma / (max pairwise acceleration difference x H).
    pub noise_scale: f64,
    /// Share of the n desired velocities set to zero (the paper: 1/5).
    pub stop_fraction: f64,
    /// Frames per second of the sequence: frame numbers to seconds.
    pub fps: f64,
    /// A pedestrian not observed for longer than this (seconds) is forgotten (left the scene).
    pub forget_after_s: f64,
    /// Longest ORCA sub-step (seconds); a horizon H is run in ceil(H / max_step_s) equal steps.
    pub max_step_s: f64,
    /// Longest horizon predicted over when the frames before were skipped (seconds); never
    /// less than one frame (see [`crate::horizon`]).
    pub max_horizon_s: f64,
    /// ORCA parameters of every pedestrian.
    pub agent: AgentParams,
}

impl Default for SamplingConfig {
    /// m = 5, n = 200 (N = 100 particles), sigma = 0.5 x the spread, 1/5 stops, 7 fps (PETS
    /// 2009), pedestrians of radius 0.3 m walking at most 2.5 m/s, looking 2 s ahead at up to 10
    /// neighbours within 5 m.
    /// - `forget_after_s` 0.8 s: the 5 frames (m) of absence tolerated at 7 frames/s
    ///   (5/7 = 0.71 s kept, 6/7 = 0.86 s forgotten);
    /// - `max_step_s` 0.15 s: one ORCA step per frame at 7 frames/s (1/7 = 0.143 s), as the
    ///   simulator ran there; at 2.33 frames/s three steps of 1/7 s per frame;
    /// - `max_horizon_s` 1 s: a judgement, not tuned: seven frames at 7 frames/s; beyond it a
    ///   walker's last accelerations say little (never reached offline, where H is one frame).
    fn default() -> Self {
        SamplingConfig {
            history: 5,
            samples: 200,
            noise_scale: 0.5,
            stop_fraction: 0.2,
            fps: 7.0,
            forget_after_s: 0.8,
            max_step_s: 0.15,
            max_horizon_s: 1.0,
            agent: AgentParams {
                neighbor_dist: 5.0,
                max_neighbors: 10,
                time_horizon: 2.0,
                time_horizon_obst: 2.0,
                radius: 0.3,
                max_speed: 2.5,
            },
        }
    }
}

/// Eq. 8: the weights of the m accelerations, most recent first.
pub fn acceleration_weights(m: usize) -> Vec<f64> {
    let total = (m * (m + 1) / 2) as f64;
    (1..=m).map(|i| (m - i + 1) as f64 / total).collect()
}

/// One pedestrian's recent positions (frame, metres), newest last.
#[derive(Clone, Debug, Default)]
pub struct History {
    positions: Vec<(u32, Vec2)>,
}

impl History {
    /// Records the position at `frame`; keeps the last `keep` positions.
    pub fn push(&mut self, frame: u32, p: Vec2, keep: usize) {
        self.positions.push((frame, p));
        if self.positions.len() > keep {
            self.positions.remove(0);
        }
    }

    /// The newest observation (frame, position), if any.
    pub fn last(&self) -> Option<(u32, Vec2)> {
        self.positions.last().copied()
    }

    /// Whether the pedestrian has not been observed for longer than `seconds` at `frame`
    /// (an empty history counts as absent).
    pub fn absent_longer_than(&self, frame: u32, fps: f64, seconds: f64) -> bool {
        self.last()
            .is_none_or(|(f, _)| frame.saturating_sub(f) as f64 / fps > seconds)
    }

    /// The velocity (m/s) between two observations: displacement over the elapsed time.
    fn velocity_between(a: (u32, Vec2), b: (u32, Vec2), fps: f64) -> Vec2 {
        (b.1 - a.1) * (fps as f32 / b.0.saturating_sub(a.0).max(1) as f32)
    }

    /// The current velocity (m/s), zero with a single position.
    pub fn velocity(&self, fps: f64) -> Vec2 {
        match self.positions[..] {
            [.., a, b] => Self::velocity_between(a, b, fps),
            _ => Vec2::ZERO,
        }
    }

    /// Accelerations (m/s^2), most recent first: the change between two successive velocities
    /// over the time between them. A velocity over an interval is the walker's at its middle, so
    /// that time is half the span of the three observations (exact for a constant acceleration
    /// whatever the gaps; one frame when none was skipped).
    pub fn accelerations(&self, fps: f64, out: &mut Vec<Vec2>) {
        out.clear();
        out.extend(self.positions.windows(3).rev().map(|w| {
            let dv = Self::velocity_between(w[1], w[2], fps) - Self::velocity_between(w[0], w[1], fps);
            let span = w[2].0.saturating_sub(w[0].0).max(2) as f32;
            dv * (2.0 * fps as f32 / span)
        }));
    }
}

/// Draws the n desired velocities of one pedestrian for a horizon of `horizon_s` seconds
/// (Eq. 8, 9 and the stops) into `out`.
pub fn desired_velocities(
    velocity: Vec2,
    accelerations: &[Vec2],
    horizon_s: f64,
    config: &SamplingConfig,
    rng: &mut StdRng,
    out: &mut Vec<Vec2>,
) {
    out.clear();
    let n = config.samples;
    let m = accelerations.len();
    let spread = accelerations
        .iter()
        .flat_map(|a| accelerations.iter().map(move |b| (*a - *b).abs()))
        .fold(0.0f32, f32::max) as f64;
    let sigma = config.noise_scale * spread * horizon_s;
    let noise = Normal::new(0.0, sigma.max(0.0)).expect("finite sigma");
    let weights = acceleration_weights(m);
    let h = horizon_s as f32;
    for _ in 0..n {
        let a = if m == 0 {
            Vec2::ZERO
        } else {
            // Importance sampling by the Eq. 8 weights.
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut pick = m - 1;
            for (i, w) in weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    pick = i;
                    break;
                }
            }
            accelerations[pick]
        };
        let eps = if sigma > 0.0 {
            Vec2::new(noise.sample(rng) as f32, noise.sample(rng) as f32)
        } else {
            Vec2::ZERO
        };
        out.push(velocity + a * h + eps);
    }
    let stops = ((n as f64) * config.stop_fraction).round() as usize;
    for _ in 0..stops.min(n) {
        let i = rng.random_range(0..n);
        out[i] = Vec2::ZERO;
    }
}

/// Samples of every pedestrian at the horizon.
#[derive(Default)]
pub struct Prediction {
    /// Pedestrian ids, in output order.
    pub ids: Vec<u32>,
    /// `ids.len() * samples` positions: pedestrian j's samples at `j * samples ..`.
    pub positions: Vec<Vec2>,
}

/// Keeps every pedestrian's history and predicts their positions a horizon on with ORCA.
pub struct Sampler {
    config: SamplingConfig,
    rng: StdRng,
    histories: BTreeMap<u32, History>,
    sim: Simulator,
    desired: Vec<Vec<Vec2>>,
    accel: Vec<Vec2>,
    scratch: Vec<Vec2>,
    /// Every agent's position and velocity before the sub-steps, restored for each joint set.
    start: Vec<(Vec2, Vec2)>,
    /// The frame of the latest [`Sampler::observe`]: a pedestrian last seen before it starts
    /// from where its velocity has taken it since.
    now: u32,
}

impl Sampler {
    /// A sampler; `seed` fixes every random draw.
    pub fn new(config: SamplingConfig, seed: u64) -> Sampler {
        Sampler {
            sim: Simulator::new((1.0 / config.fps) as f32, config.agent),
            config,
            rng: StdRng::seed_from_u64(seed),
            histories: BTreeMap::new(),
            desired: Vec::new(),
            accel: Vec::new(),
            scratch: Vec::new(),
            start: Vec::new(),
            now: 0,
        }
    }

    /// The settings it was made with.
    pub fn config(&self) -> &SamplingConfig {
        &self.config
    }

    /// Records the tracks of `frame`; pedestrians not observed for longer than
    /// `forget_after_s` seconds are forgotten (they left).
    pub fn observe(&mut self, frame: u32, tracks: impl IntoIterator<Item = (u32, Vec2)>) {
        let keep = self.config.history + 2;
        self.now = self.now.max(frame);
        for (id, p) in tracks {
            self.histories.entry(id).or_default().push(frame, p, keep);
        }
        let (fps, forget) = (self.config.fps, self.config.forget_after_s);
        self.histories.retain(|_, h| !h.absent_longer_than(frame, fps, forget));
    }

    /// Pedestrians currently known.
    pub fn pedestrians(&self) -> usize {
        self.histories.len()
    }

    /// Every known pedestrian's n possible positions `horizon_s` seconds after their last
    /// observation: desired velocities sampled per pedestrian, then ORCA over the horizon per
    /// joint set C_i (one step when the horizon is at most `max_step_s`).
    pub fn predict(&mut self, horizon_s: f64, out: &mut Prediction) {
        let n = self.config.samples;
        out.ids.clear();
        out.positions.clear();
        self.sim.clear_agents();
        self.start.clear();
        let fps = self.config.fps;
        self.desired.resize_with(self.histories.len(), Vec::new);
        for (j, (id, h)) in self.histories.iter().enumerate() {
            let (seen, p) = h.last().expect("histories are never empty");
            let v = h.velocity(fps);
            // Not in the latest tracks (unsupported, or skipped): carried on its velocity to now.
            let p = p + v * (self.now.saturating_sub(seen) as f64 / fps) as f32;
            h.accelerations(fps, &mut self.accel);
            self.accel.truncate(self.config.history);
            desired_velocities(
                v,
                &self.accel,
                horizon_s,
                &self.config,
                &mut self.rng,
                &mut self.desired[j],
            );
            self.sim.add_agent_with(p, self.config.agent, v);
            self.start.push((p, v));
            out.ids.push(*id);
        }
        let k = out.ids.len();
        out.positions.resize(k * n, Vec2::ZERO);
        let steps = sub_steps(horizon_s, self.config.max_step_s);
        let dt = (horizon_s / steps.max(1) as f64) as f32;
        self.sim.set_time_step(dt);
        for i in 0..n {
            for j in 0..k {
                self.sim.set_pref_velocity(j, self.desired[j][i]);
            }
            if steps == 1 {
                // One step from the shared start: the agent tree is built once for all sets.
                let v = self.sim.compute_velocities();
                self.scratch.clear();
                self.scratch.extend_from_slice(v);
                for j in 0..k {
                    out.positions[j * n + i] = self.sim.position(j) + self.scratch[j] * dt;
                }
                continue;
            }
            for (j, &(p, v)) in self.start.iter().enumerate() {
                self.sim.set_position(j, p);
                self.sim.set_velocity(j, v);
            }
            for _ in 0..steps {
                self.sim.step();
            }
            for j in 0..k {
                out.positions[j * n + i] = self.sim.position(j);
            }
        }
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq8_weights_favour_recent_accelerations_and_sum_to_one() {
        let w = acceleration_weights(4);
        assert_eq!(w, vec![0.4, 0.3, 0.2, 0.1]);
        assert!((acceleration_weights(7).iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn samples_follow_the_weights_the_spread_and_the_stop_share() {
        let config = SamplingConfig {
            samples: 20_000,
            ..SamplingConfig::default()
        };
        // Accelerations in m/s^2 over a horizon of 0.5 s: the modes are v + a H.
        let accel = [Vec2::new(0.8, 0.0), Vec2::new(0.0, 0.8), Vec2::new(-0.8, 0.0)];
        let h = 0.5;
        let v = Vec2::new(1.0, 0.0);
        let mut rng = StdRng::seed_from_u64(1);
        let mut out = Vec::new();
        // Without noise, every sample is v + one of the accelerations x H, in Eq. 8 proportions.
        let quiet = SamplingConfig {
            noise_scale: 0.0,
            ..config
        };
        desired_velocities(v, &accel, h, &quiet, &mut rng, &mut out);
        let count = |target: Vec2| out.iter().filter(|s| (**s - target).abs() < 1e-6).count() as f64 / out.len() as f64;
        let zeros = count(Vec2::ZERO);
        // Stops land on random indices (with repeats), so a little under a fifth.
        assert!((0.17..=0.2).contains(&zeros), "{zeros}");
        let live = 1.0 - zeros;
        for (a, w) in accel.iter().zip(acceleration_weights(3)) {
            let share = count(v + *a * h as f32) / live;
            assert!((share - w).abs() < 0.02, "{a:?}: {share} vs {w}");
        }
        // With noise, the spread about each mode follows sigma = 0.5 * max |a_i - a_j| * H.
        desired_velocities(v, &accel, h, &config, &mut rng, &mut out);
        let sigma = 0.5 * (accel[0] - accel[2]).abs() as f64 * h;
        let mean_sq: f64 = out
            .iter()
            .filter(|s| s.abs() > 1e-6)
            .map(|s| {
                // Distance to the nearest mode.
                accel
                    .iter()
                    .map(|a| ((*s - (v + *a * h as f32)).abs() as f64).powi(2))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / out.iter().filter(|s| s.abs() > 1e-6).count() as f64;
        // Nearest-mode distances understate the spread (modes overlap); bound it.
        assert!(
            mean_sq.sqrt() > 0.5 * sigma && mean_sq.sqrt() < 1.5 * sigma,
            "{} vs {sigma}",
            mean_sq.sqrt()
        );
    }

    #[test]
    fn a_steady_walker_is_predicted_one_step_ahead_and_seeds_repeat() {
        let config = SamplingConfig {
            samples: 50,
            ..SamplingConfig::default()
        };
        let mut a = Sampler::new(config, 7);
        let mut b = Sampler::new(config, 7);
        for f in 1..=6u32 {
            let p = Vec2::new(0.2 * f as f32, 1.0);
            a.observe(f, [(4, p)]);
            b.observe(f, [(4, p)]);
        }
        let (mut pa, mut pb) = (Prediction::default(), Prediction::default());
        a.predict(1.0 / 7.0, &mut pa);
        b.predict(1.0 / 7.0, &mut pb);
        assert_eq!(pa.positions, pb.positions);
        assert_eq!(pa.ids, vec![4]);
        // Constant velocity: no acceleration spread, so moving samples sit exactly one step on
        // (0.2 m per frame) and the stops stay put.
        let moving: Vec<_> = pa.positions.iter().filter(|p| (p.x - 1.2).abs() > 1e-4).collect();
        assert!(
            moving
                .iter()
                .all(|p| (p.x - 1.4).abs() < 1e-4 && (p.y - 1.0).abs() < 1e-4),
            "{moving:?}"
        );
        assert!(moving.len() >= 40 && moving.len() < 50);
    }
}

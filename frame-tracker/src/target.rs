//! One tracked person: particles, box size, how long it has been tracked and missed (in
//! frames, turned into seconds through the sequence's time base), and its own random stream
//! (so targets can be processed in any order with the same result).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::motion::{Particle, mean, propagate, resample};
use crate::time::TimeBase;

/// A tracked person.
pub struct Target {
    pub id: i64,
    pub particles: Vec<Particle>,
    pub weights: Vec<f32>,
    /// Box width and height, smoothed over associated detections.
    pub width: f32,
    pub height: f32,
    /// The state estimate after the last update.
    pub estimate: Particle,
    /// Time tracked with detections, in frame intervals (seconds through the time base): the
    /// frames since its first detection, counting only the steps with an associated detection.
    pub tracked_frames: u32,
    /// Frames since the last associated detection (the frame-number difference, so skipped
    /// frames count; a target given with its id counts from the step before it was given).
    pub missed_frames: u32,
    /// Whether the fuser fed back a position for it since its last step (another view still
    /// sees the person).
    pub fed_back: bool,
    /// The frame since which it has overlapped an older target in every step, if it does.
    pub overlap_since: Option<u32>,
    /// Frame the target started.
    pub born: u32,
    /// Its online boosting classifier (when tracking with pixels).
    pub classifier: Option<crate::boosting::OnlineBoosting>,
    rng: StdRng,
    scratch: Vec<Particle>,
}

impl Target {
    /// A target on detection `d` moving at `velocity` (pixels per second), its particles spread
    /// by the initial spreads.
    pub fn new(id: i64, frame: u32, d: &Detection, velocity: [f32; 2], c: &TrackerConfig) -> Target {
        let mut rng = StdRng::seed_from_u64(c.seed ^ (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let f = d.foot();
        let (sp, sv) = (c.init_sigma_position * d.h, c.init_sigma_velocity_per_s * d.h);
        let particles = (0..c.particles)
            .map(|_| {
                let n: [f32; 4] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                Particle {
                    x: f[0] + sp * n[0],
                    y: f[1] + sp * n[1],
                    u: velocity[0] + sv * n[2],
                    v: velocity[1] + sv * n[3],
                }
            })
            .collect();
        Target {
            id,
            particles,
            weights: vec![1.0; c.particles],
            width: d.w,
            height: d.h,
            estimate: Particle {
                x: f[0],
                y: f[1],
                u: velocity[0],
                v: velocity[1],
            },
            tracked_frames: 0,
            missed_frames: 0,
            fed_back: false,
            overlap_since: None,
            born: frame,
            classifier: None,
            rng,
            scratch: Vec::with_capacity(c.particles),
        }
    }

    /// Motion noise now (Eqs. 1-2's random walks after one second: pixels, and pixels per
    /// second): proportional to the box height, shrinking by `sigma_decay_per_s` per second
    /// tracked with detections down to `sigma_floor` of its start.
    pub fn noise(&self, c: &TrackerConfig, time: &TimeBase) -> (f32, f32) {
        let k = c
            .sigma_decay_per_s
            .powf(time.seconds(self.tracked_frames))
            .max(c.sigma_floor);
        (
            c.sigma_position_per_sqrt_s * self.height * k,
            c.sigma_velocity_per_sqrt_s * self.height * k,
        )
    }

    /// Resamples by the last weights (so that the previous frame's weights are its observation
    /// alone and the new ones will be this frame's alone), then Eqs. 1-2 for every particle,
    /// over the `dt` seconds since the last step.
    pub fn predict(&mut self, c: &TrackerConfig, time: &TimeBase, dt: f32) {
        resample(&mut self.particles, &self.weights, &mut self.scratch, &mut self.rng);
        self.weights.fill(1.0);
        let (sp, sv) = self.noise(c, time);
        propagate(&mut self.particles, sp, sv, dt, &mut self.rng);
        self.estimate = mean(&self.particles, &self.weights);
    }

    /// The weights are set: the estimate is their weighted mean. The particles and weights stay
    /// as they are until the next prediction resamples them (they are what the fuser gets).
    pub fn update(&mut self) {
        self.estimate = mean(&self.particles, &self.weights);
    }

    /// Multiplies the weights by `factor(particle)` and re-estimates (feedback).
    pub fn reweigh(&mut self, factor: impl Fn(&Particle) -> f32) {
        let total: f32 = self.weights.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            self.weights.fill(1.0);
        }
        for (w, p) in self.weights.iter_mut().zip(&self.particles) {
            *w *= factor(p);
        }
        self.estimate = mean(&self.particles, &self.weights);
    }

    /// A detection associated in a step `frames` frames after the last: the size follows it
    /// (keeping `size_memory` of its own), the tracked time grows by the step.
    pub fn associated(&mut self, d: &Detection, frames: u32, c: &TrackerConfig) {
        let keep = c.size_memory;
        self.width = keep * self.width + (1.0 - keep) * d.w;
        self.height = keep * self.height + (1.0 - keep) * d.h;
        self.tracked_frames = self.tracked_frames.saturating_add(frames);
        self.missed_frames = 0;
    }

    /// A step `frames` frames after the last without an associated detection.
    pub fn not_associated(&mut self, frames: u32) {
        self.missed_frames = self.missed_frames.saturating_add(frames);
    }

    /// The box around the current estimate.
    pub fn bbox(&self) -> Detection {
        Detection {
            x: self.estimate.x - self.width / 2.0,
            y: self.estimate.y - self.height,
            w: self.width,
            h: self.height,
            score: 1.0,
        }
    }
}

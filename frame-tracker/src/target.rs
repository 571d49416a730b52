//! One tracked person: particles, box size, how long it has been tracked and missed, and its
//! own random stream (so targets can be processed in any order with the same result).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use crate::config::TrackerConfig;
use crate::detection::Detection;
use crate::motion::{Particle, mean, propagate, resample};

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
    /// Frames with an associated detection since the start.
    pub tracked: u32,
    /// Frames since the last associated detection.
    pub missed: u32,
    /// Whether the fuser fed back a position for it since its last step (another view still
    /// sees the person).
    pub fed_back: bool,
    /// Consecutive frames spent overlapping an older target.
    pub overlapping: u32,
    /// Frame the target started.
    pub born: u32,
    /// Its online boosting classifier (when tracking with pixels).
    pub classifier: Option<crate::boosting::OnlineBoosting>,
    rng: StdRng,
    scratch: Vec<Particle>,
}

impl Target {
    /// A target on detection `d` moving at `velocity` (pixels per frame), its particles spread
    /// by the initial noise.
    pub fn new(id: i64, frame: u32, d: &Detection, velocity: [f32; 2], c: &TrackerConfig) -> Target {
        let mut rng = StdRng::seed_from_u64(c.seed ^ (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let f = d.foot();
        let (sp, sv) = (c.sigma_position * d.h, c.sigma_velocity * d.h);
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
            tracked: 1,
            missed: 0,
            fed_back: false,
            overlapping: 0,
            born: frame,
            classifier: None,
            rng,
            scratch: Vec::with_capacity(c.particles),
        }
    }

    /// Motion noise now: proportional to the box height, shrinking with tracked frames.
    fn sigmas(&self, c: &TrackerConfig) -> (f32, f32) {
        let k = c.sigma_decay.powi(self.tracked as i32).max(c.sigma_floor);
        (c.sigma_position * self.height * k, c.sigma_velocity * self.height * k)
    }

    /// Resamples by the last weights (so that the previous frame's weights are its observation
    /// alone and the new ones will be this frame's alone), then Eqs. 1-2 for every particle,
    /// over the `dt` frames since the last step.
    pub fn predict(&mut self, c: &TrackerConfig, dt: f32) {
        resample(&mut self.particles, &self.weights, &mut self.scratch, &mut self.rng);
        self.weights.fill(1.0);
        let (sp, sv) = self.sigmas(c);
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

    /// An associated detection: size follows it, counters move on.
    pub fn associated(&mut self, d: &Detection) {
        self.width = 0.5 * self.width + 0.5 * d.w;
        self.height = 0.5 * self.height + 0.5 * d.h;
        self.tracked += 1;
        self.missed = 0;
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

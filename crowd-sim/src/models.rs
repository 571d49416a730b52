//! The simulator stage's alternative models of where pedestrians go next.

use crate::orca::Vec2;
use crate::sampling::{History, Prediction, Sampler, SamplingConfig};

/// Which model fills the crowd-sim role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// The paper: sampled desired velocities through ORCA over the horizon per joint set.
    Orca,
    /// No samples at all (the paper's delta = 0 ablation).
    None,
    /// Every sample at position + current velocity x horizon (a baseline).
    ConstantVelocity,
}

/// A model with its state: pedestrian histories and, for ORCA, the sampler.
pub struct Predictor {
    model: Model,
    sampler: Sampler,
    constant: std::collections::BTreeMap<u32, History>,
}

impl Predictor {
    /// A predictor for `model`; `seed` fixes ORCA's draws.
    pub fn new(model: Model, config: SamplingConfig, seed: u64) -> Predictor {
        Predictor {
            model,
            sampler: Sampler::new(config, seed),
            constant: Default::default(),
        }
    }

    /// Samples per pedestrian in every prediction (0 for `none`).
    pub fn samples_per_pedestrian(&self) -> usize {
        match self.model {
            Model::None => 0,
            _ => self.sampler.config().samples,
        }
    }

    /// Records the tracks of `frame` and predicts `horizon_s` seconds on into `out`.
    pub fn step(&mut self, frame: u32, tracks: &[(u32, Vec2)], horizon_s: f64, out: &mut Prediction) {
        out.ids.clear();
        out.positions.clear();
        match self.model {
            Model::None => {}
            Model::Orca => {
                self.sampler.observe(frame, tracks.iter().copied());
                self.sampler.predict(horizon_s, out);
            }
            Model::ConstantVelocity => {
                let config = *self.sampler.config();
                for &(id, p) in tracks {
                    self.constant.entry(id).or_default().push(frame, p, 2);
                }
                self.constant
                    .retain(|_, h| !h.absent_longer_than(frame, config.fps, config.forget_after_s));
                for (id, h) in &self.constant {
                    let (_, p) = h.last().expect("histories are never empty");
                    let next = p + h.velocity(config.fps) * horizon_s as f32;
                    out.ids.push(*id);
                    out.positions.extend(std::iter::repeat_n(next, config.samples));
                }
            }
        }
    }
}

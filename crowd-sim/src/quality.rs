//! Predictive quality of a model on real tracks: for each pedestrian and frame, whether the
//! true next position lies within the spread of the samples, and how far the samples' mean is
//! from it. Each prediction is made over the real interval to the table's next frame.

use std::collections::HashMap;

use serde::Serialize;

use crate::horizon;
use crate::models::{Model, Predictor};
use crate::orca::Vec2;
use crate::sampling::{Prediction, SamplingConfig};

/// Quality figures of one model over a track table.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Quality {
    /// The model's name, as `--model` spells it.
    pub model: String,
    /// (pedestrian, frame) pairs with a prediction and a true next position.
    pub predictions: usize,
    /// Share of true next positions within the samples' spread: inside the circle around
    /// the samples' mean whose radius is the 90th percentile of the samples' distances to it
    /// (at least 5 cm, so identical samples still have a spread).
    pub coverage: f64,
    /// Mean distance (metres) from the true next position to the samples' mean.
    pub mean_error_m: f64,
    /// Mean time per predicted frame, milliseconds.
    pub ms_per_frame: f64,
}

/// Runs `model` over `frames` (frame number, tracks of that frame, frame numbers growing) and
/// scores each prediction, made over the time to the next frame in `frames`, against that
/// frame's tracks. A gap longer than the longest horizon ([`horizon::longest_s`]) is predicted
/// over that limit and not scored.
pub fn evaluate(model: Model, config: SamplingConfig, seed: u64, frames: &[(u32, Vec<(u32, Vec2)>)]) -> Quality {
    let mut predictor = Predictor::new(model, config, seed);
    let mut out = Prediction::default();
    let (mut predictions, mut covered, mut error) = (0usize, 0usize, 0.0f64);
    let mut elapsed = 0.0f64;
    let mut dists: Vec<f32> = Vec::new();
    for w in frames.windows(2) {
        let (frame, tracks) = (&w[0].0, &w[0].1);
        let truth: HashMap<u32, Vec2> = w[1].1.iter().copied().collect();
        let gap = w[1].0.saturating_sub(*frame);
        let horizon_s = horizon::for_gap_s(gap, config.fps, config.max_horizon_s);
        let t = std::time::Instant::now();
        predictor.step(*frame, tracks, horizon_s, &mut out);
        elapsed += t.elapsed().as_secs_f64();
        if gap == 0 || gap as f64 / config.fps > horizon::longest_s(config.fps, config.max_horizon_s) {
            continue;
        }
        let n = predictor.samples_per_pedestrian();
        if n == 0 {
            continue;
        }
        for (j, id) in out.ids.iter().enumerate() {
            let Some(&truth) = truth.get(id) else { continue };
            let samples = &out.positions[j * n..(j + 1) * n];
            let mean = samples.iter().fold(Vec2::ZERO, |a, s| a + *s) * (1.0 / n as f32);
            dists.clear();
            dists.extend(samples.iter().map(|s| (*s - mean).abs()));
            dists.sort_by(f32::total_cmp);
            let radius = dists[(dists.len() * 9 / 10).min(dists.len() - 1)].max(0.05);
            let e = (truth - mean).abs();
            predictions += 1;
            covered += (e <= radius) as usize;
            error += e as f64;
        }
    }
    let ratio = |a: f64, b: usize| if b == 0 { f64::NAN } else { a / b as f64 };
    Quality {
        model: clap::ValueEnum::to_possible_value(&model)
            .map_or_else(|| format!("{model:?}"), |v| v.get_name().to_string()),
        predictions,
        coverage: ratio(covered as f64, predictions),
        mean_error_m: ratio(error, predictions),
        ms_per_frame: elapsed * 1e3 / frames.len().max(1) as f64,
    }
}

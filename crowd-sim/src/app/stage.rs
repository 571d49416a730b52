//! `crowd-sim stage`: the simulator as a pipeline stage. It receives fused tracks of frame t,
//! keeps every pedestrian's history and publishes their possible positions labelled t + 1 (the
//! fuser takes them for the next frame it fuses, whatever its number). They are predicted over
//! the time until that frame: one frame offline, the last gap between fused frames when frames
//! are skipped ([`crowd_sim::horizon`]).

use anyhow::Context;
use crowd_sim::horizon::HorizonClock;
use crowd_sim::models::{Model, Predictor};
use crowd_sim::orca::Vec2;
use crowd_sim::sampling::{Prediction, SamplingConfig};
use crowdtrack_shared::messages::{GroundSample, Stamps, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{Flow, SamplesStream, StageArgs, StageRuntime, TracksStream};

#[derive(Debug, clap::Args)]
pub struct StageCli {
    #[command(flatten)]
    pub stage: StageArgs,
    #[arg(long, value_enum, default_value = "orca")]
    pub model: Model,
    /// Samples per pedestrian (n = 2N).
    #[arg(long, default_value_t = 200, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10000))]
    pub samples: usize,
    /// Accelerations kept per pedestrian (m).
    #[arg(long, default_value_t = 5, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub history: usize,
    /// Frame rate; default: the sequence manifest's.
    #[arg(long)]
    pub fps: Option<f64>,
    /// Pedestrian radius on the ground (m); default: the manifest's pedestrian_radius_m.
    #[arg(long)]
    pub radius: Option<f32>,
    /// Forget a pedestrian not seen for longer than this (seconds); default 0.8.
    #[arg(long, value_parser = positive_seconds)]
    pub forget_after_s: Option<f64>,
    /// Longest ORCA sub-step (seconds); default 0.15 (one step per frame at 7 frames/s).
    #[arg(long, value_parser = positive_seconds)]
    pub max_step_s: Option<f64>,
    /// Longest horizon after skipped frames (seconds, never under one frame); default 1.
    #[arg(long, value_parser = positive_seconds)]
    pub max_horizon_s: Option<f64>,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// A finite, positive number of seconds.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err("must be a positive number of seconds".into()),
        Err(e) => Err(e.to_string()),
    }
}

pub fn run(cli: StageCli) -> anyhow::Result<()> {
    let manifest = cli
        .stage
        .manifest
        .as_ref()
        .map(SequenceManifest::load)
        .transpose()
        .context("--manifest")?;
    let mut config = SamplingConfig {
        samples: cli.samples,
        history: cli.history,
        ..SamplingConfig::default()
    };
    if let Some(fps) = cli.fps.or(manifest.as_ref().map(|m| m.fps)) {
        anyhow::ensure!(fps.is_finite() && fps > 0.0, "frame rate {fps} is not positive");
        config.fps = fps;
    }
    config.forget_after_s = cli.forget_after_s.unwrap_or(config.forget_after_s);
    config.max_step_s = cli.max_step_s.unwrap_or(config.max_step_s);
    config.max_horizon_s = cli.max_horizon_s.unwrap_or(config.max_horizon_s);
    if let Some(r) = cli.radius.or(manifest.as_ref().map(|m| m.pedestrian_radius_m as f32)) {
        config.agent.radius = r;
    }
    let rt = StageRuntime::connect(&cli.stage)?;
    let tracks = rt.inbox::<TracksStream>(None)?;
    let samples = rt.outbox::<SamplesStream>(None, 64 * config.samples)?;
    let mut predictor = Predictor::new(cli.model, config, cli.seed);
    let mut horizon = HorizonClock::new(config.fps, config.max_horizon_s);
    let mut prediction = Prediction::default();
    let mut current: Vec<(u32, Vec2)> = Vec::new();
    rt.ready()?;
    let mut handled = 0u64;
    let outcome = rt.run(&[tracks.listener()], |_| {
        while let Some(msg) = tracks.receive()? {
            let h = *msg.header();
            if msg.is_end() {
                samples.send_end(h.frame + 1)?;
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(None, &msg)?;
            current.clear();
            current.extend(msg.records().iter().map(|t| (t.id, Vec2::new(t.x as f32, t.y as f32))));
            predictor.step(h.frame, &current, horizon.next(h.frame), &mut prediction);
            let n = predictor.samples_per_pedestrian();
            let stamps = Stamps::work_done(h.stamps.source_ns, msg.received_ns, start);
            samples.send(h.frame + 1, prediction.positions.len(), stamps, |hdr, out| {
                hdr.pedestrians = prediction.ids.len() as u32;
                hdr.samples_per_pedestrian = n as u32;
                for (j, id) in prediction.ids.iter().enumerate() {
                    for (o, p) in out[j * n..(j + 1) * n]
                        .iter_mut()
                        .zip(&prediction.positions[j * n..(j + 1) * n])
                    {
                        *o = GroundSample {
                            pedestrian_id: *id,
                            _reserved: 0,
                            x: p.x as f64,
                            y: p.y as f64,
                        };
                    }
                }
            })?;
            rt.work(h.frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    Ok(rt.conclude(outcome, handled, tracks.lost())?)
}

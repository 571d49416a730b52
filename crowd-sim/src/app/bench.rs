//! `crowd-sim bench` and `crowd-sim bench-sampling`: the ORCA step and the sampler's time.

use std::time::Instant;

use crowd_sim::orca::Vec2;
use crowd_sim::sampling::{Prediction, Sampler, SamplingConfig};
use crowd_sim::scenarios::{Scenario, build};

#[derive(Debug, clap::Args)]
pub struct SamplingArgs {
    #[arg(long, default_value_t = 50, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10000))]
    pub pedestrians: usize,
    #[arg(long, default_value_t = 200, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10000))]
    pub samples: usize,
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100000))]
    pub frames: usize,
    #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    pub threads: usize,
    /// Frame rate: each frame predicts 1 / fps seconds on, in ORCA steps of at most 0.15 s.
    #[arg(long, default_value_t = 7.0)]
    pub fps: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct StepArgs {
    #[arg(long, value_enum, default_value = "circle")]
    pub scenario: Scenario,
    #[arg(long, default_value_t = 250, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100000))]
    pub agents: usize,
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100000))]
    pub steps: usize,
    /// Worker threads (rayon); 1 runs the step sequentially.
    #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

/// Times the sampler per frame: desired velocities and ORCA over one frame per joint set.
pub fn sampling(args: &SamplingArgs) -> anyhow::Result<()> {
    let (pedestrians, samples, frames, threads) = (args.pedestrians, args.samples, args.frames, args.threads);
    anyhow::ensure!(
        args.fps.is_finite() && args.fps > 0.0,
        "--fps {} is not positive",
        args.fps
    );
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build()?;
    let config = SamplingConfig {
        samples,
        fps: args.fps,
        ..SamplingConfig::default()
    };
    let horizon_s = 1.0 / args.fps;
    let mut sampler = Sampler::new(config, 1);
    let mut out = Prediction::default();
    // Pedestrians on a 10 m x 10 m patch walking with varying velocities.
    let side = (pedestrians as f64).sqrt().ceil() as usize;
    let position = |k: usize, f: usize| {
        let (gx, gy) = ((k % side) as f32 * 1.5, (k / side) as f32 * 1.5);
        let t = (f as f64 / args.fps) as f32;
        Vec2::new(
            gx + 0.8 * t + 0.1 * (t * (1.0 + k as f32 * 0.1)).sin(),
            gy + 0.3 * (t * 0.7 + k as f32).cos(),
        )
    };
    let mut total = 0.0;
    pool.install(|| {
        for f in 0..frames + 6 {
            sampler.observe(f as u32, (0..pedestrians).map(|k| (k as u32, position(k, f))));
            if f >= 6 {
                let t = Instant::now();
                sampler.predict(horizon_s, &mut out);
                total += t.elapsed().as_secs_f64() * 1e3;
            }
        }
    });
    let ms = total / frames.max(1) as f64;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"pedestrians": pedestrians, "samples": samples, "threads": threads, "fps": args.fps, "ms_per_frame": ms})
        );
    } else {
        println!("{pedestrians} pedestrians x {samples} samples, {threads} thread(s): {ms:.3} ms per frame");
    }
    Ok(())
}

/// Times the simulation step alone on an RVO2 example scenario.
pub fn step(args: &StepArgs) -> anyhow::Result<()> {
    let (scenario, steps, threads) = (args.scenario, args.steps, args.threads);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build()?;
    let mut run = build(scenario, args.agents);
    let agents = run.sim.num_agents();
    let (ms, total) = pool.install(|| {
        run.step(); // warm-up: scratch buffers and tree sized
        let mut total = 0.0f64;
        let mut per_step = Vec::with_capacity(steps);
        for _ in 0..steps {
            let t = Instant::now();
            run.step();
            let dt = t.elapsed().as_secs_f64() * 1e3;
            per_step.push(dt);
            total += dt;
        }
        per_step.sort_by(f64::total_cmp);
        (per_step, total)
    });
    let mean = total / steps.max(1) as f64;
    let median = ms.get(ms.len() / 2).copied().unwrap_or(f64::NAN);
    if args.json {
        println!(
            "{}",
            serde_json::json!({"scenario": format!("{scenario:?}").to_lowercase(), "agents": agents, "steps": steps, "threads": threads, "ms_per_step": mean, "median_ms_per_step": median})
        );
    } else {
        println!(
            "{scenario:?}: {agents} agents, {steps} steps, {threads} thread(s): {mean:.3} ms per step (median {median:.3})"
        );
    }
    Ok(())
}

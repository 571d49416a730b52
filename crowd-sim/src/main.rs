//! `crowd-sim`: the crowd simulator stage, ORCA scenarios, benchmarks and prediction quality.

mod stage;

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::{Parser, Subcommand};
use crowd_sim::models::Model;
use crowd_sim::orca::Vec2;
use crowd_sim::sampling::{Prediction, Sampler, SamplingConfig};
use crowd_sim::scenarios::{Scenario, build};

/// ORCA (RVO2) crowd simulation.
#[derive(Parser)]
#[command(
    name = "crowd-sim",
    version,
    about,
    after_help = "Examples:\n  crowd-sim stage --model orca {common}            (in a pipeline file)\n  crowd-sim quality --tracks ../shared/data/pets2009/mot/PETS09-S2L2/gt/gt.txt --json\n  crowd-sim bench-sampling --pedestrians 50 --samples 200\n  crowd-sim bench --scenario circle --agents 1000 --steps 100 --threads 2 --json\n  crowd-sim scenario blocks --agents 100 --steps 500 --out blocks.csv"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The pipeline stage: tracks in, each pedestrian's possible next positions out.
    Stage(stage::StageCli),
    /// Predictive quality of the models on ground-plane tracks (MOT15 gt.txt with metres, or
    /// frame,id,x,y CSV): coverage of the true next position and mean error.
    Quality {
        #[arg(long)]
        tracks: PathBuf,
        #[arg(long, default_value_t = 7.0)]
        fps: f64,
        #[arg(long, default_value_t = 200)]
        samples: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Times the sampler (desired velocities + one ORCA step per joint set) per frame.
    BenchSampling {
        #[arg(long, default_value_t = 50)]
        pedestrians: usize,
        #[arg(long, default_value_t = 200)]
        samples: usize,
        #[arg(long, default_value_t = 100)]
        frames: usize,
        #[arg(long, default_value_t = 1)]
        threads: usize,
        #[arg(long)]
        json: bool,
    },
    /// Times the simulation step alone (ms per step) on an RVO2 example scenario.
    Bench {
        #[arg(long, value_enum, default_value = "circle")]
        scenario: Scenario,
        #[arg(long, default_value_t = 250)]
        agents: usize,
        #[arg(long, default_value_t = 100)]
        steps: usize,
        /// Worker threads (rayon); 1 runs the step sequentially.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        #[arg(long)]
        json: bool,
    },
    /// Runs a scenario and writes every agent's position per step as CSV (step,agent,x,y).
    Scenario {
        #[arg(value_enum)]
        scenario: Scenario,
        #[arg(long, default_value_t = 250)]
        agents: usize,
        #[arg(long, default_value_t = 100)]
        steps: usize,
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Stage(cli) => stage::run(cli)?,
        Command::Quality {
            tracks,
            fps,
            samples,
            seed,
            json,
        } => {
            let (table, _) = crowdtrack_shared::annotations::read_tracks(&tracks)
                .with_context(|| format!("reading {}", tracks.display()))?;
            if !table.has_ground() {
                anyhow::bail!("{} has no ground-plane positions", tracks.display());
            }
            let frames: Vec<(u32, Vec<(u32, Vec2)>)> = table
                .frames()
                .map(|(f, rows)| {
                    (
                        f,
                        rows.iter()
                            .filter_map(|r| r.ground.map(|g| (r.id as u32, Vec2::new(g.x as f32, g.y as f32))))
                            .collect(),
                    )
                })
                .collect();
            let config = SamplingConfig {
                fps,
                samples,
                ..SamplingConfig::default()
            };
            let results: Vec<_> = [Model::Orca, Model::ConstantVelocity]
                .into_iter()
                .map(|m| crowd_sim::quality::evaluate(m, config, seed, &frames))
                .collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&results)?);
            } else {
                let mut t = comfy_table::Table::new();
                t.set_header(vec!["model", "predictions", "coverage", "mean error (m)", "ms/frame"]);
                for r in &results {
                    t.add_row(vec![
                        r.model.clone(),
                        r.predictions.to_string(),
                        format!("{:.1}%", 100.0 * r.coverage),
                        format!("{:.3}", r.mean_error_m),
                        format!("{:.2}", r.ms_per_frame),
                    ]);
                }
                println!("{t}");
            }
        }
        Command::BenchSampling {
            pedestrians,
            samples,
            frames,
            threads,
            json,
        } => {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build()?;
            let config = SamplingConfig {
                samples,
                ..SamplingConfig::default()
            };
            let mut sampler = Sampler::new(config, 1);
            let mut out = Prediction::default();
            // Pedestrians on a 10 m x 10 m patch walking with varying velocities.
            let side = (pedestrians as f64).sqrt().ceil() as usize;
            let position = |k: usize, f: usize| {
                let (gx, gy) = ((k % side) as f32 * 1.5, (k / side) as f32 * 1.5);
                let t = f as f32 / 7.0;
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
                        sampler.predict(&mut out);
                        total += t.elapsed().as_secs_f64() * 1e3;
                    }
                }
            });
            let ms = total / frames.max(1) as f64;
            if json {
                println!(
                    "{}",
                    serde_json::json!({"pedestrians": pedestrians, "samples": samples, "threads": threads, "ms_per_frame": ms})
                );
            } else {
                println!("{pedestrians} pedestrians x {samples} samples, {threads} thread(s): {ms:.3} ms per frame");
            }
        }
        Command::Bench {
            scenario,
            agents,
            steps,
            threads,
            json,
        } => {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build()?;
            let mut run = build(scenario, agents);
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
            if json {
                println!(
                    "{}",
                    serde_json::json!({"scenario": format!("{scenario:?}").to_lowercase(), "agents": agents, "steps": steps, "threads": threads, "ms_per_step": mean, "median_ms_per_step": median})
                );
            } else {
                println!(
                    "{scenario:?}: {agents} agents, {steps} steps, {threads} thread(s): {mean:.3} ms per step (median {median:.3})"
                );
            }
        }
        Command::Scenario {
            scenario,
            agents,
            steps,
            out,
        } => {
            let mut run = build(scenario, agents);
            let file = std::fs::File::create(&out).with_context(|| format!("creating {}", out.display()))?;
            let mut w = std::io::BufWriter::new(file);
            writeln!(w, "step,agent,x,y")?;
            for step in 0..=steps {
                if step > 0 {
                    run.step();
                }
                for (i, p) in run.sim.positions().iter().enumerate() {
                    writeln!(w, "{step},{i},{},{}", p.x, p.y)?;
                }
            }
            w.flush()?;
            eprintln!(
                "wrote {} agents x {} steps to {}",
                run.sim.num_agents(),
                steps,
                out.display()
            );
        }
    }
    Ok(())
}

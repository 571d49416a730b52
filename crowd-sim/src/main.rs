//! `crowd-sim`: ORCA scenarios and benchmarks (the pipeline stage comes with the sampler).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::{Parser, Subcommand};
use crowd_sim::scenarios::{Scenario, build};

/// ORCA (RVO2) crowd simulation.
#[derive(Parser)]
#[command(
    name = "crowd-sim",
    version,
    about,
    after_help = "Examples:\n  crowd-sim bench --scenario circle --agents 1000 --steps 100 --threads 2 --json\n  crowd-sim scenario blocks --agents 100 --steps 500 --out blocks.csv"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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

//! `crowd-sim scenario`: an RVO2 example scenario's trajectories as CSV.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use crowd_sim::scenarios::{Scenario, build};

#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    #[arg(value_enum)]
    pub scenario: Scenario,
    #[arg(long, default_value_t = 250, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100000))]
    pub agents: usize,
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100000))]
    pub steps: usize,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &ScenarioArgs) -> anyhow::Result<()> {
    let mut run = build(args.scenario, args.agents);
    let out = &args.out;
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "step,agent,x,y")?;
    for step in 0..=args.steps {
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
        args.steps,
        out.display()
    );
    Ok(())
}

//! `crowd-sim`: the crowd simulator stage, ORCA scenarios, benchmarks and prediction quality.

mod app;

use clap::{Parser, Subcommand};

/// ORCA (RVO2) crowd simulation.
#[derive(Parser)]
#[command(
    name = "crowd-sim",
    version,
    about,
    after_help = "Examples:\n  crowd-sim stage --model orca {common}            (in a pipeline file)\n  crowd-sim quality --tracks data/pets2009/mot/PETS09-S2L2/gt/gt.txt --json\n  crowd-sim bench-sampling --pedestrians 50 --samples 200\n  crowd-sim bench --scenario circle --agents 1000 --steps 100 --threads 2 --json\n  crowd-sim scenario blocks --agents 100 --steps 500 --out blocks.csv"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The pipeline stage: tracks in, each pedestrian's possible next positions out.
    #[command(after_help = "Examples (in a pipeline file):
  command = \"{bin_dir}/crowd-sim stage {common} --model orca --samples 200\"
  command = \"{bin_dir}/crowd-sim stage {common} --model constant-velocity --samples 200\"")]
    Stage(app::stage::StageCli),
    /// Predictive quality of the models on ground-plane tracks (MOT15 gt.txt with metres, or
    /// frame,id,x,y CSV): coverage of the true next position and mean error.
    #[command(after_help = "Examples:
  crowd-sim quality --tracks data/pets2009/mot/PETS09-S2L2/gt/gt.txt
  crowd-sim quality --tracks runs/demo/run/tracks.csv --fps 7 --samples 200 --seed 1 --json")]
    Quality(app::quality::QualityArgs),
    /// Times the sampler (desired velocities + ORCA over one frame per joint set) per frame.
    #[command(after_help = "Examples:
  crowd-sim bench-sampling --pedestrians 50 --samples 200
  crowd-sim bench-sampling --pedestrians 40 --samples 200 --frames 200 --threads 1 --json
  crowd-sim bench-sampling --pedestrians 50 --samples 200 --fps 2.333")]
    BenchSampling(app::bench::SamplingArgs),
    /// Times the simulation step alone (ms per step) on an RVO2 example scenario.
    #[command(after_help = "Examples:
  crowd-sim bench --scenario circle --agents 1000 --steps 100 --threads 2
  crowd-sim bench --scenario blocks --agents 100 --steps 500 --threads 1 --json")]
    Bench(app::bench::StepArgs),
    /// Runs a scenario and writes every agent's position per step as CSV (step,agent,x,y).
    #[command(after_help = "Examples:
  crowd-sim scenario circle --agents 250 --steps 300 --out circle.csv
  crowd-sim scenario blocks --agents 100 --steps 500 --out blocks.csv")]
    Scenario(app::scenario::ScenarioArgs),
}

fn main() -> std::process::ExitCode {
    let r = match Cli::parse().command {
        Command::Stage(cli) => app::stage::run(cli),
        Command::Quality(a) => app::quality::run(&a),
        Command::BenchSampling(a) => app::bench::sampling(&a),
        Command::Bench(a) => app::bench::step(&a),
        Command::Scenario(a) => app::scenario::run(&a),
    };
    match r {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

//! `fuser`: the global tracker's command line: the pipeline stage and its benchmark.

mod app;

use clap::{Parser, Subcommand};

/// Principal-axis fusion of every view's particles on the ground, with the crowd simulator's
/// samples (Eqs. 10-13 of Jin & Bhanu).
#[derive(Debug, Parser)]
#[command(
    name = "fuser",
    version,
    about,
    after_help = "Examples:\n  fuser bench --views 3 --pedestrians 40 --particles 100\n  fuser stage {common} --out {out}            (in a pipeline file)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The pipeline's fuser stage (started by `crowdtrack run`).
    #[command(after_help = app::stage::EXAMPLES)]
    Stage(app::stage::StageCli),
    /// Time per frame with V views of P pedestrians of N particles and 2N samples each.
    #[command(after_help = app::bench::EXAMPLES)]
    Bench(app::bench::BenchArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Stage(a) => app::stage::run(&a),
        Command::Bench(a) => app::bench::run(&a),
    };
    match r {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

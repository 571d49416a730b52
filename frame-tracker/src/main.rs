//! `frame-tracker`: the per-view tracker's command line: track public detections without a
//! pipeline, and measure its speed.

mod app;

use clap::{Parser, Subcommand};

/// Per-view tracking-by-detection (particle filters, association, observation model).
#[derive(Debug, Parser)]
#[command(
    name = "frame-tracker",
    version,
    about,
    after_help = "Examples:\n  frame-tracker track --detections det.txt --out tracks.txt\n  frame-tracker bench --targets 40 --particles 100 --json\n  frame-tracker stage {common} --hog-windows            (in a pipeline file)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Tracks MOTChallenge detections (no pixels: the classifier and confidence terms are off)
    /// and writes MOTChallenge tracks; `--fps` gives their frame rate (default 7).
    #[command(after_help = app::track::EXAMPLES)]
    Track(app::track::TrackArgs),
    /// Time per frame of the tracker with N targets of M particles (synthetic detections).
    #[command(
        after_help = "Examples:\n  frame-tracker bench\n  frame-tracker bench --targets 40 --particles 100 --frames 500 --json"
    )]
    Bench(app::bench::BenchArgs),
    /// The pipeline's frame-tracker stage for one view (started by `crowdtrack run`); the
    /// frame rate is the manifest's `fps`.
    #[command(
        after_help = "Example (in a pipeline file):\n  command = \"{bin_dir}/frame-tracker stage {common} --hog-windows --publish-tracks --out {out}/{view}.txt\""
    )]
    Stage(app::stage::StageCli),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Track(a) => app::track::run(&a),
        Command::Bench(a) => app::bench::run(&a),
        Command::Stage(a) => app::stage::run(&a),
    };
    match r {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

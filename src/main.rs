//! `crowdtrack`: the launcher and tools of the crowdtrack multi-camera pedestrian tracker.

mod bench;
mod bridge;
mod cli;
mod commands;
mod cpu_latency;
mod launcher;
mod pictures;
mod report;
mod stages;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

//! One module per subcommand.

mod eval;
mod ground_truth;

use crate::cli::{Cli, Command};

/// Runs the chosen subcommand.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::GroundTruth(args) => ground_truth::run(&args),
        Command::Run(args) => run_pipeline(&args),
        Command::Stage(cmd) => crate::stages::run(cmd),
    }
}

fn run_pipeline(args: &crate::cli::RunArgs) -> anyhow::Result<()> {
    if let Some(fps) = args.fps.filter(|f| !(f.is_finite() && *f > 0.0)) {
        anyhow::bail!("--fps must be a positive number, got {fps}");
    }
    let summary = crate::launcher::run(&crate::launcher::RunOptions {
        pipeline: args.pipeline.clone(),
        out: args.out.clone(),
        fps: args.fps,
        sequence: args.sequence.clone(),
        prefix: args.prefix.clone(),
        json: args.json,
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let l = &summary.latency;
        println!(
            "{} frames x {} views in {:.2} s ({:.1} frames/s), {} track rows -> {}, {} inputs dropped",
            summary.frames,
            summary.views.len(),
            l.wall_s,
            l.frames_per_s,
            summary.track_rows,
            summary.tracks.display(),
            l.frames_dropped
        );
    }
    Ok(())
}

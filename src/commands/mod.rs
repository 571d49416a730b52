//! One module per subcommand.

mod eval;
mod ground_truth;

use crate::cli::{Cli, Command};

/// Runs the chosen subcommand.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::GroundTruth(args) => ground_truth::run(&args),
    }
}

//! The launcher: pipeline files, stage processes, the run loop, cleanup and the latency report.
//! `run` ties the parts of a run together: `setup` (the request resolved), `services` (shared
//! memory), `supervisor` (processes, health, restarts), `player` (frames), `collector` (what
//! comes back), `progress` (what each stage reported) and `summary` (what the run reports).

pub mod builtin;
mod children;
mod collector;
mod command_line;
pub mod hosts;
pub mod latency;
mod pipeline;
mod player;
mod progress;
pub mod recording;
mod restart;
mod run;
mod services;
mod setup;
pub mod shadow;
mod spacing;
mod summary;
mod supervisor;

pub(crate) use children::{describe_exit, file_tail};
pub use run::run;
pub use setup::RunOptions;
pub use summary::RunSummary;

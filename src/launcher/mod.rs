//! The launcher: pipeline files, stage processes, the run loop, cleanup and the latency report.

mod children;
pub mod latency;
mod pipeline;
pub mod recording;
mod run;

pub use run::{RunOptions, RunSummary, run};

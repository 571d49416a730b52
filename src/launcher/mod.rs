//! The launcher: pipeline files, stage processes, the run loop, cleanup and the latency report.

mod children;
pub mod latency;
mod pipeline;
mod run;

pub use run::{RunOptions, RunSummary, run};

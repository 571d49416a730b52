//! The launcher: pipeline files, stage processes, the run loop, cleanup and the latency report.

mod children;
pub mod hosts;
pub mod latency;
mod pipeline;
pub mod recording;
mod restart;
mod run;
pub mod shadow;

pub use run::{RunOptions, RunSummary, run};

//! The subcommands.

pub mod bench;
pub mod quality;
pub mod scenario;
pub mod stage;

//! The `detector` binary's commands (the library holds the algorithm).

pub mod bench;
pub mod cache;
pub mod detect;
pub mod evaluate;
pub mod frames;
pub mod options;
pub mod stage;
pub mod train;

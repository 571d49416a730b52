//! crowd-sim: the seed paper's crowd simulator. [`orca`] is ORCA as RVO2 implements it (matched
//! against RVO2's own trajectories); [`sampling`] is the paper's desired-velocity sampling
//! (Sec. III.B); [`models`] the stage's alternatives (ORCA, none, constant velocity);
//! [`horizon`] how far ahead they predict (seconds); [`quality`] scores predictions on real
//! tracks; [`scenarios`] builds RVO2's example crowds.

pub mod horizon;
pub mod models;
pub mod orca;
pub mod quality;
pub mod sampling;
pub mod scenarios;

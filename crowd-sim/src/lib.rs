//! crowd-sim: the seed paper's crowd simulator. [`orca`] is ORCA as RVO2 implements it (matched
//! against RVO2's own trajectories); [`scenarios`] builds RVO2's example crowds.

pub mod orca;
pub mod scenarios;

//! fuser: the seed paper's global tracker (Sec. III.C). Every frame it takes each view's
//! particle sets and the crowd simulator's possible positions, and gives every pedestrian's
//! position on the ground plane:
//!
//! - [`view`]: a particle's principal axis (the vertical line through the middle of its patch)
//!   projected onto the ground through the view's Tsai calibration, distortion included;
//! - [`intersection`]: Eq. 10, crossings of two views' axes weighted by the product of the
//!   particles' weights (and the one-view fallback, the particles' feet);
//! - [`simulation`]: Eq. 11, the simulation term from the simulator's samples;
//! - [`estimate`]: Eqs. 12 and 13, the final weights and the weighted mean G;
//! - `placement`: Eqs. 10-13 for one pedestrian from its view tracks, its new position;
//! - `frame`: a frame's inputs and the view tracks observed in them (their feet and axes);
//! - [`identity`]: global pedestrians, the links from view tracks to them, and the identity
//!   steps: correspondence, births, merges, re-identification, ghosts, ends;
//! - `projection`: every pedestrian's G back in every view;
//! - `output`, `stats`: what a frame reports (tracks, feedback, boxes, links, identity
//!   decisions) and counts;
//! - [`fuser`]: the frame loop, running the steps above in the paper's order;
//! - [`revision`]: the tracks held back a few seconds so that later identity decisions correct them.
//!
//! No inter-process communication here: the `fuser` binary's stage connects it to a pipeline.

pub mod config;
pub mod estimate;
mod frame;
pub mod fuser;
pub mod identity;
pub mod intersection;
mod output;
mod placement;
mod projection;
pub mod revision;
pub mod simulation;
mod stats;
pub mod synthetic;
pub mod view;

pub use config::{Correspondence, FuserConfig};
pub use fuser::{
    EventKind, FrameOutput, FrameSamples, FrameStats, Fuser, IdentityEvent, Link, RunStats, ViewBox, ViewParticles,
};
pub use revision::{RevisedFrame, Revision, RevisionStats};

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
//! - [`identity`]: global pedestrians and the links from view tracks to them;
//! - [`fuser`]: the frame loop, the feedback of G to every view's trackers, fused boxes per view;
//! - [`revision`]: the tracks held back a few seconds so that later identity decisions correct them.
//!
//! No inter-process communication here: the `fuser` binary's stage connects it to a pipeline.

pub mod config;
pub mod estimate;
pub mod fuser;
pub mod identity;
pub mod intersection;
pub mod revision;
pub mod simulation;
pub mod synthetic;
pub mod view;

pub use config::{Correspondence, FuserConfig};
pub use fuser::{
    EventKind, FrameOutput, FrameSamples, FrameStats, Fuser, IdentityEvent, Link, RunStats, ViewBox, ViewParticles,
};
pub use revision::{RevisedFrame, Revision, RevisionStats};

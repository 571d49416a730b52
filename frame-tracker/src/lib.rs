//! Per-view tracking-by-detection as the seed paper's Section III.A describes after Breitenstein
//! et al. (ICCV 2009 / PAMI 2011): a bootstrap particle filter per person (constant velocity,
//! Eqs. 1-2), association of detections to trackers by the matching score of Eq. 3 with the
//! gating of Eq. 4 (greedy, or the exact Hungarian assignment), the observation model of Eq. 5
//! with the inter-object occlusion reasoning of Eq. 6, initialisation from persistent
//! detections or from annotations, termination after missed detections, and feedback of fused
//! ground positions.
//!
//! Image coordinates are pixels; a target's position is its foot point (bottom centre of its
//! box), the point the ground plane and the fuser care about. Time is seconds: the tracker
//! knows the sequence's frame rate ([`TimeBase`]), and every motion, noise, gate and timing
//! parameter is a time quantity applied over the time elapsed between its steps.

pub mod association;
pub mod boosting;
pub mod config;
pub mod detection;
pub mod motion;
pub mod observation;
pub mod synthetic;
pub mod target;
pub mod time;
pub mod tracker;

pub use config::TrackerConfig;
pub use detection::Detection;
pub use time::TimeBase;
pub use tracker::{FrameTracker, TrackOutput};

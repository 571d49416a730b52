//! What every crowdtrack stage shares: the PETS 2009 camera model and ground-plane geometry,
//! sequence manifests and frames, ground-truth and track files, and CLEAR-MOT evaluation.
//!
//! Everything here is plain library code with no inter-process communication, so each piece
//! can be tested and benchmarked on its own.

pub mod annotations;
pub mod data_paths;
pub mod eval;
pub mod geometry;
pub mod messages;
pub mod sequence;
pub mod transport;

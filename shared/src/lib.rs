//! What every crowdtrack stage shares: the PETS 2009 camera model and ground-plane geometry,
//! people's colour signatures, sequence manifests and frames, ground-truth and track files, and CLEAR-MOT evaluation.
//!
//! Everything but [`transport`] is plain library code with no inter-process communication, so
//! each piece can be tested and benchmarked on its own. The `transport` feature adds the
//! iceoryx2 services, typed ports and stage runtime, and makes the [`messages`] types
//! `ZeroCopySend`; algorithm libraries (the fuser, the trackers) build without it.

pub mod annotations;
pub mod appearance;
pub mod builtin;
pub mod data_paths;
pub mod eval;
pub mod geometry;
pub mod messages;
pub mod mutate;
pub mod recording;
pub mod sequence;
#[cfg(feature = "transport")]
pub mod transport;

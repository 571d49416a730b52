//! Recorded multi-view sequences: the manifest that ties views, calibrations and ground truth
//! together, and frames decoded from a view's folder into buffers the caller owns.

mod frames;
mod manifest;

pub use frames::{FrameError, FrameInfo, decode_frame_into, frame_dimensions};
pub use manifest::{FramePattern, ManifestError, SequenceManifest, ViewSpec, line_column};

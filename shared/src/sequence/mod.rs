//! Recorded multi-view sequences: the manifest that ties views, calibrations and ground truth
//! together, and frames decoded from a view's folder or video file into buffers the caller owns.

mod frames;
mod manifest;
mod video;

pub use frames::{FrameError, FrameInfo, decode_frame_into, frame_dimensions};
pub use manifest::{FramePattern, FrameSource, ManifestError, SequenceManifest, ViewSpec, line_column};
pub use video::{VideoDecoder, VideoError, VideoFrame, probe as probe_video};

//! What can go wrong while building or writing a synthetic sequence.

use std::path::PathBuf;

use thiserror::Error;

/// Why a sequence could not be synthesised; each names the file or argument at fault.
#[derive(Debug, Error)]
pub enum SynthError {
    #[error("{source_name}: the ground truth has no people (no rows with ground positions)")]
    NoPeople { source_name: String },
    #[error(
        "{camera}: the camera does not see the area: none of the {positions} ground positions of the people project into its {width}x{height} image"
    )]
    CameraMissesArea {
        camera: String,
        positions: usize,
        width: u32,
        height: u32,
    },
    #[error("{0}")]
    BadArgument(String),
    #[error("{path}: cannot write")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: cannot encode JPEG: {message}")]
    Encode { path: PathBuf, message: String },
}

//! Errors reading annotation and track files; each names the file and, where it applies, the line.

use std::path::PathBuf;

use thiserror::Error;

/// Why a ground-truth, detection or track file could not be read.
#[derive(Debug, Error)]
pub enum AnnotationError {
    #[error("{path}: cannot read{hint}", hint = crate::data_paths::how_to_get(.path, .source))]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}: {message}")]
    Malformed { path: PathBuf, line: u64, message: String },
    #[error("{path}:{line}: unknown element <{element}> inside <{parent}> (expected {expected})")]
    UnknownElement {
        path: PathBuf,
        line: u64,
        element: String,
        parent: String,
        expected: &'static str,
    },
    #[error("{path}:{line}: frame {frame} comes after frame {previous}{for_id}; frames must increase")]
    OutOfOrder {
        path: PathBuf,
        line: u64,
        frame: u32,
        previous: u32,
        for_id: String,
    },
    #[error("{path}:{line}: id {id} appears twice in frame {frame}")]
    Duplicate {
        path: PathBuf,
        line: u64,
        frame: u32,
        id: i64,
    },
    #[error("{path}: cannot write")]
    Write { path: PathBuf, source: std::io::Error },
}

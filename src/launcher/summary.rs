//! What a run reports: the summary printed at the end and written as `run.json`, how the run
//! ended, and the errors that name the stages at fault or an interruption.

use std::path::PathBuf;

use serde::Serialize;

use super::latency::LatencyReport;
use super::restart::RestartRecord;
use super::shadow::ShadowReport;

/// What the run did, printed at the end and written as `DIR/run.json`.
#[derive(Serialize)]
pub struct RunSummary {
    /// `completed`, `failed` (a stage crashed, failed or stalled; a frame could not be
    /// published) or `interrupted` (SIGINT/SIGTERM): the outputs hold what arrived before.
    pub status: RunStatus,
    /// What ended a run that did not complete.
    pub error: Option<String>,
    /// The stages at fault in a failed run (crashed, failed, stalled or never ready).
    pub failed_stages: Vec<String>,
    /// Frames whose tracks arrived (all of them in a completed run).
    pub frames_tracked: u64,
    pub prefix: String,
    pub views: Vec<String>,
    pub frames: u64,
    pub track_rows: usize,
    pub tracks: PathBuf,
    /// `DIR/views/<view>/detections.txt` (MOTChallenge CSV) for every view a detector served.
    pub per_view_detections: Vec<PathBuf>,
    pub latency: LatencyReport,
    /// Files of the run left in /dev/shm or iceoryx2's folders and removed at the end.
    pub leftover_files_removed: usize,
    /// Earlier runs whose processes all died (a killed launcher) and whose files this run
    /// removed before starting ([`crowdtrack_shared::transport::scan_runs`]).
    pub dead_runs_removed: Vec<String>,
    /// The recording folder, with `--record`.
    pub recording: Option<PathBuf>,
    /// Stages replaced by a recording's replayer, with `--replay`.
    pub replayed: Vec<String>,
    /// The stage and its shadow side by side, with `--shadow`.
    pub shadow: Option<ShadowReport>,
    /// Frames the launcher could not decode (a damaged, truncated or missing JPEG, PNG or video
    /// frame): published without pixels, so each stage answers them empty and counts them
    /// dropped.
    pub unusable_frames: Vec<UnusableFrame>,
    /// Frames never published because the pipeline was busy when the next one fell due
    /// (`--live`): no stage saw them, so they have no tracks.
    pub skipped_frames: Vec<u32>,
    /// Crashes of stages with `restart = "on-failure"`, each with the frames it lost.
    pub restarts: Vec<RestartRecord>,
    /// On a run across hosts (`--host`): this host's bridge report, `DIR/bridge-<host>.json`
    /// (the other hosts' clock offsets with their uncertainty, what crossed per stream).
    pub bridge: Option<crate::bridge::BridgeReport>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Completed,
    Failed,
    Interrupted,
}

/// Stages at fault, named in the error and listed in `run.json`.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub(super) struct StageFault {
    pub(super) stages: Vec<String>,
    message: String,
}

/// An error naming the stages at fault.
pub(super) fn stage_fault(stages: Vec<String>, message: String) -> anyhow::Error {
    anyhow::Error::new(StageFault { stages, message })
}

/// A frame of one view published without pixels, and why.
#[derive(Clone, Debug, Serialize)]
pub struct UnusableFrame {
    pub view: String,
    pub frame: u32,
    pub reason: String,
}

/// The run was stopped by SIGINT/SIGTERM.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub(super) struct Interrupted;

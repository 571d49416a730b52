//! The pipeline's transport over iceoryx2 shared memory: which streams exist, how their
//! services are named and configured (in one place), typed ports to send and receive them,
//! and the stage runtime every stage process runs on.
//!
//! Every stream is a publish-subscribe service of `[Record]` slices with a user header, plus an
//! event service of the same name that publishers notify after each send, so receivers block on
//! a WaitSet instead of polling.

mod cleanup;
mod fusion_inputs;
mod names;
mod ports;
mod runtime;
mod settings;
mod streams;

pub use cleanup::{
    ICEORYX_ROOT, RunFiles, RunState, remove_dead_run, remove_node_of, remove_run_files, restrict_run_files, run_files,
    scan_runs,
};
pub use fusion_inputs::{FusionFrame, FusionInputs};
pub use names::{RunPrefix, RunPrefixError, Side, iceoryx_config, service_name, side_service_name};
pub use ports::{Inbox, Outbox, Received, StreamServices, TransportError, open_node};
pub use runtime::{Flow, RESTARTED_ENV, SEND_TIMEOUT, StageArgs, StageError, StageRuntime, StopReason, Wake};
pub use settings::{ServiceSettings, TransportPlan};
pub use streams::{
    AppearanceStream, ConfidenceStream, DetectionsStream, FeedbackStream, FramesStream, Header, ParticlesStream,
    SamplesStream, Stream, StreamKind, TimingStream, TracksStream,
};

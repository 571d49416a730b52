//! Stage timing and status records, sent by every stage to the launcher.

#[cfg(feature = "transport")]
use iceoryx2::prelude::ZeroCopySend;

/// What a [`TimingRecord`] reports.
#[repr(u16)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingKind {
    /// The stage is up: its services are open and it waits for input.
    Ready = 1,
    /// The stage handled frame `frame`: `t0_ns` work start, `t1_ns` work end.
    Work = 2,
    /// A message of `stream` for frame `frame` crossed an edge: `t0_ns` sent, `t1_ns` received.
    Edge = 3,
    /// The stage finished cleanly: `value` frames handled, `dropped` inputs lost.
    Finished = 4,
    /// The stage failed; it exits non-zero after sending this.
    Failed = 5,
}

impl TimingKind {
    /// The kind with this wire value.
    pub fn from_u16(v: u16) -> Option<TimingKind> {
        Some(match v {
            1 => TimingKind::Ready,
            2 => TimingKind::Work,
            3 => TimingKind::Edge,
            4 => TimingKind::Finished,
            5 => TimingKind::Failed,
            _ => return None,
        })
    }
}

/// One timing or status event of one stage instance.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::TimingRecord"))]
pub struct TimingRecord {
    /// The run's id, as in [`crate::messages::StreamHeader::run`].
    pub run: u64,
    /// The stage instance's index in the pipeline (launcher-assigned).
    pub stage: u32,
    /// A [`TimingKind`] wire value.
    pub kind: u16,
    /// For `Edge`: the input stream's [`crate::transport::StreamKind`] wire value.
    pub stream: u16,
    pub frame: u32,
    /// View of the edge's stream, or `u32::MAX`.
    pub view: u32,
    pub t0_ns: u64,
    pub t1_ns: u64,
    /// For `Finished`: frames handled.
    pub value: u64,
    /// For `Finished`: input messages lost (sequence gaps).
    pub dropped: u64,
}

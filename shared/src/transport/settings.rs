//! The one place that decides each service's settings: how many publishers and subscribers,
//! buffer sizes, overflow policy and slice sizes.

use super::streams::StreamKind;

/// What the settings depend on: the pipeline's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransportPlan {
    /// Stage processes in the pipeline (the launcher not included).
    pub stages: usize,
    /// Frames the launcher may have in flight beyond the last one every stage finished.
    pub max_in_flight: usize,
    /// Bytes of one decoded frame (`width * height * 3`).
    pub frame_bytes: usize,
    /// Whether some consumer of frames declared it may skip frames: only then may frames be
    /// overwritten in a full buffer (and every overwrite is counted by the receiver).
    pub frames_may_be_skipped: bool,
}

/// iceoryx2 settings of one service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServiceSettings {
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub max_nodes: usize,
    /// Samples a subscriber's queue holds.
    pub buffer: usize,
    /// Samples a subscriber may hold at once.
    pub borrowed: usize,
    /// Overwrite the oldest sample when a queue is full (lossy) instead of making the
    /// publisher wait (lossless).
    pub safe_overflow: bool,
    /// Records per message the publisher's memory is sized for at first.
    pub initial_slice_len: usize,
    /// Whether messages may grow beyond `initial_slice_len` (variable-size record streams).
    pub growable: bool,
}

impl ServiceSettings {
    /// The settings of `stream` for a pipeline shaped as `plan`.
    pub fn of(stream: StreamKind, plan: &TransportPlan) -> ServiceSettings {
        // Queues hold every frame in flight plus the end-of-stream marker and one spare, so a
        // lossless publisher never has to wait while the launcher keeps to its window.
        let buffer = plan.max_in_flight + 2;
        let nodes = plan.stages + 2;
        let base = ServiceSettings {
            // The stage, and the launcher answering in its place the frames it lost when it
            // crashed and is restarted (`restart = "on-failure"`).
            max_publishers: 2,
            // Every stage may subscribe, plus the launcher (tracks, per-view detections).
            max_subscribers: plan.stages + 1,
            max_nodes: nodes,
            buffer,
            borrowed: buffer,
            safe_overflow: false,
            initial_slice_len: 64,
            growable: true,
        };
        match stream {
            StreamKind::Frames => ServiceSettings {
                // Only the launcher publishes frames.
                max_publishers: 1,
                safe_overflow: plan.frames_may_be_skipped,
                initial_slice_len: plan.frame_bytes.max(1),
                growable: false,
                // Consumers hold a frame only while they work on it.
                borrowed: 2,
                ..base
            },
            StreamKind::Confidence => ServiceSettings {
                initial_slice_len: 96 * 72,
                ..base
            },
            StreamKind::Particles | StreamKind::Samples => ServiceSettings {
                initial_slice_len: 4096,
                ..base
            },
            // Records are half a kilobyte: room for a few dozen tracks before growing.
            StreamKind::Appearance => ServiceSettings {
                initial_slice_len: 32,
                ..base
            },
            // Every stage publishes timing; only the launcher listens, and must not lose any.
            StreamKind::Timing => ServiceSettings {
                max_publishers: plan.stages + 1,
                max_subscribers: 2,
                buffer: 4096,
                borrowed: 4,
                initial_slice_len: 8,
                ..base
            },
            _ => base,
        }
    }
}

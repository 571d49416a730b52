//! Restarting a crashed stage (`restart = "on-failure"`): the launcher answers the frames the
//! dead process took with it by empty messages on its declared outputs, so every stage
//! downstream goes on, then starts the stage again once the frames in flight are through.

use std::time::Duration;

use anyhow::Context;
use crowdtrack_shared::messages::Stamps;
use crowdtrack_shared::transport::Header as _;
use crowdtrack_shared::transport::{Outbox, RunPrefix, Side, Stream, StreamKind};
use crowdtrack_shared::with_record_stream;
use iceoryx2::prelude::*;
use serde::Serialize;

/// One crash of a restartable stage, as `run.json` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct RestartRecord {
    pub stage: String,
    /// How the process ended (`killed by signal 9 (SIGKILL)`, `exit code 1`).
    pub exit: String,
    /// When the launcher saw it: seconds into playing, or since the stages were started when
    /// it crashed before frames were played.
    pub at_s: f64,
    /// Frames it had been given and not finished: answered empty on its outputs, counted as
    /// dropped by it.
    pub frames_lost: Vec<u32>,
    /// Whether it was started again (not when its input had ended already: nothing was left
    /// to do).
    pub restarted: bool,
}

/// A stand-in publisher of one crashed instance on one of its output streams.
pub struct StandInPort {
    pub instance: usize,
    pub kind: StreamKind,
    pub view: Option<u16>,
    pub publisher: Box<dyn StandIn>,
}

/// Publishes empty messages on one of a dead stage's output streams, in its place.
pub trait StandIn {
    /// An empty message for `frame` (the header describes no records).
    fn answer_empty(&self, frame: u32) -> anyhow::Result<()>;
    /// The end-of-stream marker after `last_frame`.
    fn end(&self, last_frame: u32) -> anyhow::Result<()>;
}

impl<S: Stream> StandIn for Outbox<S> {
    fn answer_empty(&self, frame: u32) -> anyhow::Result<()> {
        Ok(self.send(frame, 0, Stamps::default(), |h, _| h.describe_empty())?)
    }

    fn end(&self, last_frame: u32) -> anyhow::Result<()> {
        Ok(self.send_end(last_frame)?)
    }
}

/// A stand-in publisher on stream `kind` (of `view`, on `side`).
pub fn open_stand_in(
    node: &Node<ipc::Service>,
    prefix: &RunPrefix,
    kind: StreamKind,
    view: Option<u16>,
    side: Side,
    timeout: Duration,
) -> anyhow::Result<Box<dyn StandIn>> {
    fn open<S: Stream>(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        view: Option<u16>,
        side: Side,
        timeout: Duration,
    ) -> anyhow::Result<Box<dyn StandIn>> {
        Ok(Box::new(Outbox::<S>::open_side(
            node, prefix, view, side, 1, true, timeout,
        )?))
    }
    let opened = with_record_stream!(
        kind,
        open(node, prefix, view, side, timeout),
        anyhow::bail!("{} is not a stage's output", kind.name())
    );
    opened.with_context(|| format!("standing in on `{}`", kind.name()))
}

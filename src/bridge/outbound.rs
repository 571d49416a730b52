//! The bridge's way out: local streams forwarded to every host that reads them, each
//! message numbered per key so the other side counts anything lost.

use anyhow::anyhow;
use crowdtrack_shared::messages::{Plain, bytes_of, monotonic_ns};
use crowdtrack_shared::transport::{Header, Inbox, StageRuntime, Stream};
use iceoryx2::prelude::*;
use zenoh::Wait;

use super::wire::{Outgoing, StreamRef, attachment, data_key};
use super::{BridgeArgs, StreamTotals};

/// A local stream going out, to every host that reads it.
pub(super) trait Forwarding {
    /// Forwards everything waiting; whether the end marker went.
    fn pump(&self, rt: &StageRuntime) -> anyhow::Result<bool>;
    fn listener(&self) -> &iceoryx2::port::listener::Listener<ipc::Service>;
    /// A reading host with no subscriber on its key (not there yet, or gone), if any.
    fn unmatched(&self) -> anyhow::Result<Option<String>>;
    fn totals(&self) -> StreamTotals;
    fn lost(&self) -> u64;
}

struct Sender<S: Stream> {
    stream: StreamRef,
    inbox: Inbox<S>,
    /// One publisher per reading host.
    publishers: Vec<(String, zenoh::pubsub::Publisher<'static>)>,
    totals: std::cell::RefCell<StreamTotals>,
}

impl<S: Stream> Forwarding for Sender<S>
where
    S::Header: Plain,
    S::Record: Plain,
{
    fn pump(&self, rt: &StageRuntime) -> anyhow::Result<bool> {
        let mut ended = false;
        let mut totals = self.totals.borrow_mut();
        while let Some(msg) = self.inbox.receive()? {
            let start = monotonic_ns();
            let mut header = *msg.header();
            header.stream_mut().count = msg.records().len() as u32;
            // One copy out of shared memory; each reading host's put shares it.
            let payload = zenoh::bytes::ZBytes::from(bytes_of(msg.records()).to_vec());
            let att = zenoh::bytes::ZBytes::from(attachment::<S>(&header, totals.messages));
            for (to, publisher) in &self.publishers {
                totals.bytes += (payload.len() + att.len()) as u64;
                publisher
                    .put(payload.clone())
                    .attachment(att.clone())
                    .wait()
                    .map_err(|e| anyhow!("{}: cannot send to host {to}: {e}", publisher.key_expr()))?;
            }
            totals.messages += 1;
            if msg.is_end() {
                ended = true;
            } else {
                rt.arrived(self.stream.view, &msg)?;
                rt.work(header.stream().frame, start, monotonic_ns())?;
            }
        }
        Ok(ended)
    }

    fn listener(&self) -> &iceoryx2::port::listener::Listener<ipc::Service> {
        self.inbox.listener()
    }

    fn unmatched(&self) -> anyhow::Result<Option<String>> {
        for (to, publisher) in &self.publishers {
            let status = publisher
                .matching_status()
                .wait()
                .map_err(|e| anyhow!("{}: {e}", publisher.key_expr()))?;
            if !status.matching() {
                return Ok(Some(to.clone()));
            }
        }
        Ok(None)
    }

    fn totals(&self) -> StreamTotals {
        self.totals.borrow().clone()
    }

    fn lost(&self) -> u64 {
        self.inbox.lost()
    }
}

pub(super) fn sender<S: Stream>(
    rt: &StageRuntime,
    session: &zenoh::Session,
    args: &BridgeArgs,
    out: &Outgoing,
) -> anyhow::Result<Box<dyn Forwarding>>
where
    S::Header: Plain,
    S::Record: Plain,
{
    let mut publishers = Vec::new();
    for to in &out.to {
        let key = data_key(&args.session, &args.host, to, &out.stream);
        let publisher = session
            .declare_publisher(key.clone())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow!("{key}: cannot declare the publisher: {e}"))?;
        publishers.push((to.clone(), publisher));
    }
    Ok(Box::new(Sender::<S> {
        stream: out.stream,
        inbox: rt.inbox::<S>(out.stream.view)?,
        publishers,
        totals: std::cell::RefCell::new(StreamTotals {
            stream: out.stream.to_string(),
            key: data_key(&args.session, &args.host, &out.to.join("+"), &out.stream),
            ..StreamTotals::default()
        }),
    }))
}

//! The bridge's way in: other hosts' streams published in this host's shared memory by one
//! receiving thread, in order per key, with their stamps moved into this host's clock.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use anyhow::bail;
use crowdtrack_shared::messages::{Plain, Stamps, copy_from_bytes, monotonic_ns};
use crowdtrack_shared::transport::{Header, Outbox, RunPrefix, SEND_TIMEOUT, Side, Stream, open_node};
use crowdtrack_shared::with_record_stream;
use iceoryx2::prelude::*;

use super::wire::{Incoming, StreamRef, data_key, decode};
use super::{ClockOffset, StreamTotals};

/// A remote stream coming in, published here.
pub(super) trait Delivering {
    /// Publishes one sample; `Some(frame, sent_ns, work_start_ns)` for a data message, `None`
    /// for the end marker.
    fn deliver(&mut self, sample: &zenoh::sample::Sample) -> anyhow::Result<Option<(u32, u64, u64)>>;
    fn totals(&self) -> StreamTotals;
}

struct Receiving<S: Stream> {
    spec: Incoming,
    outbox: Outbox<S>,
    clock: ClockOffset,
    /// Local readers connected (waited for once, before the first message).
    readers_ready: bool,
    deadline: Instant,
    next_number: u64,
    totals: StreamTotals,
    stop: Arc<AtomicBool>,
}

impl<S: Stream> Delivering for Receiving<S>
where
    S::Header: Plain,
    S::Record: Plain,
{
    fn deliver(&mut self, sample: &zenoh::sample::Sample) -> anyhow::Result<Option<(u32, u64, u64)>> {
        let start = monotonic_ns();
        let payload = sample.payload().to_bytes();
        let att = sample.attachment().map(|a| a.to_bytes());
        let arrived = decode::<S>(&self.totals.key, att.as_deref(), payload.len())?;
        if arrived.number != self.next_number {
            self.totals.lost += arrived.number.saturating_sub(self.next_number);
            bail!(
                "{}: message {} arrived where {} was due: messages between the hosts were lost or reordered",
                self.totals.key,
                arrived.number,
                self.next_number
            );
        }
        self.next_number = arrived.number + 1;
        self.totals.messages += 1;
        self.totals.bytes += (payload.len() + att.as_ref().map_or(0, |a| a.len())) as u64;
        while !self.readers_ready {
            if self.stop.load(Ordering::Relaxed) {
                bail!("stopped while waiting for the local readers of {}", self.spec.stream);
            }
            if self.outbox.subscribers() >= self.spec.subscribers {
                self.readers_ready = true;
            } else if Instant::now() > self.deadline {
                bail!(
                    "{}: {} of the {} local reader(s) of {} connected in time",
                    self.outbox.name(),
                    self.outbox.subscribers(),
                    self.spec.subscribers,
                    self.spec.stream
                );
            } else {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        let mut header = arrived.header;
        let s = header.stream().stamps;
        let local = |t: u64| self.clock.local(t);
        header.stream_mut().stamps = Stamps {
            source_ns: local(s.source_ns),
            received_ns: local(s.received_ns),
            work_start_ns: local(s.work_start_ns),
            work_end_ns: local(s.work_end_ns),
            sent_ns: local(s.sent_ns),
        };
        let end = header.stream().is_end();
        let frame = header.stream().frame;
        let sent = header.stream().stamps.sent_ns;
        self.outbox
            .forward(&header, arrived.count, |records| copy_from_bytes(records, &payload))?;
        Ok((!end).then_some((frame, sent, start)))
    }

    fn totals(&self) -> StreamTotals {
        self.totals.clone()
    }
}

pub(super) fn receiving<S: Stream>(
    node: &Node<ipc::Service>,
    prefix: &RunPrefix,
    args: &InboundArgs,
    spec: &Incoming,
) -> anyhow::Result<Box<dyn Delivering>>
where
    S::Header: Plain,
    S::Record: Plain,
{
    let outbox = Outbox::<S>::open_side(node, prefix, spec.stream.view, args.side, 64, true, SEND_TIMEOUT)?;
    Ok(Box::new(Receiving::<S> {
        spec: spec.clone(),
        outbox,
        clock: args.clocks[&spec.from],
        readers_ready: spec.subscribers == 0,
        deadline: args.deadline,
        next_number: 0,
        totals: StreamTotals {
            stream: spec.stream.to_string(),
            key: data_key(&args.session, &spec.from, &args.host, &spec.stream),
            ..StreamTotals::default()
        },
        stop: args.stop.clone(),
    }))
}

/// One received message's timing, reported by the main thread (which owns the timing port).
pub(super) struct Delivered {
    pub(super) stream: StreamRef,
    pub(super) frame: u32,
    pub(super) sent_ns: u64,
    pub(super) start_ns: u64,
    pub(super) end_ns: u64,
}

/// The hosts that left the session (their liveliness token went), and since when.
pub(super) type Gone = Arc<std::sync::Mutex<BTreeMap<String, Instant>>>;

/// What the receiving thread needs.
pub(super) struct InboundArgs {
    pub(super) prefix: String,
    pub(super) node_name: String,
    pub(super) session: String,
    pub(super) host: String,
    pub(super) stop: Arc<AtomicBool>,
    pub(super) side: Side,
    pub(super) incoming: Vec<Incoming>,
    pub(super) clocks: BTreeMap<String, ClockOffset>,
    pub(super) deadline: Instant,
}

/// The receiving thread: its own iceoryx2 node and publishers (ports stay on the thread that
/// made them); publishes each sample the Zenoh callbacks queue, in order per key.
pub(super) fn inbound(
    args: InboundArgs,
    samples: Receiver<(usize, zenoh::sample::Sample)>,
    report: std::sync::mpsc::Sender<Delivered>,
    ports_ready: std::sync::mpsc::Sender<()>,
    gone: Gone,
) -> anyhow::Result<Vec<StreamTotals>> {
    let prefix = RunPrefix::new(&args.prefix)?;
    let node = open_node(&prefix, &args.node_name)?;
    let mut ports = Vec::new();
    for spec in &args.incoming {
        let port = with_record_stream!(
            spec.stream.kind,
            receiving(&node, &prefix, &args, spec),
            bail!(
                "{}: frames stay on their camera's host; timing stays with its launcher",
                spec.stream
            )
        )?;
        ports.push(port);
    }
    // Local stages decide whether to wait for a stream by whether it has a publisher: the
    // bridge reports ready only once these exist.
    let _ = ports_ready.send(());
    let mut ended = vec![false; ports.len()];
    while !ended.iter().all(|e| *e) {
        match samples.recv_timeout(Duration::from_millis(100)) {
            Ok((i, sample)) => match ports[i].deliver(&sample)? {
                Some((frame, sent_ns, start_ns)) => {
                    let _ = report.send(Delivered {
                        stream: args.incoming[i].stream,
                        frame,
                        sent_ns,
                        start_ns,
                        end_ns: monotonic_ns(),
                    });
                }
                None => ended[i] = true,
            },
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => bail!("the Zenoh session closed"),
        }
        // When a host leaves, what it sent before may still be queued: it is published first,
        // and the host is reported a second later if its streams have not ended by then.
        for (host, since) in gone.lock().expect("not poisoned").iter() {
            if since.elapsed() < Duration::from_secs(1) {
                continue;
            }
            let open: Vec<String> = args
                .incoming
                .iter()
                .zip(&ended)
                .filter(|(i, e)| !**e && &i.from == host)
                .map(|(i, _)| i.stream.to_string())
                .collect();
            if !open.is_empty() {
                bail!(
                    "host {host} left the session (its launcher or bridge died, or the network to it failed) before the end of {}",
                    open.join(", ")
                );
            }
        }
        if args.stop.load(Ordering::Relaxed) {
            break;
        }
    }
    Ok(ports.iter().map(|p| p.totals()).collect())
}

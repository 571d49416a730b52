//! `crowdtrack bridge`: the stage that joins a run's hosts. It forwards chosen local streams to
//! the other hosts over Zenoh and publishes the streams they send in this host's shared memory,
//! so the stages on either side see the same messages, headers, frame numbers and end markers
//! as on one host. Every stream it carries is lossless: Zenoh's blocking congestion control on
//! the way out, a bounded queue that holds Zenoh's receive thread back on the way in, and a
//! message number per key that counts anything lost. Stamps from another host are moved into
//! this host's clock by an offset measured at start ([`clock`]).

mod clock;
mod wire;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use crowdtrack_shared::messages::{Plain, Stamps, bytes_of, copy_from_bytes, monotonic_ns};
use crowdtrack_shared::transport::{
    Flow, Header, Inbox, Outbox, RunPrefix, SEND_TIMEOUT, Side, StageArgs, StageError, StageRuntime, Stream, Wake,
    open_node,
};
use crowdtrack_shared::with_record_stream;
use iceoryx2::prelude::*;
use serde::Serialize;
use zenoh::Wait;

pub use clock::ClockOffset;
pub use wire::{Incoming, Outgoing, StreamRef, check_chunk};

use wire::{alive_key, attachment, clock_key, data_key, decode};

pub const EXAMPLES: &str = "\
Examples (the launcher starts it on every host of a pipeline with [hosts]; by hand):
  crowdtrack bridge --prefix P --stage-name bridge --session s1 --host cams \\
      --listen tcp/10.10.0.1:7447 --connect tcp/10.10.0.2:7447 \\
      --send particles/0@fusion,appearance/0@fusion --receive feedback/0@fusion=1 --out runs/a";

/// What `crowdtrack bridge` takes.
#[derive(Debug, clap::Args)]
pub struct BridgeArgs {
    #[command(flatten)]
    pub stage: StageArgs,
    /// The session the hosts' launchers share: part of every key, so runs never cross.
    #[arg(long)]
    pub session: String,
    /// This host's name, as the pipeline's [hosts] table has it.
    #[arg(long)]
    pub host: String,
    /// Zenoh endpoints this host listens on, e.g. tcp/10.10.0.1:7447.
    #[arg(long, value_delimiter = ',')]
    pub listen: Vec<String>,
    /// Zenoh endpoints of the other hosts.
    #[arg(long, value_delimiter = ',')]
    pub connect: Vec<String>,
    /// Local streams sent to the hosts that read them: STREAM[/VIEW]@HOST[+HOST...], e.g.
    /// particles/0@fusion.
    #[arg(long, value_delimiter = ',')]
    pub send: Vec<Outgoing>,
    /// Streams from other hosts published here: STREAM[/VIEW]@HOST=SUBSCRIBERS, the number of
    /// local readers to wait for before the first message (one published earlier is lost).
    #[arg(long, value_delimiter = ',')]
    pub receive: Vec<Incoming>,
    /// How long to wait for the other hosts (their subscribers and clocks) and for local
    /// readers, seconds.
    #[arg(long, default_value_t = 60.0)]
    pub wait_s: f64,
    /// How long a send may wait for a host that takes nothing before the link to it is closed
    /// (Zenoh's blocking congestion control), seconds: the pipeline's stall timeout.
    #[arg(long, default_value_t = 60.0)]
    pub block_s: f64,
    /// Clock exchanges with each other host (the shortest round trip gives the offset).
    #[arg(long, default_value_t = 32)]
    pub clock_exchanges: usize,
    /// Writes DIR/bridge-<host>.json: clock offsets, messages and bytes per stream.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// What one stream carried, for bridge-<host>.json.
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct StreamTotals {
    pub stream: String,
    pub key: String,
    pub messages: u64,
    /// Payload and attachment bytes handed to Zenoh (its own framing not included).
    pub bytes: u64,
    /// Messages missing from the bridge's numbering (received streams only).
    pub lost: u64,
}

/// bridge-<host>.json.
#[derive(Debug, Serialize, serde::Deserialize)]
pub struct BridgeReport {
    pub host: String,
    pub session: String,
    /// Per other host: its clock's offset from this one's.
    pub clocks: BTreeMap<String, ClockOffset>,
    pub sent: Vec<StreamTotals>,
    pub received: Vec<StreamTotals>,
}

/// A local stream going out, to every host that reads it.
trait Forwarding {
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

fn sender<S: Stream>(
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

/// A remote stream coming in, published here.
trait Delivering {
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

fn receiving<S: Stream>(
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
struct Delivered {
    stream: StreamRef,
    frame: u32,
    sent_ns: u64,
    start_ns: u64,
    end_ns: u64,
}

/// The hosts that left the session (their liveliness token went), and since when.
type Gone = Arc<std::sync::Mutex<BTreeMap<String, Instant>>>;

/// What the receiving thread needs.
struct InboundArgs {
    prefix: String,
    node_name: String,
    session: String,
    host: String,
    stop: Arc<AtomicBool>,
    side: Side,
    incoming: Vec<Incoming>,
    clocks: BTreeMap<String, ClockOffset>,
    deadline: Instant,
}

/// The receiving thread: its own iceoryx2 node and publishers (ports stay on the thread that
/// made them); publishes each sample the Zenoh callbacks queue, in order per key.
fn inbound(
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

fn zenoh_config(args: &BridgeArgs) -> anyhow::Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| anyhow!("Zenoh configuration {key} = {value}: {e}"))
    };
    set(&mut config, "mode", "\"peer\"".into())?;
    set(&mut config, "scouting/multicast/enabled", "false".into())?;
    set(&mut config, "listen/endpoints", serde_json::to_string(&args.listen)?)?;
    set(&mut config, "connect/endpoints", serde_json::to_string(&args.connect)?)?;
    // A blocked send closes the link after this long (Zenoh's default is 5 s): as long as the
    // pipeline waits for a stalled stage.
    set(
        &mut config,
        "transport/link/tx/queue/congestion_control/block/wait_before_close",
        ((args.block_s * 1e6) as i64).to_string(),
    )?;
    Ok(config)
}

/// Runs the bridge until every stream it carries has ended (or SIGTERM).
pub fn run(args: BridgeArgs) -> anyhow::Result<()> {
    check_chunk(&args.session).context("--session")?;
    check_chunk(&args.host).context("--host")?;
    anyhow::ensure!(
        args.wait_s.is_finite() && args.wait_s > 0.0 && args.wait_s <= 3600.0,
        "--wait-s {} is not a number of seconds in (0, 3600]",
        args.wait_s
    );
    anyhow::ensure!(
        args.block_s.is_finite() && args.block_s > 0.0 && args.block_s <= 3600.0,
        "--block-s {} is not a number of seconds in (0, 3600]",
        args.block_s
    );
    anyhow::ensure!(
        (1..=10_000).contains(&args.clock_exchanges),
        "--clock-exchanges {} is not 1 to 10000",
        args.clock_exchanges
    );
    let deadline = Instant::now() + Duration::from_secs_f64(args.wait_s);
    let rt = StageRuntime::connect(&args.stage)?;
    let session = zenoh::open(zenoh_config(&args)?)
        .wait()
        .map_err(|e| anyhow!("cannot open the Zenoh session (listen {:?}): {e}", args.listen))?;
    let _clock = clock::serve(&session, &clock_key(&args.session, &args.host))?;
    // Other hosts see this one leave (a crash closes its link at once; a hung host is noticed
    // when Zenoh's link lease runs out).
    let _alive = session
        .liveliness()
        .declare_token(alive_key(&args.session, &args.host))
        .wait()
        .map_err(|e| anyhow!("cannot declare this host's liveliness token: {e}"))?;
    let gone = Gone::default();
    let mut watchers = Vec::new();
    // The hosts this one receives from: their clocks are measured, their leaving watched.
    let peers: std::collections::BTreeSet<String> = args.receive.iter().map(|r| r.from.clone()).collect();
    for host in &peers {
        let (gone, host) = (gone.clone(), host.clone());
        let key = alive_key(&args.session, &host);
        watchers.push(
            session
                .liveliness()
                .declare_subscriber(key.clone())
                .callback(move |sample| {
                    let mut gone = gone.lock().expect("not poisoned");
                    if sample.kind() == zenoh::sample::SampleKind::Delete {
                        gone.entry(host.clone()).or_insert_with(Instant::now);
                    } else {
                        gone.remove(&host);
                    }
                })
                .wait()
                .map_err(|e| anyhow!("{key}: cannot watch the host: {e}"))?,
        );
    }
    // Subscribers first: the other hosts wait for them before sending anything.
    let (queue, samples) = sync_channel::<(usize, zenoh::sample::Sample)>(1024);
    let mut subscribers = Vec::new();
    for (i, spec) in args.receive.iter().enumerate() {
        let key = data_key(&args.session, &spec.from, &args.host, &spec.stream);
        let queue = queue.clone();
        subscribers.push(
            session
                .declare_subscriber(key.clone())
                .callback(move |sample| {
                    // Blocks Zenoh's receive thread while the queue is full: back-pressure.
                    let _ = queue.send((i, sample));
                })
                .wait()
                .map_err(|e| anyhow!("{key}: cannot declare the subscriber: {e}"))?,
        );
    }
    drop(queue);
    let mut outgoing = Vec::new();
    for out in &args.send {
        outgoing.push(with_record_stream!(
            out.stream.kind,
            sender(&rt, &session, &args, out),
            bail!(
                "--send {}: frames stay on their camera's host; timing stays with its launcher",
                out.stream
            )
        )?);
    }
    let mut clocks = BTreeMap::new();
    for host in &peers {
        let offset = clock::measure(
            &session,
            &clock_key(&args.session, host),
            args.clock_exchanges,
            deadline,
        )?;
        eprintln!(
            "clock of host {host}: {:+.3} ms from this host's, within {:.3} ms ({} exchanges)",
            offset.offset_ns as f64 / 1e6,
            offset.uncertainty_ns as f64 / 1e6,
            offset.exchanges
        );
        clocks.insert(host.clone(), offset);
    }
    // Nothing may be sent before its reader on the other host exists: Zenoh drops a put that
    // no subscriber matches.
    for (o, out) in outgoing.iter().zip(&args.send) {
        while let Some(to) = o.unmatched()? {
            if Instant::now() > deadline {
                bail!(
                    "{}: host {to} did not subscribe to {} within {:.0} s (is its launcher running, with the same --session, and reachable?)",
                    data_key(&args.session, &args.host, &to, &out.stream),
                    out.stream,
                    args.wait_s
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let stop = Arc::new(AtomicBool::new(false));
    let (report, delivered) = std::sync::mpsc::channel::<Delivered>();
    let (ports_ready, ports_made) = std::sync::mpsc::channel::<()>();
    let inbound_args = InboundArgs {
        prefix: args.stage.prefix.clone(),
        node_name: format!("{}#{}-in", args.stage.stage_name, args.stage.stage_index),
        session: args.session.clone(),
        host: args.host.clone(),
        stop: stop.clone(),
        side: if args.stage.shadow { Side::Shadow } else { Side::Main },
        incoming: args.receive.clone(),
        clocks: clocks.clone(),
        deadline,
    };
    let thread_gone = gone.clone();
    let mut receiver: Option<JoinHandle<anyhow::Result<Vec<StreamTotals>>>> = Some(
        std::thread::Builder::new()
            .name("bridge-in".into())
            .spawn(move || inbound(inbound_args, samples, report, ports_ready, thread_gone))
            .context("starting the receiving thread")?,
    );
    if ports_made.recv().is_err() {
        // The thread ended before making its ports: its error says why.
        return match receiver.take().expect("started").join() {
            Ok(Err(e)) => Err(e.context("bridge: the receiving side")),
            _ => Err(anyhow!("bridge: the receiving thread ended before it started")),
        };
    }
    let mut received = Vec::new();
    let listeners: Vec<_> = outgoing.iter().map(|o| o.listener()).collect();
    rt.ready()?;
    let mut out_ended = vec![false; outgoing.len()];
    let mut handled = 0u64;
    let report_delivered = |rt: &StageRuntime, handled: &mut u64| -> Result<(), StageError> {
        while let Ok(d) = delivered.try_recv() {
            rt.edge(d.stream.kind, d.stream.view, d.frame, d.sent_ns, d.start_ns)?;
            rt.work(d.frame, d.start_ns, d.end_ns)?;
            *handled += 1;
        }
        Ok(())
    };
    let outcome = rt.run(&listeners, |wake| {
        for (i, o) in outgoing.iter().enumerate() {
            if o.pump(&rt).map_err(StageError::stage)? {
                out_ended[i] = true;
            }
        }
        if wake == Wake::Tick {
            for ((o, out), ended) in outgoing.iter().zip(&args.send).zip(&out_ended) {
                if *ended {
                    continue;
                }
                if let Some(to) = o.unmatched().map_err(StageError::stage)? {
                    return Err(StageError::stage(format!(
                        "host {to} left the session (its launcher or bridge died, or the network to it failed) before the end of {}, which it reads",
                        out.stream
                    )));
                }
            }
        }
        report_delivered(&rt, &mut handled)?;
        if receiver.as_ref().is_some_and(|r| r.is_finished()) {
            let result = receiver.take().expect("checked").join();
            report_delivered(&rt, &mut handled)?;
            match result {
                Ok(Ok(totals)) => received = totals,
                Ok(Err(e)) => return Err(StageError::stage(format!("{e:#}"))),
                Err(_) => return Err(StageError::stage("the receiving thread panicked")),
            }
        }
        Ok(if receiver.is_none() && out_ended.iter().all(|e| *e) {
            Flow::Finish
        } else {
            Flow::Continue
        })
    });
    stop.store(true, Ordering::Relaxed);
    if let Some(r) = receiver.take()
        && let Ok(Ok(totals)) = r.join()
    {
        received = totals;
    }
    let lost: u64 = outgoing.iter().map(|o| o.lost()).sum::<u64>() + received.iter().map(|t| t.lost).sum::<u64>();
    if let Some(dir) = &args.out {
        let report = BridgeReport {
            host: args.host.clone(),
            session: args.session.clone(),
            clocks,
            sent: outgoing.iter().map(|o| o.totals()).collect(),
            received,
        };
        let path = dir.join(format!("bridge-{}.json", args.host));
        std::fs::write(&path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    drop((subscribers, watchers));
    let _ = session.close().wait();
    rt.conclude(outcome, handled, lost)?;
    Ok(())
}

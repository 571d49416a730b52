//! `crowdtrack bridge`: the stage that joins a run's hosts. It forwards chosen local streams to
//! the other hosts over Zenoh and publishes the streams they send in this host's shared memory,
//! so the stages on either side see the same messages, headers, frame numbers and end markers
//! as on one host. Every stream it carries is lossless: Zenoh's blocking congestion control on
//! the way out, a bounded queue that holds Zenoh's receive thread back on the way in, and a
//! message number per key that counts anything lost. Stamps from another host are moved into
//! this host's clock by an offset measured at start ([`clock`]).

mod clock;
mod inbound;
mod outbound;
mod wire;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::sync_channel;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use crowdtrack_shared::transport::{Flow, Side, StageArgs, StageError, StageRuntime, Wake};
use crowdtrack_shared::with_record_stream;
use serde::Serialize;
use zenoh::Wait;

pub use clock::ClockOffset;
pub use wire::{Incoming, Outgoing, StreamRef, check_chunk};

use inbound::{Delivered, Gone, InboundArgs, inbound};
use outbound::sender;
use wire::{alive_key, clock_key, data_key};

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

//! `crowdtrack bench transport`: one-way latency of frames and small messages across processes
//! over iceoryx2 shared memory, and of the same frames over a Unix domain socket (the copying
//! baseline), measured in the same run by a receiver process.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use crowdtrack_shared::messages::{FrameHeader, PixelFormat, Stamps, monotonic_ns};
use crowdtrack_shared::transport::{
    Flow, FramesStream, Inbox, Outbox, RunPrefix, ServiceSettings, StageArgs, StageRuntime, StreamKind, StreamServices,
    TimingStream, TransportPlan, open_node, remove_run_files,
};
use serde::{Deserialize, Serialize};

use crate::launcher::latency::Durations;

#[derive(Debug, clap::Args)]
pub struct TransportArgs {
    /// Frame width in pixels (RGB, 3 bytes per pixel).
    #[arg(long, default_value_t = 768)]
    pub width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 576)]
    pub height: u32,
    /// Views: each publishes its own frame stream.
    #[arg(long, default_value_t = 3)]
    pub views: u16,
    /// Frames per view over shared memory.
    #[arg(long, default_value_t = 1000)]
    pub frames: u32,
    /// Frames (per view) and small messages per second.
    #[arg(long, default_value_t = 30.0)]
    pub rate: f64,
    /// Frames sent over the Unix socket baseline.
    #[arg(long, default_value_t = 300)]
    pub socket_frames: u32,
    /// Service prefix (default: unique per run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Let idle CPUs sleep deeply during the measurement. By default the benchmark holds
    /// /dev/cpu_dma_latency at 0 us (as cyclictest does) when it may, so wake-ups are not
    /// dominated by idle-state exits; `cpu_idle_held` in the report says whether it did.
    #[arg(long)]
    pub allow_deep_idle: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The receiver's measurements, sent back as JSON on its stdout.
#[derive(Debug, Default, Serialize, Deserialize)]
pub struct ReceiverReport {
    pub frames_received: u64,
    pub frames_lost: u64,
    pub small_received: u64,
    pub small_lost: u64,
    pub frame_p50_us: f64,
    pub frame_p99_us: f64,
    pub frame_max_us: f64,
    pub small_p50_us: f64,
    pub small_p99_us: f64,
    pub socket_frames_received: u64,
    pub socket_frame_p50_us: f64,
    pub socket_frame_p99_us: f64,
}

/// The benchmark's result.
#[derive(Debug, Serialize)]
pub struct TransportReport {
    pub frame_bytes: usize,
    pub views: u16,
    pub rate_hz: f64,
    pub frames_sent: u64,
    pub frames_lost: u64,
    pub frame_p50_us: f64,
    pub frame_p99_us: f64,
    pub frame_max_us: f64,
    pub small_sent: u64,
    pub small_lost: u64,
    pub small_p50_us: f64,
    pub small_p99_us: f64,
    pub socket_frames: u64,
    pub socket_frame_p50_us: f64,
    pub socket_frame_p99_us: f64,
    /// frame p50 / small p50: near 1 when latency does not depend on size.
    pub frame_over_small_p50: f64,
    /// socket frame p50 / shared-memory frame p50.
    pub socket_over_shm_p50: f64,
    /// Sender's time to loan a frame, write all its pixels and send it, p50: into a
    /// zero-filled loan ...
    pub frame_write_zeroed_p50_us: f64,
    /// ... and into an uninitialised loan (what the launcher does with decoded frames).
    pub frame_write_uninit_p50_us: f64,
    /// Whether /dev/cpu_dma_latency was held at 0 us (idle CPUs polled) during the run.
    pub cpu_idle_held: bool,
}

const SMALL_BYTES: usize = 64;

/// Runs the benchmark: the receiver is this executable's hidden `bench transport-receiver`.
pub fn run(args: &TransportArgs) -> anyhow::Result<TransportReport> {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be positive");
    }
    let prefix = match &args.prefix {
        Some(p) => RunPrefix::new(p)?,
        None => RunPrefix::unique(),
    };
    let dir = std::env::temp_dir().join(format!("crowdtrack-bench-{prefix}"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let hold = crate::cpu_latency::hold_if(!args.allow_deep_idle);
    let result = bench(args, &prefix, &dir, hold.is_some());
    drop(hold);
    let _ = std::fs::remove_dir_all(&dir);
    remove_run_files(&prefix);
    result
}

fn bench(
    args: &TransportArgs,
    prefix: &RunPrefix,
    dir: &std::path::Path,
    cpu_idle_held: bool,
) -> anyhow::Result<TransportReport> {
    let frame_bytes = args.width as usize * args.height as usize * 3;
    let node = open_node(prefix, "bench")?;
    let plan = |bytes| TransportPlan {
        stages: 1,
        max_in_flight: 6,
        frame_bytes: bytes,
        frames_may_be_skipped: false,
    };
    let mut services = Vec::new();
    // Views 0..n carry frames; view n carries the 64-byte messages.
    for v in 0..=args.views {
        let bytes = if v < args.views { frame_bytes } else { SMALL_BYTES };
        services.push(StreamServices::create::<FramesStream>(
            &node,
            prefix,
            Some(v),
            &ServiceSettings::of(StreamKind::Frames, &plan(bytes)),
        )?);
    }
    services.push(StreamServices::create::<TimingStream>(
        &node,
        prefix,
        None,
        &ServiceSettings::of(StreamKind::Timing, &plan(0)),
    )?);
    let timing = Inbox::<TimingStream>::open(&node, prefix, None)?;
    let outs = (0..=args.views)
        .map(|v| {
            Outbox::<FramesStream>::open(
                &node,
                prefix,
                Some(v),
                if v < args.views { frame_bytes } else { SMALL_BYTES },
                false,
                Duration::from_secs(5),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let socket_path = dir.join("baseline.sock");
    let socket = UnixListener::bind(&socket_path).with_context(|| format!("binding {}", socket_path.display()))?;
    let exe = std::env::current_exe()?;
    let mut child = Command::new(exe)
        .args(["bench", "transport-receiver", "--prefix", prefix.as_str(), "--socket"])
        .arg(&socket_path)
        .args([
            "--frame-views",
            &args.views.to_string(),
            "--frame-bytes",
            &frame_bytes.to_string(),
        ])
        .stdout(Stdio::piped())
        .spawn()
        .context("starting the receiver")?;
    // Wait for the receiver to be ready.
    let start = Instant::now();
    'ready: loop {
        while let Some(m) = timing.receive()? {
            if m.records()
                .first()
                .is_some_and(|r| r.kind == crowdtrack_shared::messages::TimingKind::Ready as u16)
            {
                break 'ready;
            }
        }
        if let Some(status) = child.try_wait()? {
            bail!("the receiver exited before it was ready ({status})");
        }
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            bail!("the receiver did not become ready within 10 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let progress = indicatif::ProgressBar::new(args.frames as u64 + args.socket_frames as u64);
    // A decoded frame's pixels, written into each frame loan.
    let pixels: Vec<u8> = (0..frame_bytes).map(|i| (i * 7 % 251) as u8).collect();
    let (mut write_zeroed, mut write_uninit) = (Durations::default(), Durations::default());
    let t0 = Instant::now();
    // Each period: one frame per view, then half a period later one small message on its own,
    // so both kinds meet a receiver that was asleep.
    for i in 0..args.frames {
        sleep_until(t0 + period * i);
        for (v, out) in outs.iter().enumerate() {
            let small = v == args.views as usize;
            if small {
                sleep_until(t0 + period * i + period / 2);
            }
            let len = if small { SMALL_BYTES } else { frame_bytes };
            // Headers that describe their payload exactly (inboxes check): a small message is
            // one grey row of SMALL_BYTES pixels.
            let header = |h: &mut FrameHeader| {
                if small {
                    (h.width, h.height, h.stride) = (SMALL_BYTES as u32, 1, SMALL_BYTES as u32);
                    h.pixel_format = PixelFormat::Grey8 as u32;
                } else {
                    (h.width, h.height, h.stride) = (args.width, args.height, 3 * args.width);
                    h.pixel_format = PixelFormat::Rgb8 as u32;
                }
            };
            if small {
                out.send(i + 1, len, Stamps::default(), |h: &mut FrameHeader, bytes| {
                    header(h);
                    bytes[0] = i as u8;
                })?;
                continue;
            }
            // Every frame is written whole in place, as a decoder does; even frames into a
            // zero-filled loan, odd ones into an uninitialised one.
            let started = monotonic_ns();
            if i % 2 == 0 {
                out.send(i + 1, len, Stamps::default(), |h: &mut FrameHeader, bytes| {
                    header(h);
                    bytes.copy_from_slice(&pixels);
                })?;
                write_zeroed.record(monotonic_ns() - started);
            } else {
                out.send_filled(i + 1, len, Stamps::default(), |h: &mut FrameHeader, bytes| {
                    header(h);
                    bytes.copy_from_slice(&pixels);
                    Ok::<(), std::convert::Infallible>(())
                })?
                .unwrap_or_else(|never| match never {});
                write_uninit.record(monotonic_ns() - started);
            }
        }
        progress.inc(1);
    }
    for out in &outs {
        out.send_end(args.frames)?;
    }
    // The copying baseline: the receiver connects once it has seen every end marker.
    let waiting = Instant::now();
    let mut stream = loop {
        match socket.accept() {
            Ok((stream, _)) => break stream,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if let Some(status) = child.try_wait()? {
                    bail!("the receiver exited before connecting to the socket ({status})");
                }
                if waiting.elapsed() > Duration::from_secs(30) {
                    bail!("the receiver did not connect to the socket within 30 s");
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(anyhow!(e).context("waiting for the receiver's socket connection")),
        }
    };
    stream.set_nonblocking(false)?;
    let frame = vec![7u8; frame_bytes];
    let t1 = Instant::now();
    for i in 0..args.socket_frames {
        sleep_until(t1 + period * i);
        stream.write_all(&monotonic_ns().to_le_bytes())?;
        stream.write_all(&frame)?;
        progress.inc(1);
    }
    drop(stream);
    progress.finish_and_clear();
    let output = child.wait_with_output()?;
    if !output.status.success() {
        bail!("the receiver failed ({})", output.status);
    }
    let r: ReceiverReport = serde_json::from_slice(&output.stdout).context("reading the receiver's report")?;
    drop((outs, timing, services));
    let frames_sent = args.frames as u64 * args.views as u64;
    Ok(TransportReport {
        frame_bytes,
        views: args.views,
        rate_hz: args.rate,
        frames_sent,
        frames_lost: frames_sent - r.frames_received,
        frame_p50_us: r.frame_p50_us,
        frame_p99_us: r.frame_p99_us,
        frame_max_us: r.frame_max_us,
        small_sent: args.frames as u64,
        small_lost: args.frames as u64 - r.small_received,
        small_p50_us: r.small_p50_us,
        small_p99_us: r.small_p99_us,
        socket_frames: r.socket_frames_received,
        socket_frame_p50_us: r.socket_frame_p50_us,
        socket_frame_p99_us: r.socket_frame_p99_us,
        frame_over_small_p50: r.frame_p50_us / r.small_p50_us,
        socket_over_shm_p50: r.socket_frame_p50_us / r.frame_p50_us,
        frame_write_zeroed_p50_us: write_zeroed.percentiles().p50_us,
        frame_write_uninit_p50_us: write_uninit.percentiles().p50_us,
        cpu_idle_held,
    })
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

#[derive(Debug, clap::Args)]
pub struct ReceiverArgs {
    #[command(flatten)]
    pub stage: StageArgs,
    /// The Unix socket of the copying baseline.
    #[arg(long)]
    pub socket: PathBuf,
    /// Frame streams (views) to receive; the next view index carries the small messages.
    #[arg(long)]
    pub frame_views: u16,
    #[arg(long)]
    pub frame_bytes: usize,
}

/// The receiver: measures every message's one-way latency (CLOCK_MONOTONIC at receipt minus
/// the sender's stamp), then the socket baseline, and prints a [`ReceiverReport`] as JSON.
pub fn receive(args: &ReceiverArgs) -> anyhow::Result<()> {
    let rt = StageRuntime::connect(&args.stage)?;
    let inboxes = (0..=args.frame_views)
        .map(|v| rt.inbox::<FramesStream>(Some(v)))
        .collect::<Result<Vec<_>, _>>()?;
    rt.ready()?;
    let (mut frames, mut small) = (Durations::default(), Durations::default());
    let (mut nframes, mut nsmall) = (0u64, 0u64);
    let listeners: Vec<_> = inboxes.iter().map(|i| i.listener()).collect();
    rt.run(&listeners, |_| {
        for (v, inbox) in inboxes.iter().enumerate() {
            while let Some(m) = inbox.receive()? {
                if m.is_end() {
                    continue;
                }
                let latency = m.received_ns.saturating_sub(m.header().stream.stamps.sent_ns);
                std::hint::black_box(m.records().first());
                if v == args.frame_views as usize {
                    small.record(latency);
                    nsmall += 1;
                } else {
                    frames.record(latency);
                    nframes += 1;
                }
            }
        }
        Ok(if inboxes.iter().all(|i| i.ended()) {
            Flow::Finish
        } else {
            Flow::Continue
        })
    })
    .map_err(|e| anyhow!("receiving: {e}"))?;
    let lost_frames: u64 = inboxes[..args.frame_views as usize].iter().map(|i| i.lost()).sum();
    let lost_small = inboxes[args.frame_views as usize].lost();
    // Socket baseline: 8-byte send stamp, then the frame, copied into our buffer.
    let mut stream =
        UnixStream::connect(&args.socket).with_context(|| format!("connecting to {}", args.socket.display()))?;
    let mut buf = vec![0u8; args.frame_bytes];
    let mut stamp = [0u8; 8];
    let mut socket = Durations::default();
    let mut nsocket = 0u64;
    while stream.read_exact(&mut stamp).is_ok() {
        stream.read_exact(&mut buf)?;
        socket.record(monotonic_ns().saturating_sub(u64::from_le_bytes(stamp)));
        nsocket += 1;
    }
    let (f, s, k) = (frames.percentiles(), small.percentiles(), socket.percentiles());
    let report = ReceiverReport {
        frames_received: nframes,
        frames_lost: lost_frames,
        small_received: nsmall,
        small_lost: lost_small,
        frame_p50_us: f.p50_us,
        frame_p99_us: f.p99_us,
        frame_max_us: f.max_us,
        small_p50_us: s.p50_us,
        small_p99_us: s.p99_us,
        socket_frames_received: nsocket,
        socket_frame_p50_us: k.p50_us,
        socket_frame_p99_us: k.p99_us,
    };
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

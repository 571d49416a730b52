//! One module per subcommand.

pub mod ablation;
pub mod cleanup;
pub mod demo;
mod eval;
mod ground_truth;
pub mod synth;

use crate::cli::{Cli, Command};

/// Runs the chosen subcommand.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::GroundTruth(args) => ground_truth::run(&args),
        Command::Run(args) => run_pipeline(&args),
        Command::Synth(args) => synth::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Ablation(args) => ablation::run(&args),
        Command::Cleanup(args) => cleanup::run(&args),
        Command::Stage(cmd) => crate::stages::run(cmd),
        Command::Bridge(args) => crate::bridge::run(args),
        Command::Bench(crate::cli::BenchCommand::Transport(args)) => bench_transport(&args),
        Command::Bench(crate::cli::BenchCommand::TransportReceiver(args)) => crate::bench::transport::receive(&args),
    }
}

fn run_pipeline(args: &crate::cli::RunArgs) -> anyhow::Result<()> {
    if let Some(fps) = args.fps.filter(|f| !(f.is_finite() && *f > 0.0)) {
        anyhow::bail!("--fps must be a positive number, got {fps}");
    }
    let summary = crate::launcher::run(&crate::launcher::RunOptions {
        pipeline: crate::launcher::builtin::resolve_pipeline(&args.pipeline, &args.out)?,
        out: args.out.clone(),
        fps: args.fps,
        live: args.live,
        sequence: args.sequence.clone(),
        prefix: args.prefix.clone(),
        json: args.json,
        hold_cpu_awake: args.low_latency,
        record: match &args.record {
            Some(list) => crate::launcher::recording::parse_streams(list)?,
            None => Vec::new(),
        },
        replay: args.replay.clone(),
        shadow: args
            .shadow
            .as_deref()
            .map(crate::launcher::shadow::ShadowRequest::parse)
            .transpose()?,
        host: args.host.clone(),
        session: args.session.clone(),
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let l = &summary.latency;
        println!(
            "{} frames x {} views in {:.2} s ({:.1} frames/s), {} track rows -> {}, {} inputs dropped",
            summary.frames,
            summary.views.len(),
            l.wall_s,
            l.frames_per_s,
            summary.track_rows,
            summary.tracks.display(),
            l.frames_dropped
        );
        if let Some(b) = &summary.bridge {
            for (host, c) in &b.clocks {
                println!(
                    "clock of host {host}: {:+.3} ms from this host's, within {:.3} ms",
                    c.offset_ns as f64 / 1e6,
                    c.uncertainty_ns as f64 / 1e6
                );
            }
            let bytes = |list: &[crate::bridge::StreamTotals]| list.iter().map(|t| t.bytes).sum::<u64>();
            println!(
                "bridge: {:.1} KiB per frame sent to other hosts, {:.1} KiB received, {} lost",
                bytes(&b.sent) as f64 / summary.frames.max(1) as f64 / 1024.0,
                bytes(&b.received) as f64 / summary.frames.max(1) as f64 / 1024.0,
                b.received.iter().map(|t| t.lost).sum::<u64>()
            );
        }
        for r in &summary.restarts {
            println!(
                "stage `{}` {} at {:.1} s: {} frame(s) lost, {}",
                r.stage,
                r.exit,
                r.at_s,
                r.frames_lost.len(),
                if r.restarted {
                    "restarted"
                } else {
                    "not restarted (its input had ended)"
                }
            );
        }
        if !summary.skipped_frames.is_empty() {
            println!(
                "{} frame(s) skipped: the pipeline was still busy when the next fell due (--live; listed in run.json)",
                summary.skipped_frames.len()
            );
        }
        if !summary.unusable_frames.is_empty() {
            println!(
                "{} frame(s) could not be decoded and were published without pixels (listed above and in run.json)",
                summary.unusable_frames.len()
            );
        }
    }
    Ok(())
}

fn bench_transport(args: &crate::bench::transport::TransportArgs) -> anyhow::Result<()> {
    let r = crate::bench::transport::run(args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let rows = vec![
        (
            "frame size",
            format!("{} bytes ({} views at {} Hz)", r.frame_bytes, r.views, r.rate_hz),
        ),
        ("frames sent / lost", format!("{} / {}", r.frames_sent, r.frames_lost)),
        (
            "frame p50 / p99 / max (shared memory)",
            format!(
                "{:.1} / {:.1} / {:.1} us",
                r.frame_p50_us, r.frame_p99_us, r.frame_max_us
            ),
        ),
        (
            "64-byte p50 / p99 (shared memory)",
            format!(
                "{:.1} / {:.1} us ({} sent, {} lost)",
                r.small_p50_us, r.small_p99_us, r.small_sent, r.small_lost
            ),
        ),
        (
            "frame p50 / p99 (Unix socket, copied)",
            format!(
                "{:.1} / {:.1} us ({} frames)",
                r.socket_frame_p50_us, r.socket_frame_p99_us, r.socket_frames
            ),
        ),
        ("frame p50 / 64-byte p50", format!("{:.2}", r.frame_over_small_p50)),
        (
            "socket p50 / shared-memory p50",
            format!("{:.1}x", r.socket_over_shm_p50),
        ),
        (
            "frame loan + write + send p50 (zeroed / uninitialised loan)",
            format!(
                "{:.1} / {:.1} us",
                r.frame_write_zeroed_p50_us, r.frame_write_uninit_p50_us
            ),
        ),
        (
            "idle CPUs",
            if r.cpu_idle_held {
                "polling (/dev/cpu_dma_latency held at 0 us)"
            } else {
                "may sleep deeply"
            }
            .to_string(),
        ),
    ];
    println!("{}", crate::report::two_columns(&rows));
    Ok(())
}

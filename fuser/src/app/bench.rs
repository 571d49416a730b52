//! `fuser bench`: time per frame of the fuser on one core, with generated views of a walking
//! crowd: every person seen by every view, N particles per tracker, 2N samples per person; and
//! apart, the revision of the written tracks (held back `report_lag_s`). The frame rate is 7
//! (PETS 2009) unless `--fps` says otherwise.

use std::time::Instant;

use fuser::synthetic::{cameras, crowd_frame, inputs, rng};
use fuser::{FrameSamples, Fuser, Revision};

use super::ConfigArgs;

pub const EXAMPLES: &str = "\
Examples:
  fuser bench
  fuser bench --views 3 --pedestrians 40 --particles 100 --frames 300 --json
  fuser bench --delta 0        # without the simulator's term (Eq. 11 not evaluated)
  fuser bench --fps 2.333      # a third of PETS 2009's frame rate";

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[arg(long, default_value_t = 3)]
    pub views: usize,
    #[arg(long, default_value_t = 40)]
    pub pedestrians: usize,
    /// Particles per tracker (N); the simulator gives 2N samples per pedestrian.
    #[arg(long, default_value_t = 100)]
    pub particles: usize,
    #[arg(long, default_value_t = 200)]
    pub frames: u32,
    #[command(flatten)]
    pub config: ConfigArgs,
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct Report {
    views: usize,
    pedestrians: usize,
    particles: usize,
    samples_per_pedestrian: usize,
    frames: u32,
    fps: f64,
    mean_reported: f64,
    mean_by_axes: f64,
    ms_per_frame_mean: f64,
    ms_per_frame_p50: f64,
    ms_per_frame_p99: f64,
    ms_per_frame_max: f64,
    /// The revision of the written tracks, per frame (not in the times above).
    revision_ms_per_frame_mean: f64,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=16).contains(&args.views),
        "--views must be 1 to 16, got {}",
        args.views
    );
    anyhow::ensure!(
        (1..=1000).contains(&args.pedestrians),
        "--pedestrians must be 1 to 1000"
    );
    anyhow::ensure!((1..=10_000).contains(&args.particles), "--particles must be 1 to 10000");
    anyhow::ensure!((1..=100_000).contains(&args.frames), "--frames must be 1 to 100000");
    let config = args.config.config()?;
    let fps = config.fps;
    let mut revision = Revision::new(&config, args.views);
    let mut fuser = Fuser::new(config, cameras(args.views));
    let (mut revision_s, mut written) = (0.0f64, 0u64);
    let mut r = rng(7);
    let (mut particles, mut samples) = (vec![Vec::new(); args.views], Vec::new());
    let mut times = Vec::with_capacity(args.frames as usize);
    let (mut reported, mut by_axes) = (0u64, 0u64);
    for f in 1..=args.frames {
        crowd_frame(
            &fuser,
            args.pedestrians,
            args.particles,
            f,
            &mut r,
            &mut particles,
            &mut samples,
        );
        let inputs = inputs(&particles, args.particles);
        let start = Instant::now();
        let out = fuser.step(
            f,
            &inputs,
            FrameSamples {
                samples: &samples,
                per_pedestrian: 2 * args.particles,
            },
        );
        times.push(start.elapsed().as_secs_f64() * 1e3);
        reported += out.stats.reported;
        by_axes += out.stats.by_axes;
        let start = Instant::now();
        revision.push(f, out, |w| written += w.tracks.len() as u64);
        revision_s += start.elapsed().as_secs_f64();
    }
    revision.finish(|w| written += w.tracks.len() as u64);
    anyhow::ensure!(
        written > 0 || reported == 0,
        "the revision wrote no rows of {reported} reported"
    );
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let q = |p: f64| sorted[((sorted.len() - 1) as f64 * p).round() as usize];
    let report = Report {
        views: args.views,
        pedestrians: args.pedestrians,
        particles: args.particles,
        samples_per_pedestrian: 2 * args.particles,
        frames: args.frames,
        fps,
        mean_reported: reported as f64 / args.frames as f64,
        mean_by_axes: by_axes as f64 / args.frames as f64,
        ms_per_frame_mean: times.iter().sum::<f64>() / times.len() as f64,
        ms_per_frame_p50: q(0.5),
        ms_per_frame_p99: q(0.99),
        ms_per_frame_max: q(1.0),
        revision_ms_per_frame_mean: revision_s * 1e3 / args.frames as f64,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
        t.set_header([
            "views x pedestrians x particles",
            "reported",
            "by axes",
            "mean ms",
            "p50 ms",
            "p99 ms",
            "max ms",
            "revision ms",
        ]);
        t.add_row([
            format!("{} x {} x {}", args.views, args.pedestrians, args.particles),
            format!("{:.1}", report.mean_reported),
            format!("{:.1}", report.mean_by_axes),
            format!("{:.3}", report.ms_per_frame_mean),
            format!("{:.3}", report.ms_per_frame_p50),
            format!("{:.3}", report.ms_per_frame_p99),
            format!("{:.3}", report.ms_per_frame_max),
            format!("{:.3}", report.revision_ms_per_frame_mean),
        ]);
        println!("{t}");
        println!(
            "one core, {} frames at {fps} frames/s; the simulator's {} samples per pedestrian in Eq. 11",
            args.frames,
            2 * args.particles
        );
    }
    Ok(())
}

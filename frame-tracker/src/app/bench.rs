//! `frame-tracker bench`: time per frame with N people walking across a 768x576 image, one
//! detection each per frame (a few missing), on one core.

use frame_tracker::synthetic::walking_people;
use frame_tracker::{FrameTracker, TimeBase};

use super::ConfigArgs;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[arg(long, default_value_t = 40)]
    pub targets: usize,
    #[arg(long, default_value_t = 300)]
    pub frames: u32,
    /// Frame rate the tracker reads the frames at, frames per second (its parameters are in
    /// seconds). The generated people move a fixed number of pixels per frame; the default, 7,
    /// is PETS 2009's rate.
    #[arg(long, default_value_t = 7.0)]
    pub fps: f64,
    /// Track with pixels (a generated 768x576 frame): every target's online boosting classifier
    /// scores its detections and particles and learns every associated frame.
    #[arg(long)]
    pub pixels: bool,
    #[command(flatten)]
    pub config: ConfigArgs,
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct Report {
    pixels: bool,
    targets: usize,
    particles: usize,
    frames: u32,
    mean_live_targets: f64,
    ms_per_frame_mean: f64,
    ms_per_frame_p50: f64,
    ms_per_frame_max: f64,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let config = args.config.config()?;
    let particles = config.particles;
    let time = TimeBase::new(args.fps).map_err(|e| anyhow::anyhow!("--fps: {e}"))?;
    let mut tracker = FrameTracker::new(config, 768, 576, time);
    let mut dets = Vec::new();
    let mut times = Vec::with_capacity(args.frames as usize);
    let mut live = 0usize;
    // A textured frame: blocks of colour with per-pixel variation (classifiers need contrast).
    let (w, h) = (768usize, 576usize);
    let rgb: Vec<u8> = (0..w * h * 3)
        .map(|i| {
            let (p, c) = (i / 3, i % 3);
            let (x, y) = (p % w, p / w);
            ((x / 24 * 37 + y / 48 * 91 + c * 53 + (x * 7 + y * 13) % 17) % 256) as u8
        })
        .collect();
    let px = frame_tracker::tracker::Pixels {
        rgb: &rgb,
        width: w,
        height: h,
    };
    for f in 1..=args.frames {
        walking_people(args.targets, f, &mut dets);
        let start = std::time::Instant::now();
        let (out, _) = tracker.step(f, &dets, args.pixels.then_some(&px), None);
        std::hint::black_box(out);
        times.push(start.elapsed().as_secs_f64() * 1000.0);
        live += tracker.targets().len();
    }
    // The first frames start the targets; measure the steady state.
    let steady: Vec<f64> = times[(times.len() / 10).min(10)..].to_vec();
    let mut sorted = steady.clone();
    sorted.sort_by(f64::total_cmp);
    let r = Report {
        pixels: args.pixels,
        targets: args.targets,
        particles,
        frames: args.frames,
        mean_live_targets: live as f64 / args.frames as f64,
        ms_per_frame_mean: steady.iter().sum::<f64>() / steady.len() as f64,
        ms_per_frame_p50: sorted[sorted.len() / 2],
        ms_per_frame_max: *sorted.last().unwrap(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.set_header(vec![
            "pixels",
            "targets",
            "particles",
            "live targets (mean)",
            "ms/frame mean",
            "p50",
            "max",
        ]);
        t.add_row(vec![
            if r.pixels { "yes" } else { "no" }.to_string(),
            r.targets.to_string(),
            r.particles.to_string(),
            format!("{:.1}", r.mean_live_targets),
            format!("{:.3}", r.ms_per_frame_mean),
            format!("{:.3}", r.ms_per_frame_p50),
            format!("{:.3}", r.ms_per_frame_max),
        ]);
        println!("{t}");
    }
    Ok(())
}

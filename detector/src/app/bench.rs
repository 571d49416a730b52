//! `detector bench`: frames per second of detection on real frames, per upscale and threads;
//! with `--calibration`, the full pyramid and the calibration-aware plan side by side.
//! Frames are decoded before timing (the upscale is read in place by the detector, so it is
//! timed, while `scripts/opencv/hog_bench.py` upscales before timing); each frame is detected
//! `--repeat` times and the median per frame is kept. `scripts/bench-detector.sh` runs OpenCV beside it.

use std::path::PathBuf;
use std::time::Instant;

use detector::hog::ImageView;
use detector::multiscale::{Detection, Workspace, detect_upscaled};
use serde::Serialize;

use super::frames::{self, Rgb};
use super::options::{DetectorOptions, PlanOptions, pool};

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Folder of frames (.jpg/.png).
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    #[command(flatten)]
    pub detector: DetectorOptions,
    #[command(flatten)]
    pub plan: PlanOptions,
    /// Frames used, spread evenly over the folder.
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Timed detections per frame (the median is kept).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Upscale factors to measure (pixel duplication), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub upscale: Vec<usize>,
    /// Thread counts to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    #[arg(long)]
    pub json: bool,
}

/// One measured setting.
#[derive(Debug, Serialize)]
pub struct BenchRow {
    /// `full` (every window of the pyramid) or `plan` (the calibration-aware plan's).
    pub mode: &'static str,
    /// Windows scored per frame.
    pub windows: usize,
    pub width: usize,
    pub height: usize,
    pub upscale: usize,
    pub threads: usize,
    pub frames: usize,
    pub ms_per_frame: f64,
    pub fps: f64,
    pub boxes_per_frame: f64,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.upscale.iter().all(|k| (1..=8).contains(k)),
        "--upscale {:?}: each must be 1 to 8",
        args.upscale
    );
    let hog = args.detector.hog()?;
    let params = args.detector.params();
    let files = frames::list(&args.frames)?;
    let count = args.count.clamp(1, files.len());
    let picked: Vec<&frames::FrameFile> = (0..count).map(|i| &files[i * files.len() / count]).collect();
    let decoded = picked
        .iter()
        .map(|f| frames::load(&f.path))
        .collect::<anyhow::Result<Vec<Rgb>>>()?;
    let mut rows = Vec::new();
    let modes = if args.plan.calibration.is_some() { 2 } else { 1 };
    let progress = indicatif::ProgressBar::new((modes * args.upscale.len() * args.threads.len() * count) as u64);
    for &k in &args.upscale {
        let size = (decoded[0].width * k, decoded[0].height * k);
        let plan = args.plan.plan(&hog, &params, size, k)?;
        let full_windows = detector::plan::pyramid_windows(&hog, size.0, size.1, &params);
        let mut settings = vec![("full", None)];
        if let Some(p) = &plan {
            settings.push(("plan", Some(p)));
        }
        for (&threads, (mode, planned)) in args.threads.iter().flat_map(|t| settings.iter().map(move |s| (t, s))) {
            let pool = pool(threads)?;
            let (mut ws, mut found) = (Workspace::default(), Vec::<Detection>::new());
            let (mut total_ms, mut boxes) = (0.0, 0usize);
            for img in &decoded {
                let view = ImageView {
                    width: img.width,
                    height: img.height,
                    channels: 3,
                    data: &img.data,
                };
                let mut times: Vec<f64> = (0..args.repeat.max(1))
                    .map(|_| {
                        let t = Instant::now();
                        pool.install(|| detect_upscaled(&hog, &view, k, &params, *planned, None, &mut ws, &mut found));
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .collect();
                times.sort_by(f64::total_cmp);
                total_ms += times[times.len() / 2];
                boxes += found.len();
                progress.inc(1);
            }
            let ms = total_ms / decoded.len() as f64;
            rows.push(BenchRow {
                mode,
                windows: planned.map_or(full_windows, |p| p.windows()),
                width: size.0,
                height: size.1,
                upscale: k,
                threads,
                frames: decoded.len(),
                ms_per_frame: ms,
                fps: 1e3 / ms,
                boxes_per_frame: boxes as f64 / decoded.len() as f64,
            });
        }
    }
    progress.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.set_header(vec![
            "size",
            "pyramid",
            "windows/frame",
            "threads",
            "frames",
            "ms/frame",
            "frames/s",
            "boxes/frame",
        ]);
        for r in &rows {
            t.add_row(vec![
                format!("{}x{}", r.width, r.height),
                r.mode.to_string(),
                r.windows.to_string(),
                r.threads.to_string(),
                r.frames.to_string(),
                format!("{:.1}", r.ms_per_frame),
                format!("{:.1}", r.fps),
                format!("{:.1}", r.boxes_per_frame),
            ]);
        }
        println!("{t}");
    }
    Ok(())
}

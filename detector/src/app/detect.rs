//! `detector detect`: every frame of a folder through multi-scale detection.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use crowdtrack_shared::geometry::BBox;
use detector::hog::ImageView;
use detector::multiscale::{Detection, Workspace, detect_upscaled};

use super::frames::{self, Rgb};
use super::options::{DetectorOptions, PlanCache, PlanOptions, pool};

#[derive(Debug, clap::Args)]
pub struct DetectArgs {
    /// Folder of frames (.jpg/.png, numbered by the digits in their names).
    #[arg(long, value_name = "DIR")]
    pub frames: PathBuf,
    #[command(flatten)]
    pub detector: DetectorOptions,
    #[command(flatten)]
    pub plan: PlanOptions,
    /// Upscale each frame by this integer factor (pixel duplication) before detecting; boxes
    /// are reported in the original frame's pixels.
    #[arg(long, default_value_t = 1)]
    pub upscale: usize,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Only the first N frames (after --every).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Only every Nth frame (the first, the N+1th, ...).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// JSON lines `{"frame": N, "boxes": [[x, y, w, h, score], ...]}` instead of MOTChallenge
    /// detections (`frame,-1,x,y,w,h,score,-1,-1,-1`).
    #[arg(long)]
    pub json: bool,
    /// Write here instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Report the person inside each window instead of the window: the middle 75% of its
    /// height (OpenCV's people windows have 16/128 margins) and 60% of its width, which is what
    /// tight annotations and trackers scored against them expect.
    #[arg(long)]
    pub person_boxes: bool,
}

/// The person a detection window holds ([`BBox::person_in_hog_window`]), score kept.
pub fn person_box([x, y, w, h, score]: [f64; 5]) -> [f64; 5] {
    let p = BBox::new(x, y, w, h).person_in_hog_window();
    [p.x, p.y, p.w, p.h, score]
}

pub fn run(args: &DetectArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=8).contains(&args.upscale),
        "--upscale {}: must be 1 to 8",
        args.upscale
    );
    anyhow::ensure!(args.every >= 1, "--every 0: must be at least 1 (every Nth frame)");
    let hog = args.detector.hog()?;
    let params = args.detector.params();
    let mut files: Vec<_> = frames::list(&args.frames)?
        .into_iter()
        .step_by(args.every.max(1))
        .collect();
    files.truncate(args.limit.unwrap_or(usize::MAX));
    let mut out: Box<dyn Write> = match &args.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    let pool = pool(args.threads)?;
    let progress = indicatif::ProgressBar::new(files.len() as u64);
    let (mut ws, mut found) = (Workspace::default(), Vec::<Detection>::new());
    let (mut boxes, mut detect_s) = (0usize, 0.0f64);
    let k = args.upscale;
    let mut plans = PlanCache::default();
    let (mut frame, mut unreadable) = (Rgb::default(), Vec::new());
    for f in &files {
        if let Err(e) = frames::load_into(&f.path, &mut frame) {
            // Reported and counted; the other frames are still detected.
            progress.suspend(|| eprintln!("frame {}: skipped: {e:#}", f.frame));
            unreadable.push(f.frame);
            progress.inc(1);
            continue;
        }
        let img = ImageView {
            width: frame.width,
            height: frame.height,
            channels: 3,
            data: &frame.data,
        };
        let (planned, _) = plans.for_size(&args.plan, &hog, &params, (img.width * k, img.height * k), k)?;
        let t = Instant::now();
        pool.install(|| detect_upscaled(&hog, &img, k, &params, planned, None, &mut ws, &mut found));
        detect_s += t.elapsed().as_secs_f64();
        boxes += found.len();
        let s = 1.0 / k as f64;
        let list = found.iter().map(|d| {
            let b = [
                d.x as f64 * s,
                d.y as f64 * s,
                d.w as f64 * s,
                d.h as f64 * s,
                d.score as f64,
            ];
            if args.person_boxes { person_box(b) } else { b }
        });
        if args.json {
            let list: Vec<[f64; 5]> = list.collect();
            writeln!(out, "{}", serde_json::json!({"frame": f.frame, "boxes": list}))?;
        } else {
            for b in list {
                writeln!(
                    out,
                    "{},-1,{},{},{},{},{:.6},-1,-1,-1",
                    f.frame, b[0], b[1], b[2], b[3], b[4]
                )?;
            }
        }
        progress.inc(1);
    }
    out.flush()?;
    progress.finish_and_clear();
    let windows = match plans.current() {
        Some(p) => format!(
            ", the plan scores {} of {} windows ({:.1}x fewer)",
            p.windows(),
            p.full_windows(),
            p.full_windows() as f64 / p.windows().max(1) as f64
        ),
        None => String::new(),
    };
    let detected = files.len() - unreadable.len();
    eprintln!(
        "{detected} frames, {boxes} boxes, {:.1} ms per frame detecting ({} threads, upscale {k}){windows}",
        detect_s * 1e3 / detected.max(1) as f64,
        pool.current_num_threads()
    );
    if !unreadable.is_empty() {
        anyhow::bail!(
            "{} of {} frames could not be decoded and have no detections (frames {}); the others' are written",
            unreadable.len(),
            files.len(),
            unreadable.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_person_box_is_the_windows_middle() {
        // A 64x128 window at (100, 50): the person is 38.4 x 96, its feet 16 px above the bottom.
        let p = super::person_box([100.0, 50.0, 64.0, 128.0, 2.5]);
        assert_eq!(p, [112.8, 66.0, 38.4, 96.0, 2.5]);
        assert_eq!(p[1] + p[3], 50.0 + 128.0 - 16.0);
    }
}

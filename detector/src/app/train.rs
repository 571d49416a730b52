//! `detector train`: a linear SVM on HOG descriptors of positive windows (annotated people, and
//! their mirror images) against random negative windows, then rounds of hard-negative mining
//! (windows the current model scores above 0 away from every person), saved as an OpenCV model
//! file that `HOGDescriptor.load` and this detector read.

use std::path::PathBuf;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::geometry::BBox;
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;
use detector::multiscale::{Detection, MultiScaleParams, Workspace, detect_multi_scale};
use detector::svm::{LinearSvm, SplitMix, SvmParams, train};
use detector::windows::{sample_window, window_around};
use rayon::prelude::*;

use super::frames::{self, Rgb};

#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Folder of frames (.jpg/.png, numbered by the digits in their names). Repeat it, with one
    /// --annotations each in the same order, to train on several views or sequences.
    #[arg(long, value_name = "DIR", required = true)]
    pub frames: Vec<PathBuf>,
    /// People in those frames: PETS 2009 XML or MOTChallenge CSV boxes.
    #[arg(long, value_name = "FILE", required = true)]
    pub annotations: Vec<PathBuf>,
    /// Only people at least this visible (MOT17 visibility column) are positives; all are kept
    /// out of the negatives.
    #[arg(long, value_name = "V", default_value_t = 0.0)]
    pub min_visibility: f64,
    /// First and last frame used (inclusive, MOTChallenge numbering).
    #[arg(long, default_value_t = 1)]
    pub first: u32,
    #[arg(long)]
    pub last: Option<u32>,
    /// Use every Nth frame of the range for positives and random negatives.
    #[arg(long, default_value_t = 2)]
    pub every: usize,
    /// Upscale frames by this factor (pixel duplication), as `detect --upscale` will.
    #[arg(long, default_value_t = 2)]
    pub upscale: usize,
    /// Smallest annotated person used as a positive, pixels tall (in the frame).
    #[arg(long, default_value_t = 40.0)]
    pub min_height: f64,
    /// Random negative windows per frame.
    #[arg(long, default_value_t = 10)]
    pub negatives_per_frame: usize,
    /// Hard-negative mining rounds after the first training.
    #[arg(long, default_value_t = 4)]
    pub rounds: usize,
    /// Mine every Nth frame of the range.
    #[arg(long, default_value_t = 2)]
    pub mine_every: usize,
    /// At most this many hard negatives added per round (the highest-scoring).
    #[arg(long, default_value_t = 6000)]
    pub max_hard: usize,
    /// SVM cost C.
    #[arg(long, default_value_t = 0.01)]
    pub c: f64,
    /// Seed of every random draw (negatives, SVM visiting order).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Model file written (OpenCV YAML).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// One training frame at its own size (windows are cut from it with coordinates divided by the
/// upscale; mining upscales it on the fly), and its people's windows in upscaled pixels.
struct TrainFrame {
    image: Rgb,
    /// Every annotated person's window, in upscaled pixels (kept out of the negatives).
    people: Vec<BBox>,
    /// The annotated boxes (frame pixels) good enough to be positives.
    positives: Vec<BBox>,
    /// Whether positives and random negatives come from it (every `--every`th frame), and
    /// whether hard negatives are mined in it (every `--mine-every`th).
    samples: bool,
    mine: bool,
}

fn overlaps_person(b: &BBox, people: &[BBox], max_iou: f64) -> bool {
    people.iter().any(|p| b.iou(p) > max_iou)
}

/// A window to describe: frame index, region (x, y, w, h) in upscaled pixels, mirrored.
type WindowRef = (usize, (f64, f64, f64, f64), bool);

/// Descriptors of windows of the training frames, in parallel, in input order.
fn descriptors(hog: &Hog, frames: &[TrainFrame], k: f64, windows: &[WindowRef]) -> Vec<f32> {
    let (ww, wh) = (hog.model().win_size.0 as usize, hog.model().win_size.1 as usize);
    let progress = indicatif::ProgressBar::new(windows.len() as u64);
    let out: Vec<Vec<f32>> = windows
        .par_iter()
        .map_init(Vec::new, |crop, &(f, region, flip)| {
            let img = &frames[f].image;
            let view = ImageView {
                width: img.width,
                height: img.height,
                channels: 3,
                data: &img.data,
            };
            let (x, y, w, h) = region;
            sample_window(&view, (x / k, y / k, w / k, h / k), ww, wh, flip, crop);
            progress.inc(1);
            hog.compute(&ImageView {
                width: ww,
                height: wh,
                channels: 3,
                data: crop,
            })
        })
        .collect();
    progress.finish_and_clear();
    out.concat()
}

pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.upscale >= 1 && args.every >= 1 && args.mine_every >= 1,
        "--upscale, --every and --mine-every must be at least 1"
    );
    anyhow::ensure!(
        args.frames.len() == args.annotations.len(),
        "give one --annotations per --frames ({} --frames, {} --annotations)",
        args.frames.len(),
        args.annotations.len()
    );
    let mut model = HogModel::default();
    model.svm_detector.clear();
    let hog = Hog::new(model.clone());
    let (ww, wh) = (model.win_size.0 as f64, model.win_size.1 as f64);
    let margin = 16.0 / 128.0;
    let k = args.upscale as f64;
    let last = args.last.unwrap_or(u32::MAX);
    // Only the frames used for samples or mining, from every source.
    let nth = |f: &frames::FrameFile, n: usize| ((f.frame - args.first) as usize).is_multiple_of(n);
    let mut frames: Vec<TrainFrame> = Vec::new();
    for (dir, annotations) in args.frames.iter().zip(&args.annotations) {
        let (table, _) = read_tracks(annotations).with_context(|| format!("annotations {}", annotations.display()))?;
        let files = frames::list(dir)?;
        let used: Vec<&frames::FrameFile> = files
            .iter()
            .filter(|f| f.frame >= args.first && f.frame <= last)
            .filter(|f| nth(f, args.every) || nth(f, args.mine_every))
            .collect();
        if used.is_empty() {
            bail!("{}: no frames numbered {}..={}", dir.display(), args.first, last);
        }
        eprintln!("loading {} frames of {}", used.len(), dir.display());
        let loaded: Vec<TrainFrame> = used
            .par_iter()
            .map(|f| {
                let image = frames::load(&f.path)?;
                let rows = table.frame(f.frame);
                let people = rows
                    .iter()
                    .filter_map(|r| r.bbox)
                    .map(|b| {
                        let (x, y, w, h) = window_around((b.x * k, b.y * k, b.w * k, b.h * k), ww / wh, margin);
                        BBox::new(x, y, w, h)
                    })
                    .collect();
                let positives = rows
                    .iter()
                    .filter(|r| r.visibility.is_none_or(|v| v >= args.min_visibility))
                    .filter_map(|r| r.bbox)
                    .collect();
                Ok(TrainFrame {
                    image,
                    people,
                    positives,
                    samples: nth(f, args.every),
                    mine: nth(f, args.mine_every),
                })
            })
            .collect::<anyhow::Result<_>>()?;
        frames.extend(loaded);
    }
    // Positives (and mirror images) and random negatives.
    let mut rng = SplitMix(args.seed);
    let (mut pos, mut neg) = (Vec::new(), Vec::new());
    for (i, f) in frames.iter().enumerate().filter(|(_, f)| f.samples) {
        for b in &f.positives {
            let inside =
                b.x >= 0.0 && b.y >= 0.0 && b.x + b.w <= f.image.width as f64 && b.y + b.h <= f.image.height as f64;
            if b.h >= args.min_height && inside {
                let region = window_around((b.x * k, b.y * k, b.w * k, b.h * k), ww / wh, margin);
                pos.push((i, region, false));
                pos.push((i, region, true));
            }
        }
        let (iw, ih) = (f.image.width as f64 * k, f.image.height as f64 * k);
        let mut added = 0;
        for _ in 0..args.negatives_per_frame * 50 {
            if added == args.negatives_per_frame {
                break;
            }
            let h = wh + rng.unit() * (ih.min(3.0 * wh) - wh);
            let w = h * ww / wh;
            if w > iw {
                continue;
            }
            let (x, y) = (rng.unit() * (iw - w), rng.unit() * (ih - h));
            if !overlaps_person(&BBox::new(x, y, w, h), &f.people, 0.1) {
                neg.push((i, (x, y, w, h), false));
                added += 1;
            }
        }
    }
    if pos.is_empty() {
        bail!(
            "{}: no annotated person of at least {} px in frames {}..={}",
            args.annotations
                .iter()
                .map(|a| a.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            args.min_height,
            args.first,
            last
        );
    }
    eprintln!(
        "{} positive windows (with mirror images), {} random negatives",
        pos.len(),
        neg.len()
    );
    let dim = hog.descriptor_len();
    let mut samples = descriptors(&hog, &frames, k, &pos);
    samples.extend(descriptors(&hog, &frames, k, &neg));
    let mut labels: Vec<bool> = std::iter::repeat_n(true, pos.len())
        .chain(std::iter::repeat_n(false, neg.len()))
        .collect();
    let params = SvmParams {
        c: args.c,
        seed: args.seed,
        ..SvmParams::default()
    };
    let mut svm = train(&samples, dim, &labels, &params);
    // Per round: hard negatives added, samples, SVM epochs, training accuracy.
    let mut rounds_report = vec![(
        0,
        labels.len(),
        svm.epochs,
        training_accuracy(&svm, &samples, dim, &labels),
    )];
    for round in 1..=args.rounds {
        model.svm_detector = svm.detector_vector();
        let current = Hog::new(model.clone());
        let mining = MultiScaleParams {
            group_threshold: 0,
            ..MultiScaleParams::default()
        };
        let progress = indicatif::ProgressBar::new(frames.iter().filter(|f| f.mine).count() as u64);
        // (score, frame index, region) of every hit away from the people.
        let mut hard: Vec<(f32, WindowRef)> = Vec::new();
        let (mut ws, mut found) = (Workspace::default(), Vec::<Detection>::new());
        let mut big = Rgb::default();
        for (i, f) in frames.iter().enumerate().filter(|(_, f)| f.mine) {
            frames::upscale_into(&f.image.data, f.image.width, f.image.height, args.upscale, &mut big);
            let view = ImageView {
                width: big.width,
                height: big.height,
                channels: 3,
                data: &big.data,
            };
            detect_multi_scale(&current, &view, &mining, &mut ws, &mut found);
            for d in &found {
                let b = BBox::new(d.x as f64, d.y as f64, d.w as f64, d.h as f64);
                if !overlaps_person(&b, &f.people, 0.3) {
                    hard.push((d.score, (i, (b.x, b.y, b.w, b.h), false)));
                }
            }
            progress.inc(1);
        }
        progress.finish_and_clear();
        hard.sort_by(|a, b| b.0.total_cmp(&a.0));
        hard.truncate(args.max_hard);
        if hard.is_empty() {
            eprintln!("round {round}: no hard negatives left");
            break;
        }
        let windows: Vec<WindowRef> = hard.iter().map(|&(_, w)| w).collect();
        samples.extend(descriptors(&hog, &frames, k, &windows));
        labels.extend(std::iter::repeat_n(false, windows.len()));
        svm = train(&samples, dim, &labels, &params);
        rounds_report.push((
            windows.len(),
            labels.len(),
            svm.epochs,
            training_accuracy(&svm, &samples, dim, &labels),
        ));
    }
    model.svm_detector = svm.detector_vector();
    std::fs::write(&args.out, model.to_yaml("hog")).with_context(|| format!("writing {}", args.out.display()))?;
    let mut t = comfy_table::Table::new();
    t.set_header(vec![
        "round",
        "hard negatives added",
        "samples",
        "SVM epochs",
        "training accuracy",
    ]);
    for (r, &(added, total, epochs, acc)) in rounds_report.iter().enumerate() {
        t.add_row(vec![
            r.to_string(),
            added.to_string(),
            total.to_string(),
            epochs.to_string(),
            format!("{acc:.4}"),
        ]);
    }
    println!("{t}");
    println!("model written to {}", args.out.display());
    Ok(())
}

fn training_accuracy(svm: &LinearSvm, samples: &[f32], dim: usize, labels: &[bool]) -> f64 {
    let right = labels
        .iter()
        .enumerate()
        .filter(|&(i, &l)| (svm.score(&samples[i * dim..(i + 1) * dim]) > 0.0) == l)
        .count();
    right as f64 / labels.len() as f64
}

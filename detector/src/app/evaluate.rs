//! `detector evaluate`: detections against annotated people on the ground plane. Each box's foot
//! point (bottom centre, or `--foot` of the height down) goes through the view's calibration to
//! the ground; per frame, detections and annotated feet are matched one to one (minimum total
//! distance, pairs within `--dist` metres), which gives precision and recall.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::eval::match_min_cost;
use crowdtrack_shared::geometry::{GroundPoint, ImagePoint, TsaiCamera};
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// Detections as `detector detect --json` writes them (JSON lines, one per frame; the frames
    /// listed are the frames evaluated).
    #[arg(long, value_name = "FILE")]
    pub detections: PathBuf,
    /// Annotated people: PETS 2009 XML or MOTChallenge CSV boxes of the same view.
    #[arg(long, value_name = "FILE")]
    pub annotations: PathBuf,
    /// The view's PETS 2009 (Tsai) calibration XML.
    #[arg(long, value_name = "FILE")]
    pub calibration: PathBuf,
    /// Largest ground distance of a match, metres.
    #[arg(long, default_value_t = 1.0)]
    pub dist: f64,
    /// Foot point at this fraction of the box height from its top (1 = bottom centre).
    #[arg(long, default_value_t = 1.0)]
    pub foot: f64,
    #[arg(long)]
    pub json: bool,
}

/// Precision and recall of one detection file.
#[derive(Debug, Serialize)]
pub struct Quality {
    pub frames: usize,
    pub detections: usize,
    pub people: usize,
    pub matched: usize,
    pub precision: f64,
    pub recall: f64,
    pub mean_matched_distance_m: f64,
}

/// Reads JSON lines `{"frame": N, "boxes": [[x, y, w, h, score], ...]}`; errors name the line.
pub fn read_json_lines(path: &Path) -> anyhow::Result<BTreeMap<u32, Vec<[f64; 5]>>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut frames = BTreeMap::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        #[derive(serde::Deserialize)]
        struct Line {
            frame: u32,
            boxes: Vec<[f64; 5]>,
        }
        let l: Line = serde_json::from_str(line)
            .with_context(|| format!("{}:{}: not a detection line", path.display(), k + 1))?;
        if frames.insert(l.frame, l.boxes).is_some() {
            bail!("{}:{}: frame {} appears twice", path.display(), k + 1, l.frame);
        }
    }
    if frames.is_empty() {
        bail!("{}: no detection lines", path.display());
    }
    Ok(frames)
}

pub fn evaluate(args: &EvaluateArgs) -> anyhow::Result<Quality> {
    let detections = read_json_lines(&args.detections)?;
    let (people, _) =
        read_tracks(&args.annotations).with_context(|| format!("annotations {}", args.annotations.display()))?;
    let camera = TsaiCamera::from_xml_file(&args.calibration)
        .with_context(|| format!("calibration {}", args.calibration.display()))?;
    let ground = |x: f64, y: f64| camera.pixel_to_ground(&ImagePoint::new(x, y));
    let (mut n_det, mut n_people, mut matched, mut dist_sum) = (0, 0, 0, 0.0);
    for (&frame, boxes) in &detections {
        let found: Vec<Option<GroundPoint>> = boxes
            .iter()
            .map(|b| ground(b[0] + b[2] / 2.0, b[1] + b[3] * args.foot))
            .collect();
        let truth: Vec<GroundPoint> = people
            .frame(frame)
            .iter()
            .filter_map(|r| r.bbox.and_then(|b| camera.pixel_to_ground(&b.foot())))
            .collect();
        let costs: Vec<f64> = truth
            .iter()
            .flat_map(|t| {
                found
                    .iter()
                    .map(move |f| f.map(|f| f.distance(t)).filter(|&d| d <= args.dist).unwrap_or(f64::NAN))
            })
            .collect();
        let pairs = match_min_cost(truth.len(), found.len(), &costs);
        n_det += found.len();
        n_people += truth.len();
        matched += pairs.len();
        dist_sum += pairs.iter().map(|&(t, f)| costs[t * found.len() + f]).sum::<f64>();
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(Quality {
        frames: detections.len(),
        detections: n_det,
        people: n_people,
        matched,
        precision: ratio(matched, n_det),
        recall: ratio(matched, n_people),
        mean_matched_distance_m: if matched == 0 { 0.0 } else { dist_sum / matched as f64 },
    })
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let q = evaluate(args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&q)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.set_header(vec![
            "frames",
            "detections",
            "people",
            "matched",
            "precision",
            "recall",
            "mean dist (m)",
        ]);
        t.add_row(vec![
            q.frames.to_string(),
            q.detections.to_string(),
            q.people.to_string(),
            q.matched.to_string(),
            format!("{:.3}", q.precision),
            format!("{:.3}", q.recall),
            format!("{:.3}", q.mean_matched_distance_m),
        ]);
        println!("{t}");
    }
    Ok(())
}

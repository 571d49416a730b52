//! `detector evaluate`: detections against annotated people, precision and recall from a one to
//! one matching per frame, in one of two protocols:
//! - ground plane (with `--calibration`): each box's foot point (bottom centre, or `--foot` of
//!   the height down) goes through the view's calibration to the ground; pairs within `--dist`
//!   metres, minimum total distance;
//! - image plane (`--iou T`, the Caltech pedestrian protocol of Dollar et al.): detection windows
//!   become person boxes (`--window-margin` of the window height above the head and below the
//!   feet removed), every box is standardised to aspect ratio 0.41 (width from height, same
//!   centre), pairs with IoU >= T, maximum total IoU.
//!
//! People less visible than `--min-visibility` (MOT17's visibility column) are "ignore" people:
//! not counted in recall, and detections matched to them are not false positives.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::eval::match_min_cost;
use crowdtrack_shared::geometry::{BBox, GroundPoint, ImagePoint, TsaiCamera};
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
    /// The view's PETS 2009 (Tsai) calibration XML: match on the ground plane.
    #[arg(long, value_name = "FILE", required_unless_present = "iou", conflicts_with = "iou")]
    pub calibration: Option<PathBuf>,
    /// Match in the image instead: standardised boxes with IoU at least this.
    #[arg(long, value_name = "T")]
    pub iou: Option<f64>,
    /// With --iou: the share of a detection window's height above the head (and below the
    /// feet); 16/128 for OpenCV's people windows, 0 for tight boxes.
    #[arg(long, default_value_t = 0.125)]
    pub window_margin: f64,
    /// Largest ground distance of a match, metres.
    #[arg(long, default_value_t = 1.0)]
    pub dist: f64,
    /// Foot point at this fraction of the box height from its top (1 = bottom centre).
    #[arg(long, default_value_t = 1.0)]
    pub foot: f64,
    /// People less visible than this (MOT17 visibility column) are not required: they do not
    /// count towards recall, and a detection matched to one is not a false positive.
    #[arg(long, value_name = "V", default_value_t = 0.0)]
    pub min_visibility: f64,
    /// Ground protocol: score inside this rectangle only (metres; a tracked area, or the
    /// `--area` a plan was made with). People whose feet are outside are not required (as with
    /// --min-visibility), and a detection whose foot is outside counts only when it is matched.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "calibration"
    )]
    pub area: Option<Vec<f64>>,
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
    /// Mean distance of matched pairs: metres on the ground plane, or 1 - IoU in the image.
    pub mean_matched_distance: f64,
}

/// Aspect ratio (width / height) every box is standardised to in the image protocol, as in
/// the Caltech pedestrian benchmark.
const STANDARD_ASPECT: f64 = 0.41;

fn standard_box(x: f64, y: f64, w: f64, h: f64) -> BBox {
    let sw = STANDARD_ASPECT * h;
    BBox::new(x + (w - sw) / 2.0, y, sw, h)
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
    let camera = match &args.calibration {
        Some(c) => Some(TsaiCamera::from_xml_file(c).with_context(|| format!("calibration {}", c.display()))?),
        None => None,
    };
    anyhow::ensure!(
        (0.0..0.5).contains(&args.window_margin),
        "--window-margin {} must be in [0, 0.5)",
        args.window_margin
    );
    let area = super::options::parse_area(args.area.as_deref())?;
    let inside = |g: &Option<GroundPoint>| area.is_none_or(|a| g.is_some_and(|g| g.within(&a)));
    let (mut n_det, mut n_people, mut matched, mut dist_sum) = (0, 0, 0, 0.0);
    for (&frame, boxes) in &detections {
        let rows = people.frame(frame);
        let truth_boxes: Vec<BBox> = rows.iter().filter_map(|r| r.bbox).collect();
        // Ground protocol: the detections' and the people's feet on the ground, once each.
        let (found_feet, truth_feet): (Vec<Option<GroundPoint>>, Vec<Option<GroundPoint>>) = match &camera {
            Some(c) => (
                boxes
                    .iter()
                    .map(|b| c.pixel_to_ground(&ImagePoint::new(b[0] + b[2] / 2.0, b[1] + b[3] * args.foot)))
                    .collect(),
                truth_boxes.iter().map(|b| c.pixel_to_ground(&b.foot())).collect(),
            ),
            None => (vec![None; boxes.len()], vec![None; truth_boxes.len()]),
        };
        let required: Vec<bool> = rows
            .iter()
            .filter(|r| r.bbox.is_some())
            .zip(&truth_feet)
            .map(|(r, g)| r.visibility.is_none_or(|v| v >= args.min_visibility) && inside(g))
            .collect();
        // Pair costs (NaN: not a pair) and, for the image protocol, IoU as 1 - cost.
        let costs: Vec<f64> = match (&camera, args.iou) {
            (Some(_), _) => truth_feet
                .iter()
                .flat_map(|t| {
                    found_feet.iter().map(move |f| match (t, f) {
                        (Some(t), Some(f)) => Some(f.distance(t)).filter(|&d| d <= args.dist).unwrap_or(f64::NAN),
                        _ => f64::NAN,
                    })
                })
                .collect(),
            (None, Some(min_iou)) => {
                let m = args.window_margin;
                let found: Vec<BBox> = boxes
                    .iter()
                    .map(|b| standard_box(b[0], b[1] + m * b[3], b[2], (1.0 - 2.0 * m) * b[3]))
                    .collect();
                let truth: Vec<BBox> = truth_boxes.iter().map(|b| standard_box(b.x, b.y, b.w, b.h)).collect();
                truth
                    .iter()
                    .flat_map(|t| {
                        found.iter().map(move |f| {
                            let iou = f.iou(t);
                            if iou >= min_iou { 1.0 - iou } else { f64::NAN }
                        })
                    })
                    .collect()
            }
            (None, None) => bail!("give --calibration (ground plane) or --iou (image plane)"),
        };
        let pairs = match_min_cost(truth_boxes.len(), boxes.len(), &costs);
        // Detections of people who need not be found are neither hits nor false positives.
        let excused = pairs.iter().filter(|&&(t, _)| !required[t]).count();
        // Detections outside the area count only when matched.
        let mut paired = vec![false; boxes.len()];
        for &(_, f) in &pairs {
            paired[f] = true;
        }
        let unmatched_outside = (0..boxes.len())
            .filter(|&f| !paired[f] && !inside(&found_feet[f]))
            .count();
        n_det += boxes.len() - excused - unmatched_outside;
        n_people += required.iter().filter(|&&r| r).count();
        matched += pairs.len() - excused;
        dist_sum += pairs
            .iter()
            .filter(|&&(t, _)| required[t])
            .map(|&(t, f)| costs[t * boxes.len() + f])
            .sum::<f64>();
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(Quality {
        frames: detections.len(),
        detections: n_det,
        people: n_people,
        matched,
        precision: ratio(matched, n_det),
        recall: ratio(matched, n_people),
        mean_matched_distance: if matched == 0 { 0.0 } else { dist_sum / matched as f64 },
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
            if args.iou.is_some() {
                "mean 1 - IoU"
            } else {
                "mean dist (m)"
            },
        ]);
        t.add_row(vec![
            q.frames.to_string(),
            q.detections.to_string(),
            q.people.to_string(),
            q.matched.to_string(),
            format!("{:.3}", q.precision),
            format!("{:.3}", q.recall),
            format!("{:.3}", q.mean_matched_distance),
        ]);
        println!("{t}");
    }
    Ok(())
}

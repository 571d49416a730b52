//! `crowdtrack eval`: CLEAR-MOT metrics of tracks against ground truth, one pair of files or
//! every sequence of a MOTChallenge folder layout ([`folders`]).

mod folders;
mod support;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{TrackFormat, TrackTable, feet_on_ground, read_tracks};
use crowdtrack_shared::eval::{
    EvalOptions, FeetAccuracy, Measure, MotMetrics, evaluate, evaluate_events, feet_accuracy,
};
use crowdtrack_shared::geometry::TsaiCamera;
use serde::Serialize;

use crate::cli::{EvalArgs, MeasureArgs};
use crate::report;

#[derive(Serialize)]
struct EvalReport<'a> {
    gt: String,
    hyp: String,
    measure: String,
    motp_definition: &'a str,
    /// What the inputs left undefined or unscored (also printed to stderr).
    warnings: Vec<String>,
    /// Rows whose feet could not be placed on the ground (above the horizon).
    dropped_rows: usize,
    /// py-motmetrics' keys at the top level (`mota`, `motp`, `idf1`, ...).
    #[serde(flatten)]
    metrics: MotMetrics,
    #[serde(skip_serializing_if = "Option::is_none")]
    feet_area: Option<FeetAccuracy>,
    /// With --links: the errors by supporting views and the misses by what stood near.
    #[serde(skip_serializing_if = "Option::is_none")]
    support: Option<support::SupportBreakdown>,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    if let (Some(gt), Some(hyp)) = (&args.gt_folder, &args.hyp_folder) {
        return folders::run(args, gt, hyp);
    }
    let (gt_path, hyp_path) = match (&args.gt, &args.hyp) {
        (Some(g), Some(h)) => (g, h),
        _ => bail!("give --gt and --hyp, or --gt-folder and --hyp-folder"),
    };
    let measure = measure(&args.measure, Measure::Euclidean { max_m: 1.0 })?;
    let camera = args
        .calibration
        .as_ref()
        .map(|p| TsaiCamera::from_xml_file(p).context("calibration (--calibration)"))
        .transpose()?;
    let (gt, gt_format) = read_tracks(gt_path).context("ground truth (--gt)")?;
    let (hyp, _) = read_tracks(hyp_path).context("hypothesis (--hyp)")?;
    let mut warnings = check_inputs(&gt, &hyp, gt_path, hyp_path, args.min_gt_confidence)?;
    warn(&warnings);
    if gt_format == TrackFormat::GroundCsv && measure.uses_boxes() {
        bail!(
            "{} holds ground-plane points; --iou needs image boxes (use --dist or --paper-radius)",
            gt_path.display()
        );
    }
    let mut dropped_rows = 0;
    let (gt_eval, hyp_eval) = if measure.uses_boxes() {
        (gt.clone(), hyp.clone())
    } else {
        let (g, dg) = on_ground(&gt, camera.as_ref(), gt_path)?;
        let (h, dh) = on_ground(&hyp, camera.as_ref(), hyp_path)?;
        dropped_rows = dg + dh;
        (g, h)
    };
    let options = EvalOptions {
        gt_min_confidence: args.min_gt_confidence,
    };
    let links = match (&args.links, &measure) {
        (None, _) => None,
        (Some(p), Measure::Euclidean { max_m }) => Some((support::read_links(p)?, *max_m)),
        (Some(_), _) => bail!("--links breaks down ground-plane matching: give --dist (not --iou or --paper-radius)"),
    };
    let scored = || format!("evaluating {} against {}", hyp_path.display(), gt_path.display());
    let (metrics, support) = match &links {
        None => (
            evaluate(&gt_eval, &hyp_eval, &measure, &options).with_context(scored)?,
            None,
        ),
        Some((links, max_m)) => {
            let (metrics, events) = evaluate_events(&gt_eval, &hyp_eval, &measure, &options).with_context(scored)?;
            let unlinked = hyp_eval
                .rows()
                .iter()
                .filter(|r| !links.contains_key(&(r.frame, r.id)))
                .count();
            if unlinked * 2 > hyp_eval.len() {
                let w = format!(
                    "{unlinked} of {} rows of {} have no link in {}: give the run's live tracks.csv (the revision renames ids)",
                    hyp_eval.len(),
                    hyp_path.display(),
                    args.links.as_ref().map_or(String::new(), |p| p.display().to_string())
                );
                warn(std::slice::from_ref(&w));
                warnings.push(w);
            }
            let b = support::breakdown(&gt_eval, &hyp_eval, &events, links, *max_m);
            (metrics, Some(b))
        }
    };
    let feet_area = match (&camera, args.feet_area) {
        (Some(cam), true) => {
            if !gt.has_boxes() {
                bail!(
                    "--feet-area needs image boxes in the ground truth; {} has none",
                    gt_path.display()
                );
            }
            Some(feet_accuracy(&gt, &hyp_eval, cam))
        }
        _ => None,
    };
    let report = EvalReport {
        gt: gt_path.display().to_string(),
        hyp: hyp_path.display().to_string(),
        measure: measure.describe(),
        motp_definition: measure.motp_definition(),
        warnings,
        dropped_rows,
        metrics,
        feet_area,
        support,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

/// Why the inputs cannot be scored (an error) or what they leave undefined (warnings): a ground
/// truth with no rows (at `min_confidence`) has nothing to score against; an empty hypothesis
/// is scored, every object missed, but its precision and MOTP are undefined.
fn check_inputs(
    gt: &TrackTable,
    hyp: &TrackTable,
    gt_path: &std::path::Path,
    hyp_path: &std::path::Path,
    min_confidence: f64,
) -> anyhow::Result<Vec<String>> {
    let considered = gt.rows().iter().filter(|r| r.confidence >= min_confidence).count();
    if gt.is_empty() {
        bail!(
            "{}: the ground truth has no rows; there is nothing to score against",
            gt_path.display()
        );
    }
    if considered == 0 {
        bail!(
            "{}: none of the ground truth's {} rows has a confidence of at least {min_confidence} (--min-gt-confidence); there is nothing to score against",
            gt_path.display(),
            gt.len()
        );
    }
    let mut warnings = Vec::new();
    if hyp.is_empty() {
        warnings.push(format!(
            "{}: the hypothesis has no rows: every object counts as missed; precision, MOTP and IDP are undefined (n/a)",
            hyp_path.display()
        ));
    }
    Ok(warnings)
}

/// Prints warnings to stderr.
fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// The measure the options choose, or `default` when they choose none.
fn measure(args: &MeasureArgs, default: Measure) -> anyhow::Result<Measure> {
    let positive = |name: &str, v: f64| -> anyhow::Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            bail!("--{name} must be a positive number, got {v}")
        }
    };
    Ok(match (args.iou, args.dist, args.paper_radius) {
        (Some(t), _, _) if t > 1.0 => bail!("--iou must be in (0, 1], got {t}"),
        (Some(t), _, _) => Measure::Iou {
            min_iou: positive("iou", t)?,
        },
        (_, Some(m), _) => Measure::Euclidean {
            max_m: positive("dist", m)?,
        },
        (_, _, Some(r)) => Measure::PaperRadius {
            radius_m: positive("paper-radius", r)?,
        },
        _ => default,
    })
}

/// The table with every row placed on the ground: as it is if it already has ground
/// positions, else its boxes' feet through the calibration.
fn on_ground(
    table: &TrackTable,
    camera: Option<&TsaiCamera>,
    path: &std::path::Path,
) -> anyhow::Result<(TrackTable, usize)> {
    if table.has_ground() {
        return Ok((table.clone(), 0));
    }
    match camera {
        Some(cam) if table.has_boxes() => Ok(feet_on_ground(table, cam)),
        _ => bail!(
            "{} has no ground-plane positions; give --calibration to place its boxes on the ground, or use --iou",
            path.display()
        ),
    }
}

fn print_table(r: &EvalReport) {
    let m = &r.metrics;
    let mut rows = vec![
        ("MOTA", report::percent(m.mota)),
        ("MOTP", format!("{:.4}  ({})", m.motp, r.motp_definition)),
        ("IDF1", report::percent(m.idf1)),
        ("precision", report::percent(m.precision)),
        ("recall", report::percent(m.recall)),
        ("false positives", m.num_false_positives.to_string()),
        ("misses", m.num_misses.to_string()),
        ("identity switches", m.num_switches.to_string()),
        ("fragmentations", m.num_fragmentations.to_string()),
        (
            "mostly tracked / partially / lost",
            format!("{} / {} / {}", m.mostly_tracked, m.partially_tracked, m.mostly_lost),
        ),
        (
            "objects / predictions / frames",
            format!("{} / {} / {}", m.num_objects, m.num_predictions, m.num_frames),
        ),
    ];
    if r.dropped_rows > 0 {
        rows.push(("rows not on the ground (dropped)", r.dropped_rows.to_string()));
    }
    if let Some(f) = &r.feet_area {
        rows.push(("feet-area accuracy (Eq. 14, pooled)", report::percent(f.pooled)));
        rows.push((
            "feet-area accuracy (mean per person)",
            report::percent(f.mean_per_person),
        ));
    }
    println!("{} vs {} ({})", r.hyp, r.gt, r.measure);
    println!("{}", report::two_columns(&rows));
    if let Some(s) = &r.support {
        let mut t = report::table(&["views supporting the row", "rows", "false positives", "of its rows"]);
        for v in &s.by_views {
            t.add_row(vec![
                v.views.to_string(),
                v.rows.to_string(),
                v.false_positives.to_string(),
                report::percent(v.false_positives as f64 / v.rows as f64),
            ]);
        }
        println!("{t}");
        let m = &s.misses;
        println!(
            "misses: {} placed too far off (a false positive within twice the distance), {} covered by another's match, {} with nothing near",
            m.misplaced, m.covered, m.untracked
        );
    }
}

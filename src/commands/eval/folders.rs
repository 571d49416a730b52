//! `crowdtrack eval --gt-folder DIR --hyp-folder DIR`: every sequence of the MOTChallenge /
//! TrackEval layout scored, then all of them combined, as py-motmetrics' `eval_motchallenge`
//! app does: ground truth `DIR/<SEQUENCE>/gt/gt.txt`, results `RESULTS/<SEQUENCE>.txt` (files
//! whose names start with `eval` are not results), paired by sequence name. Sequences on one
//! side only are not scored, and each is named in a warning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::eval::{EvalOptions, Measure, MotMetrics, evaluate};
use serde::Serialize;

use crate::cli::EvalArgs;
use crate::report;

/// One scored sequence.
#[derive(Serialize)]
struct SequenceScore {
    name: String,
    gt: String,
    hyp: String,
    #[serde(flatten)]
    metrics: MotMetrics,
}

#[derive(Serialize)]
struct FolderReport<'a> {
    gt_folder: String,
    hyp_folder: String,
    measure: String,
    motp_definition: &'a str,
    sequences: Vec<SequenceScore>,
    /// The sequences combined (py-motmetrics' OVERALL row).
    overall: MotMetrics,
    /// Ground-truth sequences without a results file, and results without ground truth.
    not_scored: Vec<String>,
    warnings: Vec<String>,
}

/// Sequence name -> `DIR/<name>/gt/gt.txt`, for every sequence folder that has one.
fn ground_truths(dir: &Path) -> anyhow::Result<BTreeMap<String, PathBuf>> {
    let mut found = BTreeMap::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("--gt-folder {}", dir.display()))? {
        let entry = entry.with_context(|| format!("--gt-folder {}", dir.display()))?;
        let gt = entry.path().join("gt").join("gt.txt");
        if gt.is_file() {
            found.insert(entry.file_name().to_string_lossy().into_owned(), gt);
        }
    }
    Ok(found)
}

/// Sequence name -> `DIR/<name>.txt`, for every `.txt` file not named `eval*`.
fn results(dir: &Path) -> anyhow::Result<BTreeMap<String, PathBuf>> {
    let mut found = BTreeMap::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("--hyp-folder {}", dir.display()))? {
        let path = entry.with_context(|| format!("--hyp-folder {}", dir.display()))?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if path.is_file() && path.extension().is_some_and(|e| e == "txt") && !name.starts_with("eval") {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            found.insert(stem, path);
        }
    }
    Ok(found)
}

pub(super) fn run(args: &EvalArgs, gt_dir: &Path, hyp_dir: &Path) -> anyhow::Result<()> {
    let measure = super::measure(&args.measure, Measure::Iou { min_iou: 0.5 })?;
    let gts = ground_truths(gt_dir)?;
    if gts.is_empty() {
        bail!("--gt-folder {}: no <SEQUENCE>/gt/gt.txt in it", gt_dir.display());
    }
    let hyps = results(hyp_dir)?;
    let mut not_scored = Vec::new();
    let mut warnings = Vec::new();
    for (name, path) in &hyps {
        if !gts.contains_key(name) {
            not_scored.push(name.clone());
            warnings.push(format!(
                "{}: no ground truth for sequence {name}; not scored",
                path.display()
            ));
        }
    }
    for (name, path) in &gts {
        if !hyps.contains_key(name) {
            not_scored.push(name.clone());
            warnings.push(format!(
                "{}: no results file {name}.txt in {}; sequence not scored",
                path.display(),
                hyp_dir.display()
            ));
        }
    }
    let options = EvalOptions {
        gt_min_confidence: args.min_gt_confidence,
    };
    let mut sequences = Vec::new();
    for (name, gt_path) in &gts {
        let Some(hyp_path) = hyps.get(name) else {
            continue;
        };
        let (gt, _) = read_tracks(gt_path).with_context(|| format!("ground truth of {name}"))?;
        let (hyp, _) = read_tracks(hyp_path).with_context(|| format!("results of {name}"))?;
        warnings.extend(super::check_inputs(
            &gt,
            &hyp,
            gt_path,
            hyp_path,
            args.min_gt_confidence,
        )?);
        let (gt, hyp) = if measure.uses_boxes() {
            (gt, hyp)
        } else {
            (
                super::on_ground(&gt, None, gt_path)?.0,
                super::on_ground(&hyp, None, hyp_path)?.0,
            )
        };
        let metrics = evaluate(&gt, &hyp, &measure, &options)
            .with_context(|| format!("evaluating {} against {}", hyp_path.display(), gt_path.display()))?;
        sequences.push(SequenceScore {
            name: name.clone(),
            gt: gt_path.display().to_string(),
            hyp: hyp_path.display().to_string(),
            metrics,
        });
    }
    if sequences.is_empty() {
        super::warn(&warnings);
        bail!(
            "no sequence has both ground truth in {} and results in {}",
            gt_dir.display(),
            hyp_dir.display()
        );
    }
    let overall = MotMetrics::combined(&sequences.iter().map(|s| s.metrics.clone()).collect::<Vec<_>>());
    super::warn(&warnings);
    let report = FolderReport {
        gt_folder: gt_dir.display().to_string(),
        hyp_folder: hyp_dir.display().to_string(),
        measure: measure.describe(),
        motp_definition: measure.motp_definition(),
        sequences,
        overall,
        not_scored,
        warnings,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

/// One row per sequence and the combined one, in py-motmetrics' summary columns.
fn print_table(r: &FolderReport) {
    let mut table = Table::new();
    table.load_preset(UTF8_FULL_CONDENSED);
    table.set_header(vec![
        "sequence", "IDF1", "IDP", "IDR", "Rcll", "Prcn", "GT", "MT", "PT", "ML", "FP", "FN", "IDs", "FM", "MOTA",
        "MOTP",
    ]);
    let row = |name: &str, m: &MotMetrics| {
        vec![
            name.to_string(),
            report::percent(m.idf1),
            report::percent(m.idp),
            report::percent(m.idr),
            report::percent(m.recall),
            report::percent(m.precision),
            m.num_unique_objects.to_string(),
            m.mostly_tracked.to_string(),
            m.partially_tracked.to_string(),
            m.mostly_lost.to_string(),
            m.num_false_positives.to_string(),
            m.num_misses.to_string(),
            m.num_switches.to_string(),
            m.num_fragmentations.to_string(),
            report::percent(m.mota),
            if m.motp.is_finite() {
                format!("{:.3}", m.motp)
            } else {
                "n/a".into()
            },
        ]
    };
    for s in &r.sequences {
        table.add_row(row(&s.name, &s.metrics));
    }
    table.add_row(row("OVERALL", &r.overall));
    println!(
        "{} vs {} ({}; MOTP: {})",
        r.hyp_folder, r.gt_folder, r.measure, r.motp_definition
    );
    println!("{table}");
}

//! `crowdtrack ground-truth`: ground-plane positions from one view's box annotations.

use std::fs::File;
use std::io::{BufWriter, Write};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{
    GroundDrops, compare_ground, feet_on_ground_counted, read_tracks, write_ground_csv,
};
use crowdtrack_shared::geometry::TsaiCamera;
use serde::Serialize;

use crate::cli::GroundTruthArgs;
use crate::report;

#[derive(Serialize)]
struct GroundTruthReport {
    annotations: String,
    out: String,
    rows_written: usize,
    /// Rows with no ground point: all of them, and by reason.
    rows_dropped: usize,
    dropped: GroundDrops,
    #[serde(skip_serializing_if = "Option::is_none")]
    agreement: Option<crowdtrack_shared::annotations::GroundAgreement>,
}

pub fn run(args: &GroundTruthArgs) -> anyhow::Result<()> {
    let camera = TsaiCamera::from_xml_file(&args.calibration).context("calibration (--calibration)")?;
    let (boxes, _) = read_tracks(&args.annotations).context("annotations (--annotations)")?;
    if !boxes.has_boxes() {
        bail!(
            "{} has no image boxes to place on the ground",
            args.annotations.display()
        );
    }
    let (ground, dropped) = feet_on_ground_counted(&boxes, &camera);
    let file = File::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut out = BufWriter::new(file);
    let skipped = write_ground_csv(&mut out, ground.rows()).and_then(|s| out.flush().map(|()| s));
    let written = ground.len() - skipped.with_context(|| format!("writing {}", args.out.display()))?;
    let agreement = match &args.compare {
        Some(path) => {
            let (other, _) = read_tracks(path).context("comparison table (--compare)")?;
            if !other.has_ground() {
                bail!("{} has no ground-plane positions to compare with", path.display());
            }
            Some(compare_ground(&ground, &other))
        }
        None => None,
    };
    let report = GroundTruthReport {
        annotations: args.annotations.display().to_string(),
        out: args.out.display().to_string(),
        rows_written: written,
        rows_dropped: dropped.total(),
        dropped,
        agreement,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    let mut rows = vec![
        ("rows written", report.rows_written.to_string()),
        (
            "rows dropped: no box / absurd box / feet above horizon",
            format!(
                "{} / {} / {}",
                dropped.no_box, dropped.absurd_box, dropped.above_horizon
            ),
        ),
    ];
    if let Some(a) = &report.agreement {
        rows.push(("pairs compared", a.matched.to_string()));
        rows.push((
            "distance mean / median",
            format!("{:.3} m / {:.3} m", a.mean_m, a.median_m),
        ));
        rows.push(("distance p95 / max", format!("{:.3} m / {:.3} m", a.p95_m, a.max_m)));
        rows.push((
            "only here / only there",
            format!("{} / {}", a.only_in_first, a.only_in_second),
        ));
    }
    println!("{} -> {}", report.annotations, report.out);
    println!("{}", report::two_columns(&rows));
    Ok(())
}

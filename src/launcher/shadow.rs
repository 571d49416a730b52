//! `crowdtrack run --shadow ROLE=COMMAND`: a second implementation of one stage runs beside the
//! pipeline's on the same inputs; its outputs go to the run's shadow services (nothing
//! downstream reads them), are written under `DIR/shadow/`, and the report sets the two stages'
//! latency and, where the sequence has ground truth, their scores side by side.

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{TrackRow, TrackTable, feet_on_ground, read_tracks};
use crowdtrack_shared::eval::{EvalOptions, Measure, MotMetrics, evaluate};
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::StreamKind;
use serde::Serialize;

use super::latency::{LatencyReport, StageLatency};
use super::pipeline::{Pipeline, StageSpec};

/// A view track is scored while it has gone at most this many seconds without a detection (the
/// frame tracker's default `report_missed_s`: one frame at 7 frames/s, none at 2.33).
pub const REPORT_MISSED_S: f64 = 0.2;

/// Ground distance of a match when scoring, metres (the docs' protocol for detections and tracks).
pub const MATCH_M: f64 = 1.0;

/// What `--shadow` asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowRequest {
    pub role: String,
    pub command: String,
}

impl ShadowRequest {
    /// `ROLE=COMMAND`.
    pub fn parse(s: &str) -> anyhow::Result<ShadowRequest> {
        match s.split_once('=') {
            Some((role, command)) if !role.trim().is_empty() && !command.trim().is_empty() => Ok(ShadowRequest {
                role: role.trim().to_string(),
                command: command.trim().to_string(),
            }),
            _ => bail!(
                "--shadow `{s}`: expected ROLE=COMMAND, e.g. detector='{{bin_dir}}/detector stage {{common}} --full-pyramid'"
            ),
        }
    }
}

/// The name of a role's shadow stage.
pub fn shadow_name(role: &str) -> String {
    format!("shadow-{role}")
}

/// Adds the shadow of `req.role` to the pipeline, with the role's views, outputs and niceness.
pub fn add_shadow(pipeline: &mut Pipeline, req: &ShadowRequest) -> anyhow::Result<()> {
    let Some(main) = pipeline.stages.iter().find(|s| s.name == req.role) else {
        bail!(
            "--shadow {}: {} has no stage `{}` (its stages: {})",
            req.role,
            pipeline.path.display(),
            req.role,
            pipeline
                .stages
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    };
    if main.outputs.is_empty() {
        bail!(
            "--shadow {}: stage `{}` of {} declares no `outputs`, so its shadow's cannot be set aside",
            req.role,
            req.role,
            pipeline.path.display()
        );
    }
    let shadow = StageSpec {
        name: shadow_name(&req.role),
        command: req.command.clone(),
        shadow: true,
        ..main.clone()
    };
    pipeline.stages.push(shadow);
    Ok(())
}

/// One side of the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowSide {
    pub stage: String,
    pub command: String,
    /// Work per frame: the median of the instances' p50s, the largest p99 (microseconds).
    pub work_p50_us: f64,
    pub work_p99_us: f64,
    pub dropped: u64,
    /// Detector role: every view's detections on the ground against the views' annotations.
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    /// Roles that publish tracks: the tracks against the sequence's ground truth; roles that
    /// publish particles: their view tracks against each view's annotations.
    pub mota: Option<f64>,
    pub idf1: Option<f64>,
}

/// The stage in the pipeline and its shadow, side by side.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowReport {
    pub role: String,
    pub main: ShadowSide,
    pub shadow: ShadowSide,
    /// How scores were computed, or why they were not.
    pub scoring: String,
}

/// What both sides produced, as the launcher collected it.
pub struct Outputs<'a> {
    pub detections: &'a [Vec<TrackRow>],
    pub tracks: &'a [TrackRow],
    /// A tracker role's view tracks, per view (boxes made of its particle sets).
    pub view_tracks: &'a [Vec<TrackRow>],
}

fn side(stage: &str, command: &str, latency: &LatencyReport) -> ShadowSide {
    let instances: Vec<&StageLatency> = latency
        .stages
        .iter()
        .filter(|s| s.stage == stage || s.stage.starts_with(&format!("{stage}-")))
        .collect();
    let mut p50: Vec<f64> = instances.iter().map(|s| s.work.p50_us).collect();
    p50.sort_by(f64::total_cmp);
    ShadowSide {
        stage: stage.into(),
        command: command.into(),
        work_p50_us: p50.get(p50.len() / 2).copied().unwrap_or(f64::NAN),
        work_p99_us: instances.iter().map(|s| s.work.p99_us).fold(f64::NAN, f64::max),
        dropped: instances.iter().map(|s| s.dropped).sum(),
        precision: None,
        recall: None,
        mota: None,
        idf1: None,
    }
}

fn in_range(table: &TrackTable, manifest: &SequenceManifest) -> TrackTable {
    TrackTable::from_rows(
        table
            .rows()
            .iter()
            .filter(|r| (manifest.first_frame..=manifest.last_frame).contains(&r.frame))
            .cloned()
            .collect(),
    )
}

/// Per-view boxes scored on the ground against each view's annotations, combined over views:
/// `hypothesis` makes view `v`'s rows into the table to score.
fn score_per_view(
    manifest: &SequenceManifest,
    views: &[String],
    hypothesis: impl Fn(usize) -> TrackTable,
) -> anyhow::Result<MotMetrics> {
    let mut parts = Vec::new();
    for (v, name) in views.iter().enumerate() {
        let spec = manifest.view(name).context("view of the run")?;
        let annotations = spec
            .annotations
            .as_ref()
            .with_context(|| format!("view {name} has no annotations"))?;
        let camera =
            TsaiCamera::from_xml_file(&spec.calibration).with_context(|| format!("calibration of view {name}"))?;
        let (gt, _) = read_tracks(annotations).with_context(|| format!("annotations of view {name}"))?;
        let gt = if gt.has_ground() {
            gt
        } else {
            feet_on_ground(&gt, &camera).0
        };
        let hyp = feet_on_ground(&hypothesis(v), &camera).0;
        parts.push(evaluate(
            &in_range(&gt, manifest),
            &hyp,
            &Measure::Euclidean { max_m: MATCH_M },
            &EvalOptions::default(),
        )?);
    }
    Ok(MotMetrics::combined(&parts))
}

fn rows_of(rows: &[Vec<TrackRow>], v: usize) -> &[TrackRow] {
    rows.get(v).map(|r| r.as_slice()).unwrap_or(&[])
}

/// Detections (HOG people windows, as every detector role publishes) scored per view on the
/// ground against the view's annotations, combined over views.
fn score_detections(
    rows: &[Vec<TrackRow>],
    manifest: &SequenceManifest,
    views: &[String],
) -> anyhow::Result<MotMetrics> {
    score_per_view(manifest, views, |v| {
        TrackTable::from_rows(
            rows_of(rows, v)
                .iter()
                .enumerate()
                .filter_map(|(i, r)| {
                    // Unique ids: CLEAR-MOT per frame is then plain detection matching.
                    Some(TrackRow::with_box(r.frame, i as i64, r.bbox?.person_in_hog_window()))
                })
                .collect(),
        )
    })
}

/// A tracker role's view tracks (boxes made of its particle sets, view-local ids) scored per
/// view on the ground against the view's annotations, combined over views.
fn score_view_tracks(
    rows: &[Vec<TrackRow>],
    manifest: &SequenceManifest,
    views: &[String],
) -> anyhow::Result<MotMetrics> {
    score_per_view(manifest, views, |v| TrackTable::from_rows(rows_of(rows, v).to_vec()))
}

fn score_tracks(rows: &[TrackRow], manifest: &SequenceManifest) -> anyhow::Result<MotMetrics> {
    let path = manifest
        .ground_truth
        .as_ref()
        .context("the sequence has no ground_truth")?;
    let (gt, _) = read_tracks(path).with_context(|| format!("ground truth {}", path.display()))?;
    Ok(evaluate(
        &in_range(&gt, manifest),
        &TrackTable::from_rows(rows.to_vec()),
        &Measure::Euclidean { max_m: MATCH_M },
        &EvalOptions::default(),
    )?)
}

/// The comparison of `role` and its shadow after a run.
pub fn compare(
    role: &StageSpec,
    shadow: &StageSpec,
    latency: &LatencyReport,
    manifest: &SequenceManifest,
    views: &[String],
    main_out: Outputs,
    shadow_out: Outputs,
) -> ShadowReport {
    let mut main = side(&role.name, &role.command, latency);
    let mut other = side(&shadow.name, &shadow.command, latency);
    let mut notes = Vec::new();
    let mut score = |scored: (anyhow::Result<MotMetrics>, anyhow::Result<MotMetrics>),
                     what: &str,
                     how: String,
                     set: fn(&mut ShadowSide, &MotMetrics)| match scored {
        (Ok(a), Ok(b)) => {
            set(&mut main, &a);
            set(&mut other, &b);
            notes.push(format!("{what}: {how}"));
        }
        (Err(e), _) | (_, Err(e)) => notes.push(format!("{what} not scored: {e:#}")),
    };
    let detection_rates =
        |s: &mut ShadowSide, m: &MotMetrics| (s.precision, s.recall) = (Some(m.precision), Some(m.recall));
    let track_scores = |s: &mut ShadowSide, m: &MotMetrics| (s.mota, s.idf1) = (Some(m.mota), Some(m.idf1));
    if role.outputs.contains(&StreamKind::Detections) {
        score(
            (
                score_detections(main_out.detections, manifest, views),
                score_detections(shadow_out.detections, manifest, views),
            ),
            "detections",
            format!(
                "person boxes of the HOG windows, feet on the ground, matched within {MATCH_M} m to each view's annotations"
            ),
            detection_rates,
        );
    }
    if role.outputs.contains(&StreamKind::Particles) {
        score(
            (
                score_view_tracks(main_out.view_tracks, manifest, views),
                score_view_tracks(shadow_out.view_tracks, manifest, views),
            ),
            "view tracks",
            format!(
                "each tracker's weighted mean foot point and box from its particles, while within {} s of a detection, feet on the ground, matched within {MATCH_M} m to each view's annotations",
                REPORT_MISSED_S
            ),
            |s, m| {
                (s.mota, s.idf1) = (Some(m.mota), Some(m.idf1));
                (s.precision, s.recall) = (Some(m.precision), Some(m.recall));
            },
        );
    }
    if role.outputs.contains(&StreamKind::Tracks) {
        score(
            (
                score_tracks(main_out.tracks, manifest),
                score_tracks(shadow_out.tracks, manifest),
            ),
            "tracks",
            format!("ground plane, within {MATCH_M} m of the sequence's ground truth"),
            track_scores,
        );
    }
    if notes.is_empty() {
        notes.push(format!(
            "outputs {} are not scored (detections, particles and tracks are)",
            role.outputs.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
        ));
    }
    ShadowReport {
        role: role.name.clone(),
        main,
        shadow: other,
        scoring: notes.join("; "),
    }
}

/// The comparison as a table for the terminal.
pub fn table(r: &ShadowReport) -> String {
    let ms = |us: f64| {
        if us.is_finite() {
            format!("{:.1} ms", us / 1e3)
        } else {
            "n/a".into()
        }
    };
    let pct = |v: Option<f64>| v.map_or("-".into(), crate::report::percent);
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED)
        .set_header(vec![
            format!("{} (shadow run)", r.role),
            "in the pipeline".into(),
            "shadow".into(),
        ]);
    let rows = [
        ("stage", r.main.stage.clone(), r.shadow.stage.clone()),
        ("work p50 per frame", ms(r.main.work_p50_us), ms(r.shadow.work_p50_us)),
        ("work p99 per frame", ms(r.main.work_p99_us), ms(r.shadow.work_p99_us)),
        (
            "inputs dropped",
            r.main.dropped.to_string(),
            r.shadow.dropped.to_string(),
        ),
        ("precision", pct(r.main.precision), pct(r.shadow.precision)),
        ("recall", pct(r.main.recall), pct(r.shadow.recall)),
        ("MOTA", pct(r.main.mota), pct(r.shadow.mota)),
        ("IDF1", pct(r.main.idf1), pct(r.shadow.idf1)),
    ];
    for (name, a, b) in rows {
        t.add_row(vec![name.to_string(), a, b]);
    }
    format!("{t}\n{}", r.scoring)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    const PIPE: &str = r#"
[[stage]]
name = "detector"
per_view = true
nice = 5
command = "{bin} stage replay-detector {common}"
outputs = ["detections", "confidence"]

[[stage]]
name = "fuser"
command = "{bin} stage feet-average {common}"
"#;

    #[test]
    fn a_shadow_copies_its_role_and_bad_requests_are_named() {
        let req = ShadowRequest::parse("detector={bin_dir}/detector stage {common} --x=1").unwrap();
        assert_eq!(req.role, "detector");
        assert_eq!(req.command, "{bin_dir}/detector stage {common} --x=1");
        for bad in ["detector", "=cmd", "detector=", ""] {
            assert!(
                ShadowRequest::parse(bad)
                    .unwrap_err()
                    .to_string()
                    .contains("ROLE=COMMAND"),
                "{bad}"
            );
        }
        let mut p = Pipeline::parse(PIPE, Path::new("p.toml")).unwrap();
        add_shadow(&mut p, &req).unwrap();
        let s = p.stages.last().unwrap();
        assert_eq!(
            (s.name.as_str(), s.per_view, s.nice, s.shadow),
            ("shadow-detector", true, 5, true)
        );
        assert_eq!(s.outputs, vec![StreamKind::Detections, StreamKind::Confidence]);
        let e = add_shadow(&mut p, &ShadowRequest::parse("tracker=x").unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("no stage `tracker`") && e.contains("detector, fuser"), "{e}");
        let e = add_shadow(&mut p, &ShadowRequest::parse("fuser=x").unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("declares no `outputs`"), "{e}");
    }
}

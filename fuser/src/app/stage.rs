//! `fuser stage`: the fuser role of the pipeline. Per frame t it waits for every view's
//! particle sets of t and, once the simulator runs, its samples for t (made from the tracks
//! of t - 1); fuses them; publishes the tracks of t (to the launcher and the simulator) and
//! each view's feedback (to that view's tracker, which waits for it before frame t + 1).
//! Writes each view's fused boxes as MOTChallenge files and a JSON summary (`--out DIR`).

use std::path::PathBuf;

use anyhow::Context;
use crowdtrack_shared::messages::{Stamps, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    FeedbackStream, Flow, FusionFrame, FusionInputs, Outbox, StageArgs, StageRuntime, TracksStream,
};
use fuser::{FrameSamples, Fuser, Revision, ViewParticles};

use super::ConfigArgs;
use super::outputs::Outputs;

pub const EXAMPLES: &str = "\
Example (in a pipeline file):
  command = \"{bin_dir}/fuser stage {common} --out {out}\"
  command = \"{bin_dir}/fuser stage {common} --out {out} --delta 0     # without the simulator\"
  command = \"{bin_dir}/fuser stage {common} --out {out} --correspondence annotations\"

With --out DIR it writes DIR/revised_tracks.csv (frame,id,x,y in metres: the fused tracks as
revised report_lag_s (9 s) later, when later identity decisions have corrected them; the live
tracks the launcher writes to DIR/tracks.csv are not revised), DIR/views/<view>/fused.txt
(MOTChallenge: the revised tracks' boxes in that view, frame,id,x,y,w,h,1,wx,wy,0 with wx, wy
in metres), DIR/links.csv (frame,
pedestrian, view, track: which view track supported which pedestrian), DIR/identity_events.csv
(frame, event, pedestrian, view, track, other: births, links, breaks, merges and ends) and
DIR/fuser.json (settings and
totals: pedestrians placed by axes or by one view, near-parallel pairs, births, identity
switches between view tracks and pedestrians).";

#[derive(Debug, clap::Args)]
pub struct StageCli {
    #[command(flatten)]
    pub stage: StageArgs,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Output folder for the per-view fused boxes and the summary.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The summary written to DIR/fuser.json.
#[derive(serde::Serialize)]
struct Summary<'a> {
    views: &'a [String],
    /// The tracked area, `[x0, y0, x1, y1]` metres, if any.
    area: Option<[f64; 4]>,
    delta: f64,
    sigma_sim_m: f64,
    /// The frame rate the configuration's times were converted with.
    fps: f64,
    correspondence: fuser::Correspondence,
    /// Frames fused with the simulator's samples.
    frames_with_samples: u64,
    #[serde(flatten)]
    stats: &'a fuser::RunStats,
    /// What the revision of the written tracks changed.
    revision: &'a fuser::RevisionStats,
}

pub fn run(args: &StageCli) -> anyhow::Result<()> {
    let mut config = args.config.config()?;
    let rt = StageRuntime::connect(&args.stage)?;
    let manifest = SequenceManifest::load(args.stage.manifest.as_ref().context("--manifest is required")?)?;
    if args.config.everywhere {
        config.area = None;
    } else if config.area.is_none() {
        config.area = manifest.area;
    }
    // Every time of the configuration is converted with the sequence's frame rate.
    if args.config.fps.is_none() {
        config.fps = manifest.fps;
    }
    config.validate().context("the manifest's fps")?;
    let names = &args.stage.views;
    anyhow::ensure!(!names.is_empty(), "--views names no view");
    let cameras = names
        .iter()
        .map(|v| {
            let spec = manifest
                .view(v)
                .with_context(|| format!("view {v} is not in the manifest"))?;
            crowdtrack_shared::geometry::TsaiCamera::from_xml_file(&spec.calibration)
                .with_context(|| format!("calibration of view {v}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let nviews = cameras.len();
    let mut revision = Revision::new(&config, nviews);
    let mut fuser = Fuser::new(config, cameras);
    let mut outputs = args.out.as_ref().map(|dir| Outputs::create(dir, names)).transpose()?;
    let inputs = FusionInputs::open(&rt, names)?;
    let tracks = rt.outbox::<TracksStream>(None, 64)?;
    let feedback: Vec<Outbox<FeedbackStream>> = (0..nviews)
        .map(|v| rt.outbox(Some(v as u16), 64))
        .collect::<Result<_, _>>()?;
    rt.ready()?;

    let (mut handled, mut with_samples, mut last_frame) = (0u64, 0u64, 0u32);
    let outcome = rt.run(&inputs.listeners(), |_| {
        inputs.receive(&rt)?;
        // Fuse complete frames in order (see FusionInputs for when a frame is complete).
        while let Some(input) = inputs.next() {
            let FusionFrame {
                frame,
                views,
                appearance,
                samples,
                source_ns,
                received_ns,
            } = &input;
            let start = monotonic_ns();
            let particles: Vec<ViewParticles> = views
                .iter()
                .zip(appearance)
                .map(|(m, a)| ViewParticles {
                    particles: m.records(),
                    per_tracker: m.header().particles_per_tracker as usize,
                    signatures: a.as_ref().map_or(&[], |a| a.records()),
                })
                .collect();
            let frame_samples = match samples {
                Some(s) => FrameSamples {
                    samples: s.records(),
                    per_pedestrian: s.header().samples_per_pedestrian as usize,
                },
                None => FrameSamples::NONE,
            };
            if !frame_samples.samples.is_empty() {
                with_samples += 1;
            }
            let out = fuser.step(*frame, &particles, frame_samples);
            let stamps = Stamps::work_done(*source_ns, *received_ns, start);
            tracks.send(*frame, out.tracks.len(), stamps, |_, recs| {
                recs.copy_from_slice(&out.tracks)
            })?;
            for (v, outbox) in feedback.iter().enumerate() {
                outbox.send(*frame, out.feedback[v].len(), stamps, |_, recs| {
                    recs.copy_from_slice(&out.feedback[v])
                })?;
            }
            rt.work(*frame, start, monotonic_ns())?;
            if let Some(o) = outputs.as_mut() {
                o.write_live(*frame, out);
                revision.push(*frame, out, |f| o.write_revised(f));
            }
            handled += 1;
            last_frame = *frame;
        }
        if inputs.finished() {
            let last = last_frame.max(inputs.first_frame().unwrap_or(0));
            tracks.send_end(last)?;
            for f in &feedback {
                f.send_end(last)?;
            }
            return Ok(Flow::Finish);
        }
        Ok(Flow::Continue)
    });
    let totals = *fuser.totals();
    eprintln!(
        "fused {} frames: {} pedestrian-frames by axes, {} by one view, {} by feet (axes near-parallel), {} births, {} returns, {} re-identified, {} merges, {} relinks",
        totals.frames,
        totals.totals.by_axes,
        totals.totals.one_view,
        totals.totals.parallel_fallback,
        totals.totals.births,
        totals.totals.returns,
        totals.totals.reidentified,
        totals.totals.merges,
        totals.totals.relinks
    );
    if let Some(mut o) = outputs {
        revision.finish(|f| o.write_revised(f));
        if let Err(e) = o.finish() {
            rt.fail();
            return Err(e);
        }
    }
    if let Some(dir) = &args.out {
        let c = fuser.config();
        let summary = Summary {
            views: names,
            area: c.area,
            delta: c.delta,
            sigma_sim_m: c.sigma_sim_m,
            fps: c.fps,
            correspondence: c.correspondence,
            frames_with_samples: with_samples,
            stats: &totals,
            revision: revision.stats(),
        };
        let path = dir.join("fuser.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(rt.conclude(outcome, handled, inputs.lost())?)
}

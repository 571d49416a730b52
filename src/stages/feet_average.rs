//! `crowdtrack stage feet-average`: the fuser role without principal axes: each tracker's
//! weighted particle feet go onto the ground through its view's calibration and the views'
//! positions of a pedestrian are averaged. Feedback projects the result back into every view.

use std::collections::HashMap;

use anyhow::Context;
use crowdtrack_shared::geometry::{GroundPoint, ImagePoint, TsaiCamera};
use crowdtrack_shared::messages::{Feedback, Stamps, Track, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{FeedbackStream, Flow, FusionInputs, Outbox, StageArgs, StageRuntime, TracksStream};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rt = StageRuntime::connect(&args.stage)?;
    let manifest = SequenceManifest::load(args.stage.manifest.as_ref().context("--manifest is required")?)?;
    let cameras = args
        .stage
        .views
        .iter()
        .map(|v| {
            let spec = manifest
                .view(v)
                .with_context(|| format!("view {v} is not in the manifest"))?;
            TsaiCamera::from_xml_file(&spec.calibration).with_context(|| format!("calibration of view {v}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let nviews = cameras.len();
    let inputs = FusionInputs::open(&rt, &args.stage.views)?;
    let tracks = rt.outbox::<TracksStream>(None, 64)?;
    let feedback: Vec<Outbox<FeedbackStream>> = (0..nviews)
        .map(|v| rt.outbox(Some(v as u16), 64))
        .collect::<Result<_, _>>()?;
    rt.ready()?;

    let mut last_position: HashMap<u32, (f64, f64)> = HashMap::new();
    let mut feet: Vec<(u32, f64, f64)> = Vec::new();
    let mut fused: Vec<Track> = Vec::new();
    let mut projected: Vec<Feedback> = Vec::new();
    let mut handled = 0u64;
    let mut last_frame = 0u32;

    let outcome = rt.run(&inputs.listeners(), |_| {
        inputs.receive(&rt)?;
        // Fuse complete frames in order (from the second frame on with the simulator's samples
        // if a simulator runs; they are not used here).
        while let Some(input) = inputs.next() {
            let frame = input.frame;
            let start = monotonic_ns();
            let (source_ns, received_ns) = (input.source_ns, input.received_ns);
            feet.clear();
            for (v, msg) in input.views.iter().enumerate() {
                let per = msg.header().particles_per_tracker.max(1) as usize;
                for chunk in msg.records().chunks_exact(per) {
                    let w: f64 = chunk.iter().map(|q| q.weight as f64).sum();
                    if w <= 0.0 {
                        continue;
                    }
                    let (x, y) = chunk.iter().fold((0.0, 0.0), |(x, y), q| {
                        (x + q.x as f64 * q.weight as f64, y + q.y as f64 * q.weight as f64)
                    });
                    if let Some(g) = cameras[v].pixel_to_ground(&ImagePoint::new(x / w, y / w)) {
                        feet.push((chunk[0].track_id, g.x, g.y));
                    }
                }
            }
            feet.sort_by_key(|f| f.0);
            fused.clear();
            for group in feet.chunk_by(|a, b| a.0 == b.0) {
                let n = group.len() as f64;
                let (x, y) = (
                    group.iter().map(|f| f.1).sum::<f64>() / n,
                    group.iter().map(|f| f.2).sum::<f64>() / n,
                );
                let (vx, vy) = last_position
                    .get(&group[0].0)
                    .map_or((0.0, 0.0), |&(px, py)| (x - px, y - py));
                fused.push(Track {
                    id: group[0].0,
                    _reserved: 0,
                    x,
                    y,
                    vx,
                    vy,
                });
            }
            for t in &fused {
                last_position.insert(t.id, (t.x, t.y));
            }
            let stamps = Stamps::work_done(source_ns, received_ns, start);
            tracks.send(frame, fused.len(), stamps, |_, out| out.copy_from_slice(&fused))?;
            for (v, out) in feedback.iter().enumerate() {
                // Project once into a reused buffer, then send what is visible in this view.
                projected.clear();
                projected.extend(fused.iter().filter_map(|t| {
                    let p = cameras[v].ground_to_pixel(&GroundPoint::new(t.x, t.y))?;
                    Some(Feedback {
                        track_id: t.id,
                        _reserved: 0,
                        u: p.x,
                        v: p.y,
                        x: t.x,
                        y: t.y,
                    })
                }));
                out.send(frame, projected.len(), stamps, |_, recs| {
                    recs.copy_from_slice(&projected)
                })?;
            }
            rt.work(frame, start, monotonic_ns())?;
            handled += 1;
            last_frame = frame;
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
    Ok(rt.conclude(outcome, handled, inputs.lost())?)
}

//! `crowdtrack stage feet-average`: the fuser role without principal axes: each tracker's
//! weighted particle feet go onto the ground through its view's calibration and the views'
//! positions of a pedestrian are averaged. Feedback projects the result back into every view.

use std::collections::{BTreeMap, HashMap};

use anyhow::Context;
use crowdtrack_shared::geometry::{GroundPoint, ImagePoint, TsaiCamera};
use crowdtrack_shared::messages::{Feedback, Stamps, Track, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    FeedbackStream, Flow, Inbox, Outbox, ParticlesStream, Received, SamplesStream, StageArgs, StageRuntime,
    TracksStream,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
}

struct Pending {
    views: Vec<Option<Received<ParticlesStream>>>,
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
    let particles: Vec<Inbox<ParticlesStream>> = (0..nviews)
        .map(|v| rt.inbox(Some(v as u16)))
        .collect::<Result<_, _>>()?;
    let samples = rt.inbox::<SamplesStream>(None)?;
    let tracks = rt.outbox::<TracksStream>(None, 64)?;
    let feedback: Vec<Outbox<FeedbackStream>> = (0..nviews)
        .map(|v| rt.outbox(Some(v as u16), 64))
        .collect::<Result<_, _>>()?;
    rt.ready()?;

    let mut pending: BTreeMap<u32, Pending> = BTreeMap::new();
    let mut pending_samples: BTreeMap<u32, Received<SamplesStream>> = BTreeMap::new();
    let mut first_frame: Option<u32> = None;
    let mut last_position: HashMap<u32, (f64, f64)> = HashMap::new();
    let mut feet: Vec<(u32, f64, f64)> = Vec::new();
    let mut fused: Vec<Track> = Vec::new();
    let mut projected: Vec<Feedback> = Vec::new();
    let mut handled = 0u64;
    let mut listeners: Vec<_> = particles.iter().map(|p| p.listener()).collect();
    listeners.push(samples.listener());

    let outcome = rt.run(&listeners, |_| {
        while let Some(s) = samples.receive()? {
            if !s.is_end() {
                let h = s.header().stream;
                rt.arrived(None, &s)?;
                pending_samples.insert(h.frame, s);
            }
        }
        for (v, inbox) in particles.iter().enumerate() {
            while let Some(msg) = inbox.receive()? {
                if msg.is_end() {
                    continue;
                }
                let h = msg.header().stream;
                rt.arrived(Some(v as u16), &msg)?;
                first_frame.get_or_insert(h.frame);
                pending
                    .entry(h.frame)
                    .or_insert_with(|| Pending {
                        views: (0..nviews).map(|_| None).collect(),
                    })
                    .views[v] = Some(msg);
            }
        }
        // Fuse complete frames in order; from the second frame on, wait for the simulator's
        // samples if a simulator is running.
        while let Some((&frame, p)) = pending.iter().next() {
            let needs_samples = samples.publishers() > 0 && Some(frame) != first_frame && !samples.ended();
            if p.views.iter().any(Option::is_none) || (needs_samples && !pending_samples.contains_key(&frame)) {
                break;
            }
            let p = pending.remove(&frame).unwrap();
            pending_samples.remove(&frame);
            let start = monotonic_ns();
            let source_ns = p
                .views
                .iter()
                .flatten()
                .map(|m| m.header().stream.stamps.source_ns)
                .min()
                .unwrap_or(0);
            let received_ns = p.views.iter().flatten().map(|m| m.received_ns).max().unwrap_or(start);
            feet.clear();
            for (v, msg) in p.views.iter().enumerate() {
                let msg = msg.as_ref().unwrap();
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
        }
        if particles.iter().all(|p| p.ended()) && pending.is_empty() {
            let last = first_frame.unwrap_or(0) + handled as u32;
            tracks.send_end(last)?;
            for f in &feedback {
                f.send_end(last)?;
            }
            return Ok(Flow::Finish);
        }
        Ok(Flow::Continue)
    });
    let lost = particles.iter().map(|p| p.lost()).sum::<u64>() + samples.lost();
    Ok(rt.conclude(outcome, handled, lost)?)
}

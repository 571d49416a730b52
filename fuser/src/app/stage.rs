//! `fuser stage`: the fuser role of the pipeline. Per frame t it waits for every view's
//! particle sets of t and, once the simulator runs, its samples for t (made from the tracks
//! of t - 1); fuses them; publishes the tracks of t (to the launcher and the simulator) and
//! each view's feedback (to that view's tracker, which waits for it before frame t + 1).
//! Writes each view's fused boxes as MOTChallenge files and a JSON summary (`--out DIR`).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use crowdtrack_shared::messages::{Stamps, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    FeedbackStream, Flow, Inbox, Outbox, ParticlesStream, Received, SamplesStream, StageArgs, StageError, StageRuntime,
    TracksStream,
};
use fuser::{FrameSamples, Fuser, ViewParticles};

use super::ConfigArgs;

pub const EXAMPLES: &str = "\
Example (in a pipeline file):
  command = \"{bin_dir}/fuser stage {common} --out {out}\"
  command = \"{bin_dir}/fuser stage {common} --out {out} --delta 0     # without the simulator\"
  command = \"{bin_dir}/fuser stage {common} --out {out} --correspondence annotations\"

With --out DIR it writes DIR/views/<view>/fused.txt (MOTChallenge: the fused tracks' boxes in
that view, frame,id,x,y,w,h,1,wx,wy,0 with wx, wy in metres), DIR/links.csv (frame,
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
    correspondence: fuser::Correspondence,
    /// Frames fused with the simulator's samples.
    frames_with_samples: u64,
    #[serde(flatten)]
    stats: &'a fuser::RunStats,
}

/// One frame's inputs while they gather.
struct Pending {
    views: Vec<Option<Received<ParticlesStream>>>,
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
    let (delta, sigma, correspondence, area) = (config.delta, config.sigma_sim_m, config.correspondence, config.area);
    let mut fuser = Fuser::new(config, cameras);
    let mut files = match &args.out {
        Some(dir) => Some(
            names
                .iter()
                .map(|v| {
                    let d = dir.join("views").join(v);
                    std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
                    let p = d.join("fused.txt");
                    Ok((
                        std::io::BufWriter::new(
                            std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))?,
                        ),
                        p,
                    ))
                })
                .collect::<anyhow::Result<Vec<_>>>()?,
        ),
        None => None,
    };
    let mut links_file = match &args.out {
        Some(dir) => {
            let p = dir.join("links.csv");
            let mut f = std::io::BufWriter::new(
                std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))?,
            );
            writeln!(f, "frame,pedestrian,view,track").with_context(|| format!("writing {}", p.display()))?;
            Some((f, p))
        }
        None => None,
    };
    let mut events_file = match &args.out {
        Some(dir) => {
            let p = dir.join("identity_events.csv");
            let mut f = std::io::BufWriter::new(
                std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))?,
            );
            writeln!(f, "frame,event,pedestrian,view,track,other")
                .with_context(|| format!("writing {}", p.display()))?;
            Some((f, p))
        }
        None => None,
    };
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
    let (mut handled, mut with_samples) = (0u64, 0u64);
    let mut last_frame = 0u32;
    let mut write_error: Option<(std::io::Error, PathBuf)> = None;
    let mut listeners: Vec<_> = particles.iter().map(|p| p.listener()).collect();
    listeners.push(samples.listener());

    let outcome = rt.run(&listeners, |_| {
        while let Some(s) = samples.receive()? {
            if !s.is_end() {
                rt.arrived(None, &s)?;
                pending_samples.insert(s.header().stream.frame, s);
            }
        }
        for (v, inbox) in particles.iter().enumerate() {
            while let Some(msg) = inbox.receive()? {
                if msg.is_end() {
                    continue;
                }
                let h = *msg.header();
                let expected = h.trackers as usize * h.particles_per_tracker as usize;
                if msg.records().len() != expected {
                    return Err(StageError::stage(format!(
                        "view {}: frame {}: {} particles for {} trackers of {}",
                        names[v],
                        h.stream.frame,
                        msg.records().len(),
                        h.trackers,
                        h.particles_per_tracker
                    )));
                }
                rt.arrived(Some(v as u16), &msg)?;
                first_frame.get_or_insert(h.stream.frame);
                pending
                    .entry(h.stream.frame)
                    .or_insert_with(|| Pending {
                        views: (0..nviews).map(|_| None).collect(),
                    })
                    .views[v] = Some(msg);
            }
        }
        // Fuse complete frames in order. From the second frame on, a running simulator's
        // samples for the frame must be there too (it makes them from the previous tracks).
        while let Some((&frame, p)) = pending.iter().next() {
            let needs_samples = samples.publishers() > 0 && Some(frame) != first_frame && !samples.ended();
            if p.views.iter().any(Option::is_none) || (needs_samples && !pending_samples.contains_key(&frame)) {
                break;
            }
            let p = pending.remove(&frame).expect("the first pending frame");
            // Samples of older frames can no longer be used.
            while pending_samples.first_key_value().is_some_and(|(&f, _)| f < frame) {
                pending_samples.pop_first();
            }
            let sample_msg = pending_samples.remove(&frame);
            let start = monotonic_ns();
            let views: Vec<&Received<ParticlesStream>> = p.views.iter().flatten().collect();
            let source_ns = views
                .iter()
                .map(|m| m.header().stream.stamps.source_ns)
                .min()
                .unwrap_or(0);
            let received_ns = views.iter().map(|m| m.received_ns).max().unwrap_or(start);
            let inputs: Vec<ViewParticles> = views
                .iter()
                .map(|m| ViewParticles {
                    particles: m.records(),
                    per_tracker: m.header().particles_per_tracker as usize,
                })
                .collect();
            let frame_samples = match &sample_msg {
                Some(s) => FrameSamples {
                    samples: s.records(),
                    per_pedestrian: s.header().samples_per_pedestrian as usize,
                },
                None => FrameSamples::NONE,
            };
            if !frame_samples.samples.is_empty() {
                with_samples += 1;
            }
            let out = fuser.step(frame, &inputs, frame_samples);
            let stamps = Stamps::work_done(source_ns, received_ns, start);
            tracks.send(frame, out.tracks.len(), stamps, |_, recs| {
                recs.copy_from_slice(&out.tracks)
            })?;
            for (v, outbox) in feedback.iter().enumerate() {
                outbox.send(frame, out.feedback[v].len(), stamps, |_, recs| {
                    recs.copy_from_slice(&out.feedback[v])
                })?;
            }
            rt.work(frame, start, monotonic_ns())?;
            if let Some(files) = files.as_mut() {
                for (v, (file, path)) in files.iter_mut().enumerate() {
                    for b in &out.boxes[v] {
                        let t = out.tracks.iter().find(|t| t.id == b.id);
                        let (wx, wy) = t.map_or((-1.0, -1.0), |t| (t.x, t.y));
                        let r = &b.bbox;
                        if let Err(e) = writeln!(
                            file,
                            "{frame},{},{:.2},{:.2},{:.2},{:.2},1,{wx:.4},{wy:.4},0",
                            b.id, r.x, r.y, r.w, r.h
                        ) {
                            write_error.get_or_insert((e, path.clone()));
                        }
                    }
                }
            }
            if let Some((file, path)) = links_file.as_mut() {
                for l in &out.links {
                    if let Err(e) = writeln!(
                        file,
                        "{frame},{},{},{}",
                        l.pedestrian, names[l.view as usize], l.track_id
                    ) {
                        write_error.get_or_insert((e, path.clone()));
                    }
                }
            }
            if let Some((file, path)) = events_file.as_mut() {
                for e in &out.events {
                    let kind = serde_json::to_value(e.kind).ok();
                    let kind = kind.as_ref().and_then(|k| k.as_str()).unwrap_or("?");
                    let view = e.view.map(|v| names[v as usize].as_str()).unwrap_or("");
                    let track = e.track_id.map(|t| t.to_string()).unwrap_or_default();
                    let other = e.other.map(|t| t.to_string()).unwrap_or_default();
                    if let Err(err) = writeln!(file, "{frame},{kind},{},{view},{track},{other}", e.pedestrian) {
                        write_error.get_or_insert((err, path.clone()));
                    }
                }
            }
            handled += 1;
            last_frame = frame;
        }
        if particles.iter().all(|p| p.ended()) && pending.is_empty() {
            let last = last_frame.max(first_frame.unwrap_or(0));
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
        "fused {} frames: {} pedestrian-frames by axes, {} by one view, {} by feet (axes near-parallel), {} births, {} relinks",
        totals.frames,
        totals.totals.by_axes,
        totals.totals.one_view,
        totals.totals.parallel_fallback,
        totals.totals.births,
        totals.totals.relinks
    );
    for (file, path) in links_file.iter_mut().chain(events_file.iter_mut()) {
        if let Err(e) = file.flush() {
            write_error.get_or_insert((e, path.clone()));
        }
    }
    if let Some(files) = files.as_mut() {
        for (file, path) in files.iter_mut() {
            if let Err(e) = file.flush() {
                write_error.get_or_insert((e, path.clone()));
            }
        }
    }
    if let Some((e, p)) = write_error {
        rt.fail();
        bail!(anyhow::Error::new(e).context(format!("writing {}", p.display())));
    }
    if let Some(dir) = &args.out {
        let summary = Summary {
            views: names,
            area,
            delta,
            sigma_sim_m: sigma,
            correspondence,
            frames_with_samples: with_samples,
            stats: &totals,
        };
        let path = dir.join("fuser.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let lost = particles.iter().map(|p| p.lost()).sum::<u64>() + samples.lost();
    Ok(rt.conclude(outcome, handled, lost)?)
}

//! `frame-tracker stage`: the frame-tracker role of the pipeline, one process per view. Each
//! frame: the view's detections in, every target's particle set and weights out (what the
//! fuser intersects), fused positions back as feedback. Without a fuser in the pipeline
//! (`--publish-tracks`) it publishes its own targets on the ground plane as the run's tracks.
//! Writes the view's tracks as MOTChallenge results (`--out`).
//!
//! Pixels are not used yet: the classifier and confidence-map terms of Eq. 5 are off.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use crowdtrack_shared::geometry::{ImagePoint, TsaiCamera};
use crowdtrack_shared::messages::{Particle as ParticleRecord, Stamps, Track, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    DetectionsStream, FeedbackStream, Flow, ParticlesStream, StageArgs, StageRuntime, TracksStream,
};
use frame_tracker::{Detection, FrameTracker};

use super::ConfigArgs;

#[derive(Debug, clap::Args)]
pub struct StageCli {
    #[command(flatten)]
    pub stage: StageArgs,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The detections are HOG windows (the detector stage's output): track the person inside
    /// each (the middle 75% of the height, 60% of the width).
    #[arg(long)]
    pub hog_windows: bool,
    /// Publish this view's targets on the ground plane as the run's tracks (pipelines without a
    /// fuser; one view).
    #[arg(long)]
    pub publish_tracks: bool,
    /// Write the view's tracks here as MOTChallenge results (frame,id,x,y,w,h,1,wx,wy,0).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &StageCli) -> anyhow::Result<()> {
    let config = args.config.config()?;
    let rt = StageRuntime::connect(&args.stage)?;
    let view = rt.view()?;
    let manifest = SequenceManifest::load(args.stage.manifest.as_ref().context("--manifest is required")?)?;
    let name = args
        .stage
        .views
        .get(view as usize)
        .with_context(|| format!("view index {view} is not in --views"))?;
    let spec = manifest
        .view(name)
        .with_context(|| format!("view {name} is not in the manifest"))?;
    let camera = TsaiCamera::from_xml_file(&spec.calibration).with_context(|| format!("calibration of view {name}"))?;
    let per_target = config.particles;
    let mut tracker = FrameTracker::new(config, camera.width(), camera.height());
    let detections = rt.inbox::<DetectionsStream>(Some(view))?;
    let feedback = rt.inbox::<FeedbackStream>(Some(view))?;
    let particles = rt.outbox::<ParticlesStream>(Some(view), 64 * per_target)?;
    let tracks = if args.publish_tracks {
        Some(rt.outbox::<TracksStream>(None, 64)?)
    } else {
        None
    };
    let mut out = match &args.out {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    rt.ready()?;
    let mut dets: Vec<Detection> = Vec::new();
    let mut ground: Vec<Track> = Vec::new();
    let mut handled = 0u64;
    let mut write_error: Option<std::io::Error> = None;
    let outcome = rt.run(&[detections.listener(), feedback.listener()], |_| {
        while let Some(fb) = feedback.receive()? {
            if fb.is_end() {
                continue;
            }
            rt.arrived(Some(view), &fb)?;
            for f in fb.records() {
                tracker.feedback(f.track_id as i64, [f.u as f32, f.v as f32]);
            }
        }
        while let Some(msg) = detections.receive()? {
            let h = *msg.header();
            if msg.is_end() {
                particles.send_end(h.frame)?;
                if let Some(t) = &tracks {
                    t.send_end(h.frame)?;
                }
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(Some(view), &msg)?;
            dets.clear();
            dets.extend(msg.records().iter().map(|d| {
                let (x, y, w, hh) = if args.hog_windows {
                    (d.x + 0.2 * d.w, d.y + 0.125 * d.h, 0.6 * d.w, 0.75 * d.h)
                } else {
                    (d.x, d.y, d.w, d.h)
                };
                Detection {
                    x,
                    y,
                    w,
                    h: hh,
                    score: d.score,
                }
            }));
            let (reported, _) = tracker.step(h.frame, &dets, None, None);
            ground.clear();
            for r in reported {
                let foot = r.bbox.foot();
                let g = camera.pixel_to_ground(&ImagePoint::new(foot[0] as f64, foot[1] as f64));
                if let Some(file) = out.as_mut() {
                    let b = r.bbox;
                    let (wx, wy) = g.map_or((-1.0, -1.0), |g| (g.x, g.y));
                    if let Err(e) = writeln!(
                        file,
                        "{},{},{},{},{},{},1,{wx},{wy},0",
                        h.frame, r.id, b.x, b.y, b.w, b.h
                    ) {
                        write_error.get_or_insert(e);
                    }
                }
                if let Some(g) = g {
                    ground.push(Track {
                        id: r.id as u32,
                        x: g.x,
                        y: g.y,
                        ..Track::default()
                    });
                }
            }
            let stamps = Stamps::work_done(h.stamps.source_ns, msg.received_ns, start);
            let targets = tracker.targets();
            particles.send(h.frame, targets.len() * per_target, stamps, |hdr, buf| {
                hdr.trackers = targets.len() as u32;
                hdr.particles_per_tracker = per_target as u32;
                for (chunk, t) in buf.chunks_exact_mut(per_target).zip(targets) {
                    let total: f32 = t.weights.iter().sum();
                    let norm = if total > 0.0 {
                        1.0 / total
                    } else {
                        1.0 / per_target as f32
                    };
                    for ((rec, p), w) in chunk.iter_mut().zip(&t.particles).zip(&t.weights) {
                        *rec = ParticleRecord {
                            track_id: t.id as u32,
                            box_w: t.width,
                            box_h: t.height,
                            x: p.x,
                            y: p.y,
                            u: p.u,
                            v: p.v,
                            weight: if total > 0.0 { w * norm } else { norm },
                        };
                    }
                }
            })?;
            if let Some(t) = &tracks {
                t.send(h.frame, ground.len(), stamps, |_, buf| buf.copy_from_slice(&ground))?;
            }
            rt.work(h.frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    if let Some(Err(e)) = out.as_mut().map(|f| f.flush()) {
        write_error.get_or_insert(e);
    }
    if let (Some(e), Some(p)) = (write_error, &args.out) {
        return Err(anyhow::Error::new(e).context(format!("writing {}", p.display())));
    }
    Ok(rt.conclude(outcome, handled, detections.lost() + feedback.lost())?)
}

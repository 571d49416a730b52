//! `frame-tracker stage`: the frame-tracker role of the pipeline, one process per view. Each
//! frame: the view's detections in, every target's particle set and weights out (what the
//! fuser intersects; velocities in pixels per second, at the manifest's frame rate; Eq. 5
//! weights as shares of Eq. 5's maximum, beta + gamma + eta), fused
//! positions back as feedback, applied before the next frame is tracked. Without a fuser in the pipeline
//! (`--publish-tracks`) it publishes its own targets on the ground plane as the run's tracks.
//! Writes the view's tracks as MOTChallenge results (`--out`).
//!
//! With pixels (the default), the view's frames are read in place in shared memory for the
//! targets' classifiers, and the detector's confidence maps enter Eq. 5; `--no-pixels` tracks
//! from detections alone. A frame (and map) is taken off its queue only when the detections of
//! the same frame are there, so at most one frame is held at a time.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use crowdtrack_shared::geometry::{BBox, ImagePoint, TsaiCamera};
use crowdtrack_shared::messages::{Appearance, Particle as ParticleRecord, Stamps, Track, monotonic_ns};
use crowdtrack_shared::messages::{NO_PIXELS, PixelFormat};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    AppearanceStream, ConfidenceStream, DetectionsStream, FeedbackStream, Flow, FramesStream, Inbox, ParticlesStream,
    Received, StageArgs, StageRuntime, TracksStream,
};
use frame_tracker::observation::ConfidenceMap;
use frame_tracker::tracker::Pixels;
use frame_tracker::{Detection, FrameTracker, TimeBase};

/// A detector confidence map as it arrived: cells of `cell_px` pixels, row-major.
struct Map<'a> {
    cells: &'a [f32],
    width: usize,
    height: usize,
    cell_px: f32,
}

impl ConfidenceMap for Map<'_> {
    fn at(&self, x: f32, y: f32) -> f32 {
        if self.width == 0 || self.height == 0 || x < 0.0 || y < 0.0 {
            return 0.0;
        }
        let (cx, cy) = ((x / self.cell_px) as usize, (y / self.cell_px) as usize);
        if cx >= self.width || cy >= self.height {
            return 0.0;
        }
        self.cells[cy * self.width + cx]
    }
}

/// Takes messages off `inbox` until the one of `frame` (older ones are dropped and counted);
/// `held` keeps a newer one for later. Returns whether `held` is now `frame`'s.
fn take_frame<S: crowdtrack_shared::transport::Stream>(
    inbox: &Inbox<S>,
    held: &mut Option<Received<S>>,
    frame: u32,
    frame_of: impl Fn(&Received<S>) -> (u32, bool),
    skipped: &mut u64,
) -> Result<bool, crowdtrack_shared::transport::TransportError> {
    loop {
        if let Some(m) = held.as_ref() {
            let (f, end) = frame_of(m);
            if !end && f == frame {
                return Ok(true);
            }
            if end || f > frame {
                return Ok(false);
            }
            *skipped += 1;
            *held = None;
        }
        match inbox.receive()? {
            Some(m) => *held = Some(m),
            None => return Ok(false),
        }
    }
}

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
    /// Track from detections alone: no frames, no confidence maps (Eq. 5's classifier and
    /// confidence terms off).
    #[arg(long)]
    pub no_pixels: bool,
    /// The paper's manual initialisation: start a target for each id of the view's annotations
    /// (the manifest's `annotations`) at its first annotated box, so a person has the same id in
    /// every view; no automatic starts.
    #[arg(long)]
    pub init_from_annotations: bool,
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
    let mut config = config;
    let init = if args.init_from_annotations {
        let path = spec
            .annotations
            .as_ref()
            .with_context(|| format!("--init-from-annotations: view {name} has no annotations in the manifest"))?;
        config.auto_init = false;
        Some(
            crowdtrack_shared::annotations::read_tracks(path)
                .with_context(|| format!("annotations of view {name}"))?
                .0,
        )
    } else {
        None
    };
    let per_target = config.particles;
    // The tracker's parameters are in seconds: the manifest's frame rate converts them.
    let time = TimeBase::new(manifest.fps).context("the manifest's fps")?;
    let mut tracker = FrameTracker::new(config, camera.width(), camera.height(), time);
    let detections = rt.inbox::<DetectionsStream>(Some(view))?;
    let feedback = rt.inbox::<FeedbackStream>(Some(view))?;
    let (frames, maps) = if args.no_pixels {
        (None, None)
    } else {
        (
            Some(rt.inbox::<FramesStream>(Some(view))?),
            Some(rt.inbox::<ConfidenceStream>(Some(view))?),
        )
    };
    let particles = rt.outbox::<ParticlesStream>(Some(view), 64 * per_target)?;
    // Colour signatures need pixels; without them the fuser does not wait for any.
    let appearance = match (&frames, tracker.config().signatures) {
        (Some(_), true) => Some(rt.outbox::<AppearanceStream>(Some(view), 32)?),
        _ => None,
    };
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
    let (mut held_frame, mut held_map): (Option<Received<FramesStream>>, Option<Received<ConfidenceStream>>) =
        (None, None);
    let mut held_dets: Option<Received<DetectionsStream>> = None;
    let (mut skipped, mut bad_frames, mut stale) = (0u64, 0u64, 0u64);
    let mut listeners = vec![detections.listener(), feedback.listener()];
    if let (Some(f), Some(m)) = (&frames, &maps) {
        listeners.push(f.listener());
        listeners.push(m.listener());
    }
    // With a fuser in the pipeline, frame t is tracked only after frame t - 1's feedback has
    // been applied: the paper's loop, and the same tracks whatever the processes' timing.
    let mut last_stepped: Option<u32> = None;
    let mut fed_back: Option<u32> = None;
    // Eq. 5's largest possible weight: published weights are shares of it, in [0, 1].
    let max_weight = tracker.config().beta + tracker.config().gamma + tracker.config().eta;
    // Feedback for a frame not yet tracked here waits until it is (a shadow tracker runs behind
    // the fuser that feeds back): frame t's feedback always lands between steps t and t + 1.
    let mut held_fb: Option<Received<FeedbackStream>> = None;
    let outcome = rt.run(&listeners, |_| {
        loop {
            loop {
                let fb = match held_fb.take() {
                    Some(m) => m,
                    None => match feedback.receive()? {
                        Some(m) if m.is_end() => continue,
                        Some(m) => {
                            rt.arrived(Some(view), &m)?;
                            m
                        }
                        None => break,
                    },
                };
                if last_stepped.is_none_or(|t| fb.header().frame > t) {
                    held_fb = Some(fb);
                    break;
                }
                fed_back = Some(fb.header().frame);
                for f in fb.records() {
                    tracker.feedback(f.track_id as i64, [f.u as f32, f.v as f32]);
                }
            }
            let msg = match held_dets.take() {
                Some(m) => m,
                None => match detections.receive()? {
                    Some(m) => m,
                    None => break,
                },
            };
            let h = *msg.header();
            // Detections of a frame tracked already (a restarted detector's stand-in answer for a
            // frame its predecessor had answered) are dropped and counted.
            if !msg.is_end() && last_stepped.is_some_and(|t| h.frame <= t) {
                stale += 1;
                eprintln!(
                    "frame {}: detections again, after the frame was tracked: dropped",
                    h.frame
                );
                continue;
            }
            // Feedback arrives in frame order: one held for a later frame means this frame's
            // will never come (a gap), so the tracker goes on.
            let awaiting_feedback = feedback.publishers() > 0
                && !feedback.ended()
                && held_fb.is_none()
                && last_stepped.is_some_and(|t| fed_back.is_none_or(|f| f < t));
            if !msg.is_end() && awaiting_feedback {
                held_dets = Some(msg);
                break;
            }
            // With pixels, wait for this frame's pixels and confidence map.
            if !msg.is_end()
                && let (Some(fr), Some(mp)) = (&frames, &maps)
            {
                let have_frame = take_frame(
                    fr,
                    &mut held_frame,
                    h.frame,
                    |m| (m.header().stream.frame, m.is_end()),
                    &mut skipped,
                )?;
                let have_map = take_frame(
                    mp,
                    &mut held_map,
                    h.frame,
                    |m| (m.header().stream.frame, m.is_end()),
                    &mut skipped,
                )?;
                if !(have_frame && have_map) {
                    held_dets = Some(msg);
                    break;
                }
            }
            if msg.is_end() {
                if let Some(a) = &appearance {
                    a.send_end(h.frame)?;
                }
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
                let b = BBox::new(d.x as f64, d.y as f64, d.w as f64, d.h as f64);
                let b = if args.hog_windows { b.person_in_hog_window() } else { b };
                Detection::from_bbox(&b, d.score)
            }));
            if let Some(init) = &init {
                tracker.start_annotated(h.frame, init.frame(h.frame));
            }
            let pixels = held_frame.as_ref().and_then(|f| {
                let fh = f.header();
                let ok = PixelFormat::from_u32(fh.pixel_format) == Some(PixelFormat::Rgb8)
                    && fh.stride == 3 * fh.width
                    && f.records().len() == (fh.stride * fh.height) as usize;
                if !ok && fh.pixel_format == NO_PIXELS {
                    bad_frames += 1;
                    eprintln!(
                        "frame {}: no pixels (the launcher could not decode it): tracked without pixels",
                        h.frame
                    );
                } else if !ok {
                    bad_frames += 1;
                    eprintln!(
                        "frame {}: not packed RGB8 ({}x{}, stride {}, {} bytes): tracked without pixels",
                        h.frame,
                        fh.width,
                        fh.height,
                        fh.stride,
                        f.records().len()
                    );
                }
                ok.then(|| Pixels {
                    rgb: f.records(),
                    width: fh.width as usize,
                    height: fh.height as usize,
                })
            });
            let map = held_map.as_ref().map(|m| {
                let mh = m.header();
                Map {
                    cells: m.records(),
                    width: mh.width as usize,
                    height: mh.height as usize,
                    cell_px: mh.cell_px.max(1.0),
                }
            });
            last_stepped = Some(h.frame);
            let (reported, _) = tracker.step(
                h.frame,
                &dets,
                pixels.as_ref(),
                map.as_ref().map(|m| m as &dyn ConfidenceMap),
            );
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
            // Signatures before particles: a fuser holding this frame's particles has them too.
            if let Some(a) = &appearance {
                let signatures = tracker.signatures();
                a.send(h.frame, signatures.len(), stamps, |_, buf| {
                    for (rec, (id, s)) in buf.iter_mut().zip(signatures) {
                        *rec = Appearance {
                            track_id: *id as u32,
                            _reserved: 0,
                            signature: *s,
                        };
                    }
                })?;
            }
            let targets = tracker.targets();
            particles.send(h.frame, targets.len() * per_target, stamps, |hdr, buf| {
                hdr.trackers = targets.len() as u32;
                hdr.particles_per_tracker = per_target as u32;
                for (chunk, t) in buf.chunks_exact_mut(per_target).zip(targets) {
                    for ((rec, p), w) in chunk.iter_mut().zip(&t.particles).zip(&t.weights) {
                        *rec = ParticleRecord {
                            track_id: t.id as u32,
                            box_w: t.width,
                            box_h: t.height,
                            x: p.x,
                            y: p.y,
                            // Pixels per second.
                            u: p.u,
                            v: p.v,
                            weight: (w / max_weight).clamp(0.0, 1.0),
                            // Frames since its last detection, skipped frames included.
                            missed: t.missed_frames,
                        };
                    }
                }
            })?;
            if let Some(t) = &tracks {
                t.send(h.frame, ground.len(), stamps, |_, buf| buf.copy_from_slice(&ground))?;
            }
            // Done with this frame's pixels and map.
            held_frame = None;
            held_map = None;
            rt.work(h.frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    if skipped + bad_frames > 0 {
        eprintln!("{skipped} frames or maps without detections skipped, {bad_frames} frames not RGB8");
    }
    if let Some(Err(e)) = out.as_mut().map(|f| f.flush()) {
        write_error.get_or_insert(e);
    }
    if let (Some(e), Some(p)) = (write_error, &args.out) {
        return Err(anyhow::Error::new(e).context(format!("writing {}", p.display())));
    }
    // Frames and maps whose header disagreed with their payload were tracked without them.
    let malformed = frames.as_ref().map_or(0, |f| f.malformed()) + maps.as_ref().map_or(0, |m| m.malformed());
    Ok(rt.conclude(
        outcome,
        handled,
        detections.lost() + feedback.lost() + malformed + stale,
    )?)
}

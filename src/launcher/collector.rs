//! What the stages send back to the launcher: timing records (readiness, work, edges, finish
//! and failure, written into [`Progress`]), tracks, per-view detections, a shadow stage's
//! outputs and the recorded streams; and, at the end, the files they make.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, anyhow};
use crowdtrack_shared::annotations::{TrackRow, write_ground_csv, write_mot_csv};
use crowdtrack_shared::geometry::GroundPoint;
use crowdtrack_shared::messages::{TimingKind, monotonic_ns};
use crowdtrack_shared::transport::{
    DetectionsStream, Header, Inbox, ParticlesStream, Received, RunPrefix, Side, StreamKind, TimingStream, TracksStream,
};
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use super::latency::{InstanceInfo, LatencyCollector};
use super::pipeline::StageSpec;
use super::progress::Progress;
use super::recording::{Recorder, RecordingIndex};
use super::setup::Setup;
use super::shadow::REPORT_MISSED_S;
use super::summary::Interrupted;

/// The launcher's inboxes that wake it: timing and tracks, and every view's detections.
/// Owned apart from the [`Collector`] so that a WaitSet can hold their listeners while the
/// collector drains them.
pub(super) struct Inboxes {
    timing: Inbox<TimingStream>,
    tracks: Inbox<TracksStream>,
    detections: Vec<Inbox<DetectionsStream>>,
}

impl Inboxes {
    /// Opens the timing and tracks inboxes and a detections inbox per view.
    pub(super) fn open(node: &Node<ipc::Service>, prefix: &RunPrefix, views: usize) -> anyhow::Result<Self> {
        Ok(Inboxes {
            timing: Inbox::<TimingStream>::open(node, prefix, None)?,
            tracks: Inbox::<TracksStream>::open(node, prefix, None)?,
            detections: (0..views)
                .map(|v| Inbox::<DetectionsStream>::open(node, prefix, Some(v as u16)))
                .collect::<Result<Vec<_>, _>>()?,
        })
    }
}

/// Everything that arrived on the launcher's inboxes.
pub(super) struct Collector<'a> {
    timing: &'a Inbox<TimingStream>,
    tracks: &'a Inbox<TracksStream>,
    /// Per-view detections, written as MOTChallenge files when a detector produced any.
    detections: &'a [Inbox<DetectionsStream>],
    pub(super) detection_rows: Vec<Vec<TrackRow>>,
    pub(super) track_rows: Vec<TrackRow>,
    /// Frames whose tracks message arrived.
    pub(super) frames_tracked: u64,
    pub(super) recorder: Option<Recorder>,
    pub(super) shadow: Option<ShadowTaps>,
    pub(super) latency: LatencyCollector,
    views: Vec<String>,
    /// The sequence's frame rate: a view track's missed frames over it are the time it coasted.
    fps: f64,
}

impl<'a> Collector<'a> {
    /// Collects from `inboxes` of the run `setup` describes, and opens the inboxes of a shadow
    /// stage's outputs (`--shadow`) and the recorder (`--record`).
    pub(super) fn open(
        inboxes: &'a Inboxes,
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        setup: &Setup,
    ) -> anyhow::Result<Self> {
        let (opts, pipeline, views) = (setup.opts, &setup.pipeline, &setup.views);
        let shadow = match (pipeline.stages.iter().find(|s| s.shadow), &opts.shadow) {
            (Some(spec), Some(req)) => Some(ShadowTaps {
                role: pipeline
                    .stages
                    .iter()
                    .find(|s| s.name == req.role)
                    .cloned()
                    .context("the shadowed stage")?,
                spec: spec.clone(),
                detections: if spec.outputs.contains(&StreamKind::Detections) {
                    (0..views.len())
                        .map(|v| Inbox::<DetectionsStream>::open_side(node, prefix, Some(v as u16), Side::Shadow))
                        .collect::<Result<Vec<_>, _>>()?
                } else {
                    Vec::new()
                },
                tracks: if spec.outputs.contains(&StreamKind::Tracks) {
                    Some(Inbox::<TracksStream>::open_side(node, prefix, None, Side::Shadow)?)
                } else {
                    None
                },
                particles: if spec.outputs.contains(&StreamKind::Particles) {
                    let open = |side| {
                        (0..views.len())
                            .map(|v| Inbox::<ParticlesStream>::open_side(node, prefix, Some(v as u16), side))
                            .collect::<Result<Vec<_>, _>>()
                    };
                    [open(Side::Main)?, open(Side::Shadow)?]
                } else {
                    [Vec::new(), Vec::new()]
                },
                detection_rows: vec![Vec::new(); views.len()],
                track_rows: Vec::new(),
                view_tracks: [vec![Vec::new(); views.len()], vec![Vec::new(); views.len()]],
            }),
            _ => None,
        };
        let recorder = if opts.record.is_empty() {
            None
        } else {
            let sequence = &setup.sequence;
            let index = RecordingIndex {
                version: crowdtrack_shared::recording::VERSION,
                sequence: sequence.canonicalize().unwrap_or(sequence.clone()),
                views: views.clone(),
                first_frame: setup.manifest.first_frame,
                last_frame: setup.manifest.last_frame,
                files: Vec::new(),
            };
            let dir = opts.out.join("recording");
            Some(Recorder::new(node, prefix, &opts.record, views, &dir, index)?)
        };
        let info = setup
            .instances
            .iter()
            .map(|i| InstanceInfo {
                name: i.name.clone(),
                view: i.view.map(|v| views[v].clone()),
            })
            .collect();
        Ok(Collector {
            timing: &inboxes.timing,
            tracks: &inboxes.tracks,
            detections: &inboxes.detections,
            detection_rows: vec![Vec::new(); views.len()],
            track_rows: Vec::new(),
            frames_tracked: 0,
            recorder,
            shadow,
            latency: LatencyCollector::new(info, monotonic_ns()),
            views: views.clone(),
            fps: setup.manifest.fps,
        })
    }

    /// The timing inbox's listener, to wake on with [`Self::wait`].
    pub(super) fn timing_listener(&self) -> &'a iceoryx2::port::listener::Listener<ipc::Service> {
        self.timing.listener()
    }

    /// The tracks inbox's listener, to wake on with [`Self::wait`].
    pub(super) fn tracks_listener(&self) -> &'a iceoryx2::port::listener::Listener<ipc::Service> {
        self.tracks.listener()
    }

    /// Drains timing and track messages.
    pub(super) fn drain(&mut self, progress: &mut Progress) -> anyhow::Result<()> {
        while let Some(msg) = self.timing.receive()? {
            for rec in msg.records() {
                let stage = rec.stage as usize;
                if stage >= progress.instances.len() {
                    continue;
                }
                match TimingKind::from_u16(rec.kind) {
                    Some(TimingKind::Ready) => progress.ready[stage] = true,
                    Some(TimingKind::Work) => {
                        self.latency.work(stage, rec.frame, rec.t0_ns, rec.t1_ns);
                        progress.work_done(stage, rec.frame);
                    }
                    Some(TimingKind::Edge) => {
                        let stream = StreamKind::from_u16(rec.stream).map_or("?", |k| k.name());
                        let label = match self.views.get(rec.view as usize) {
                            Some(v) => format!("{stream}[{v}]"),
                            None => stream.to_string(),
                        };
                        self.latency.edge(label, stage, rec.t0_ns, rec.t1_ns);
                    }
                    Some(TimingKind::Finished) => {
                        progress.finished[stage] = true;
                        self.latency.finished(stage, rec.dropped);
                    }
                    Some(TimingKind::Failed) => progress.failed[stage] = true,
                    None => {}
                }
            }
        }
        for (v, inbox) in self.detections.iter().enumerate() {
            collect_detections(inbox, &mut self.detection_rows[v])?;
        }
        if let Some(sh) = &mut self.shadow {
            for (v, inbox) in sh.detections.iter().enumerate() {
                collect_detections(inbox, &mut sh.detection_rows[v])?;
            }
            for (inboxes, rows) in sh.particles.iter().zip(&mut sh.view_tracks) {
                for (inbox, rows) in inboxes.iter().zip(rows.iter_mut()) {
                    collect_view_tracks(inbox, rows, self.fps)?;
                }
            }
            if let Some(inbox) = &sh.tracks {
                while let Some(msg) = inbox.receive()? {
                    if !msg.is_end() {
                        push_tracks(&msg, &mut sh.track_rows);
                    }
                }
            }
        }
        if let Some(r) = &mut self.recorder {
            r.drain()?;
        }
        while let Some(msg) = self.tracks.receive()? {
            if msg.is_end() {
                continue;
            }
            let h = msg.header().stream();
            self.latency.end_to_end(h.stamps.source_ns, msg.received_ns);
            push_tracks(&msg, &mut self.track_rows);
            self.frames_tracked += 1;
        }
        Ok(())
    }

    /// Waits on the timing and track listeners with a short tick; `Err` on Ctrl-C/SIGTERM.
    pub(super) fn wait(&self, waitset: &WaitSet<ipc::Service>) -> anyhow::Result<()> {
        let result =
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, Duration::from_millis(10));
        match result {
            Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => Err(anyhow!(Interrupted)),
            Ok(_) => {
                let _ = self.timing.listener().try_wait(|_| {});
                let _ = self.tracks.listener().try_wait(|_| {});
                Ok(())
            }
            Err(e) => Err(anyhow!("waiting for stages: {e:?}")),
        }
    }

    /// A WaitSet for [`Self::wait`], with the listeners to wake on attached by the caller.
    pub(super) fn waitset(&self) -> anyhow::Result<WaitSet<ipc::Service>> {
        WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| anyhow!("creating a WaitSet: {e:?}"))
    }

    /// Writes `tracks.csv`, every view's `detections.txt` and a shadow stage's outputs into
    /// `out`, and closes the recording; the tracks file, the detection files and the recording.
    pub(super) fn write_outputs(&mut self, out: &Path) -> anyhow::Result<(PathBuf, Vec<PathBuf>, Option<PathBuf>)> {
        let tracks = out.join("tracks.csv");
        let file = std::fs::File::create(&tracks).with_context(|| format!("creating {}", tracks.display()))?;
        write_ground_csv(std::io::BufWriter::new(file), &self.track_rows)
            .with_context(|| format!("writing {}", tracks.display()))?;
        let per_view_detections = write_per_view(out, "detections.txt", &self.views, &self.detection_rows)?;
        let recording = match self.recorder.take() {
            Some(r) => Some(r.finish()?),
            None => None,
        };
        if let Some(sh) = &self.shadow {
            let dir = out.join("shadow");
            write_per_view(&dir, "detections.txt", &self.views, &sh.detection_rows)?;
            // A tracker role's view tracks, both sides, as the shadow report scored them.
            write_per_view(out, "view-tracks.txt", &self.views, &sh.view_tracks[0])?;
            write_per_view(&dir, "view-tracks.txt", &self.views, &sh.view_tracks[1])?;
            if sh.tracks.is_some() {
                std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
                let path = dir.join("tracks.csv");
                let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
                write_ground_csv(std::io::BufWriter::new(file), &sh.track_rows)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
        }
        Ok((tracks, per_view_detections, recording))
    }
}

/// A shadow stage's outputs as the launcher collects them, and the stage it shadows.
pub(super) struct ShadowTaps {
    pub(super) role: StageSpec,
    pub(super) spec: StageSpec,
    pub(super) detections: Vec<Inbox<DetectionsStream>>,
    pub(super) tracks: Option<Inbox<TracksStream>>,
    /// A tracker role's particle sets, per view: the stage in the pipeline's, then the shadow's.
    pub(super) particles: [Vec<Inbox<ParticlesStream>>; 2],
    pub(super) detection_rows: Vec<Vec<TrackRow>>,
    pub(super) track_rows: Vec<TrackRow>,
    /// The view tracks made of `particles` (boxes, view-local ids), per side and view.
    pub(super) view_tracks: [Vec<Vec<TrackRow>>; 2],
}

/// Appends every detection that arrived on `inbox` to `rows` (boxes and scores).
fn collect_detections(inbox: &Inbox<DetectionsStream>, rows: &mut Vec<TrackRow>) -> anyhow::Result<()> {
    while let Some(msg) = inbox.receive()? {
        if msg.is_end() {
            continue;
        }
        let frame = msg.header().frame;
        for d in msg.records() {
            let bbox = crowdtrack_shared::geometry::BBox::new(d.x as f64, d.y as f64, d.w as f64, d.h as f64);
            let mut row = TrackRow::with_box(frame, d.id as i64, bbox);
            row.confidence = d.score as f64;
            rows.push(row);
        }
    }
    Ok(())
}

/// Appends the view tracks of every particle set that arrived on `inbox` to `rows`: each
/// tracker's weighted mean foot point and box size, for trackers within
/// [`REPORT_MISSED_S`] seconds of a detection (the frame tracker's own report rule, by
/// default), `fps` turning the trackers' missed frames into seconds.
fn collect_view_tracks(inbox: &Inbox<ParticlesStream>, rows: &mut Vec<TrackRow>, fps: f64) -> anyhow::Result<()> {
    while let Some(msg) = inbox.receive()? {
        if msg.is_end() {
            continue;
        }
        let h = msg.header();
        let per = h.particles_per_tracker as usize;
        if per == 0 {
            continue;
        }
        for chunk in msg.records().chunks_exact(per) {
            if chunk[0].missed as f64 / fps > REPORT_MISSED_S {
                continue;
            }
            let (x, y) = crowdtrack_shared::messages::weighted_foot(chunk);
            let (w, hgt) = (chunk[0].box_w as f64, chunk[0].box_h as f64);
            let bbox = crowdtrack_shared::geometry::BBox::new(x - w / 2.0, y - hgt, w, hgt);
            rows.push(TrackRow::with_box(h.stream.frame, chunk[0].track_id as i64, bbox));
        }
    }
    Ok(())
}

fn push_tracks(msg: &Received<TracksStream>, rows: &mut Vec<TrackRow>) {
    let frame = msg.header().frame;
    for t in msg.records() {
        rows.push(TrackRow::with_ground(frame, t.id as i64, GroundPoint::new(t.x, t.y)));
    }
}

/// Writes `DIR/views/<view>/<file>` (MOTChallenge) for every view with rows; the files.
pub(super) fn write_per_view(
    out: &Path,
    file: &str,
    views: &[String],
    rows: &[Vec<TrackRow>],
) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (v, rows) in rows.iter().enumerate() {
        if rows.is_empty() {
            continue;
        }
        let dir = out.join("views").join(&views[v]);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(file);
        let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        write_mot_csv(std::io::BufWriter::new(file), rows).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

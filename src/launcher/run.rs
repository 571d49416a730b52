//! `crowdtrack run`: creates the run's services, starts the stages, plays the sequence into
//! shared memory, collects tracks and timing, and shuts everything down cleanly, also when a
//! stage dies or the user presses Ctrl-C.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use crowdtrack_shared::annotations::{TrackRow, write_ground_csv, write_mot_csv};
use crowdtrack_shared::geometry::GroundPoint;
use crowdtrack_shared::messages::{FrameHeader, NO_PIXELS, PixelFormat, Stamps, TimingKind, monotonic_ns};
use crowdtrack_shared::sequence::{
    FrameSource, SequenceManifest, VideoDecoder, VideoFrame, decode_frame_into, frame_dimensions, probe_video,
};
use crowdtrack_shared::transport::{
    AppearanceStream, ConfidenceStream, DetectionsStream, FeedbackStream, FramesStream, Header, Inbox, Outbox,
    ParticlesStream, Received, RunPrefix, RunState, SamplesStream, ServiceSettings, Side, StreamKind, StreamServices,
    TimingStream, TracksStream, TransportPlan, open_node, remove_dead_run, remove_node_of, remove_run_files,
    restrict_run_files, scan_runs,
};
use crowdtrack_shared::with_record_stream;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use serde::Serialize;

use super::children::{StageProcess, describe_exit, stop_all};
use super::latency::{InstanceInfo, LatencyCollector, LatencyReport, table};
use super::pipeline::{Pipeline, Placeholders, expand_command};
use super::recording::{Recorder, RecordingIndex, replace_replayed};
use super::restart::{RestartRecord, StandInPort, open_stand_in};
use super::shadow::{Outputs, ShadowReport, ShadowRequest, add_shadow, compare, table as shadow_table};

/// What `crowdtrack run` was asked to do.
pub struct RunOptions {
    pub pipeline: PathBuf,
    pub out: PathBuf,
    pub fps: Option<f64>,
    /// With `fps`: frames never wait for the pipeline; one that cannot be published before the
    /// next falls due is skipped (`--live`).
    pub live: bool,
    /// Overrides the pipeline file's `sequence`.
    pub sequence: Option<PathBuf>,
    pub prefix: Option<String>,
    pub json: bool,
    /// Hold idle CPUs out of deep sleep for the run (`--low-latency`).
    pub hold_cpu_awake: bool,
    /// Streams to record to `DIR/recording/` (`--record`).
    pub record: Vec<StreamKind>,
    /// A recording whose streams stand in for the stages that produce them (`--replay`).
    pub replay: Option<PathBuf>,
    /// A second implementation of one stage, run beside it on the same inputs (`--shadow`).
    pub shadow: Option<ShadowRequest>,
    /// Run only this host's share of a pipeline with [hosts] (`--host`).
    pub host: Option<String>,
    /// The name the hosts' launchers share (`--session`; default the pipeline file's name).
    pub session: Option<String>,
}

/// What the run did, printed at the end and written as `DIR/run.json`.
#[derive(Serialize)]
pub struct RunSummary {
    /// `completed`, `failed` (a stage crashed, failed or stalled; a frame could not be
    /// published) or `interrupted` (SIGINT/SIGTERM): the outputs hold what arrived before.
    pub status: RunStatus,
    /// What ended a run that did not complete.
    pub error: Option<String>,
    /// The stages at fault in a failed run (crashed, failed, stalled or never ready).
    pub failed_stages: Vec<String>,
    /// Frames whose tracks arrived (all of them in a completed run).
    pub frames_tracked: u64,
    pub prefix: String,
    pub views: Vec<String>,
    pub frames: u64,
    pub track_rows: usize,
    pub tracks: PathBuf,
    /// `DIR/views/<view>/detections.txt` (MOTChallenge CSV) for every view a detector served.
    pub per_view_detections: Vec<PathBuf>,
    pub latency: LatencyReport,
    /// Files of the run left in /dev/shm or iceoryx2's folders and removed at the end.
    pub leftover_files_removed: usize,
    /// Earlier runs whose processes all died (a killed launcher) and whose files this run
    /// removed before starting ([`crowdtrack_shared::transport::scan_runs`]).
    pub dead_runs_removed: Vec<String>,
    /// The recording folder, with `--record`.
    pub recording: Option<PathBuf>,
    /// Stages replaced by a recording's replayer, with `--replay`.
    pub replayed: Vec<String>,
    /// The stage and its shadow side by side, with `--shadow`.
    pub shadow: Option<ShadowReport>,
    /// Frames the launcher could not decode (a damaged, truncated or missing JPEG, PNG or video
    /// frame): published without pixels, so each stage answers them empty and counts them
    /// dropped.
    pub unusable_frames: Vec<UnusableFrame>,
    /// Frames never published because the pipeline was busy when the next one fell due
    /// (`--live`): no stage saw them, so they have no tracks.
    pub skipped_frames: Vec<u32>,
    /// Crashes of stages with `restart = "on-failure"`, each with the frames it lost.
    pub restarts: Vec<RestartRecord>,
    /// On a run across hosts (`--host`): this host's bridge report, `DIR/bridge-<host>.json`
    /// (the other hosts' clock offsets with their uncertainty, what crossed per stream).
    pub bridge: Option<crate::bridge::BridgeReport>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Completed,
    Failed,
    Interrupted,
}

/// Stages at fault, named in the error and listed in `run.json`.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
struct StageFault {
    stages: Vec<String>,
    message: String,
}

fn stage_fault(stages: Vec<String>, message: String) -> anyhow::Error {
    anyhow::Error::new(StageFault { stages, message })
}

/// A frame of one view published without pixels, and why.
#[derive(Clone, Debug, Serialize)]
pub struct UnusableFrame {
    pub view: String,
    pub frame: u32,
    pub reason: String,
}

struct Instance {
    name: String,
    view: Option<usize>,
    /// Whether its Work records gate frame completion (stages that may skip frames do not).
    gates: bool,
    /// Restarts allowed after a crash (0: a crash fails the run).
    max_restarts: u32,
    /// Its declared output streams, and their side: where the launcher answers for it.
    outputs: Vec<StreamKind>,
    side: Side,
}

/// Runs a pipeline to its end. Errors name the stage, file or field at fault; the run's
/// processes and shared memory are gone when this returns, whatever happened.
pub fn run(opts: &RunOptions) -> anyhow::Result<RunSummary> {
    iceoryx2::prelude::set_log_level(LogLevel::Error);
    let _cpu_awake = crate::cpu_latency::hold_if(opts.hold_cpu_awake);
    let mut pipeline = Pipeline::load(&opts.pipeline)?;
    let sequence = opts.sequence.clone().or(pipeline.sequence.clone()).with_context(|| {
        format!(
            "{}: no `sequence` given; name one in the file or pass --sequence",
            opts.pipeline.display()
        )
    })?;
    let manifest =
        SequenceManifest::load(&sequence).with_context(|| format!("sequence of {}", opts.pipeline.display()))?;
    let views: Vec<String> = match &pipeline.views {
        Some(v) => v.clone(),
        None => manifest.views.iter().map(|v| v.name.clone()).collect(),
    };
    for v in &views {
        if manifest.view(v).is_none() {
            bail!(
                "{}: views: `{v}` is not a view of {}",
                opts.pipeline.display(),
                sequence.display()
            );
        }
    }
    let replayed = match &opts.replay {
        Some(dir) => {
            let index = RecordingIndex::load(dir)?;
            let dir = dir.canonicalize().unwrap_or(dir.clone());
            let replaced = replace_replayed(&mut pipeline, &index, &dir, &views);
            if replaced.is_empty() {
                bail!(
                    "--replay {}: no stage of {} has all its declared `outputs` in the recording (it holds {})",
                    dir.display(),
                    opts.pipeline.display(),
                    index
                        .files
                        .iter()
                        .map(|f| f.file.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            eprintln!("replaying {} from {}", replaced.join("; "), dir.display());
            replaced
        }
        None => Vec::new(),
    };
    if let Some(req) = &opts.shadow {
        add_shadow(&mut pipeline, req)?;
    }
    let local_views: Vec<bool> = match &opts.host {
        Some(host) => {
            if opts.shadow.is_some() || !opts.record.is_empty() || opts.replay.is_some() {
                bail!("--host: --shadow, --record and --replay work on runs on one host only (not yet across hosts)");
            }
            let session = opts
                .session
                .clone()
                .unwrap_or_else(|| super::hosts::default_session(&opts.pipeline));
            let (local, plan) = super::hosts::plan(&pipeline, &views, host, &session)?;
            eprintln!("{}", plan.describe(&views));
            pipeline = local;
            plan.local_views
        }
        None => vec![true; views.len()],
    };
    let prefix = match &opts.prefix {
        Some(p) => RunPrefix::new(p)?,
        None => RunPrefix::unique(),
    };
    std::fs::create_dir_all(opts.out.join("logs")).with_context(|| format!("creating {}", opts.out.display()))?;
    // Runs whose launcher died left their shared memory behind; the next run removes it.
    let dead_runs_removed = remove_dead_runs();

    // Every instance, in pipeline order.
    let mut instances = Vec::new();
    for s in &pipeline.stages {
        let instance = |name: String, view: Option<usize>| Instance {
            name,
            view,
            gates: s.gates && !s.skip_frames,
            max_restarts: s.max_restarts,
            outputs: s.outputs.clone(),
            side: s.side(),
        };
        if s.per_view {
            for (i, v) in views.iter().enumerate().filter(|(i, _)| local_views[*i]) {
                instances.push(instance(format!("{}-{}", s.name, v), Some(i)));
            }
        } else {
            instances.push(instance(s.name.clone(), None));
        }
    }
    // Frames of other hosts' cameras are neither read nor published here.
    let sizes = views
        .iter()
        .zip(&local_views)
        .map(|(v, local)| match manifest.view(v).unwrap().source() {
            _ if !local => Ok((0, 0)),
            FrameSource::Folder { .. } => {
                let path = manifest.view(v).unwrap().frame_path(manifest.first_frame).unwrap();
                frame_dimensions(&path).with_context(|| format!("first frame of view {v}"))
            }
            FrameSource::Video(path) => probe_video(path)
                .map(|(w, h, _)| (w, h))
                .with_context(|| format!("video of view {v}")),
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    check_shared_memory(&pipeline, &sizes, instances.len(), Path::new("/dev/shm"))?;
    let result = (|| {
        let node = open_node(&prefix, "launcher")?;
        let services = create_services(&node, &prefix, &pipeline, &sizes, instances.len())?;
        // iceoryx2 makes its management segment world-writable: every file of a run is the user's.
        restrict_run_files(&prefix).context("making the run's shared-memory files owner-only")?;
        let timing = Inbox::<TimingStream>::open(&node, &prefix, None)?;
        let tracks = Inbox::<TracksStream>::open(&node, &prefix, None)?;
        let detections = (0..views.len())
            .map(|v| Inbox::<DetectionsStream>::open(&node, &prefix, Some(v as u16)))
            .collect::<Result<Vec<_>, _>>()?;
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
                        .map(|v| Inbox::<DetectionsStream>::open_side(&node, &prefix, Some(v as u16), Side::Shadow))
                        .collect::<Result<Vec<_>, _>>()?
                } else {
                    Vec::new()
                },
                tracks: if spec.outputs.contains(&StreamKind::Tracks) {
                    Some(Inbox::<TracksStream>::open_side(&node, &prefix, None, Side::Shadow)?)
                } else {
                    None
                },
                particles: if spec.outputs.contains(&StreamKind::Particles) {
                    let open = |side| {
                        (0..views.len())
                            .map(|v| Inbox::<ParticlesStream>::open_side(&node, &prefix, Some(v as u16), side))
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
            let index = RecordingIndex {
                version: crowdtrack_shared::recording::VERSION,
                sequence: sequence.canonicalize().unwrap_or(sequence.clone()),
                views: views.clone(),
                first_frame: manifest.first_frame,
                last_frame: manifest.last_frame,
                files: Vec::new(),
            };
            let dir = opts.out.join("recording");
            Some(Recorder::new(&node, &prefix, &opts.record, &views, &dir, index)?)
        };
        let mut r = Run::start(
            opts,
            &pipeline,
            &manifest,
            &views,
            &sizes,
            &prefix,
            &instances,
            &node,
            &timing,
            &tracks,
            &detections,
            recorder,
            shadow,
            local_views,
        )?;
        let outcome = r
            .launch(&pipeline, &sequence)
            .and_then(|()| r.play(opts.fps, opts.live));
        let summary = r.shutdown(outcome);
        drop((detections, tracks, timing, services));
        summary
    })();
    let removed = remove_run_files(&prefix);
    let (mut summary, failure) = result?;
    summary.leftover_files_removed = removed;
    summary.replayed = replayed;
    summary.dead_runs_removed = dead_runs_removed;
    if let Some(host) = &opts.host {
        let path = opts.out.join(format!("bridge-{host}.json"));
        summary.bridge = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
    }
    std::fs::write(opts.out.join("run.json"), serde_json::to_string_pretty(&summary)?)?;
    match failure {
        None => Ok(summary),
        Some(e) => {
            eprintln!(
                "the run {}: {} of {} frames tracked; what arrived is in {} (tracks.csv, latency.json, trace.json, run.json)",
                if summary.status == RunStatus::Interrupted {
                    "was interrupted"
                } else {
                    "failed"
                },
                summary.frames_tracked,
                summary.frames,
                opts.out.display()
            );
            Err(e)
        }
    }
}

struct Run<'a> {
    opts: &'a RunOptions,
    manifest: &'a SequenceManifest,
    views: &'a [String],
    sizes: &'a [(u32, u32)],
    prefix: RunPrefix,
    instances: &'a [Instance],
    max_in_flight: usize,
    stall_timeout: Duration,
    ready_timeout: Duration,
    node: &'a Node<ipc::Service>,
    frames: Vec<Outbox<FramesStream>>,
    /// Per view, its video decoder when the view is a video file.
    videos: Vec<Option<VideoDecoder>>,
    /// Views whose camera is on this host (all but on a run across hosts): only their frames
    /// are read and published here.
    local_views: Vec<bool>,
    /// Frames the launcher could not decode and published without pixels: (view, frame, why).
    unusable: Vec<UnusableFrame>,
    /// Frames skipped in a live run (never published).
    skipped: Vec<u32>,
    timing: &'a Inbox<TimingStream>,
    tracks: &'a Inbox<TracksStream>,
    /// Per-view detections, written as MOTChallenge files when a detector produced any.
    detections: &'a [Inbox<DetectionsStream>],
    detection_rows: Vec<Vec<TrackRow>>,
    recorder: Option<Recorder>,
    shadow: Option<ShadowTaps>,
    processes: Vec<StageProcess>,
    latency: LatencyCollector,
    track_rows: Vec<TrackRow>,
    /// Frames whose tracks message arrived, and frames published.
    frames_tracked: u64,
    frames_published: u64,
    /// Per frame (from the first), which instances reported work on it.
    done: Vec<Vec<bool>>,
    ready: Vec<bool>,
    finished: Vec<bool>,
    failed: Vec<bool>,
    started: Instant,
    /// Frames published or skipped so far (the next frame's index), and whether the frames'
    /// end-of-stream went out.
    next: usize,
    end_sent: bool,
    /// The oldest frame not finished by every stage (frames before it are finished).
    oldest: usize,
    /// Per instance, restarts used; every crash handled so far.
    restarts_used: Vec<u32>,
    restarts: Vec<RestartRecord>,
    /// Publishers answering for crashed stages.
    stand_ins: Vec<StandInPort>,
    /// Per instance, when it reported failure without exiting (a restartable one is killed).
    failed_since: Vec<Option<Instant>>,
    /// Crashed instances to start again once the frames in flight are through, and since
    /// when restarted ones are awaited to report ready.
    respawn_due: Vec<(usize, String)>,
    respawning_since: Option<Instant>,
}

/// Creates every service of the run with the settings of [`ServiceSettings::of`].
fn create_services(
    node: &Node<ipc::Service>,
    prefix: &RunPrefix,
    pipeline: &Pipeline,
    sizes: &[(u32, u32)],
    stages: usize,
) -> anyhow::Result<Vec<StreamServices>> {
    let skip = pipeline.stages.iter().any(|s| s.skip_frames);
    let plan_for = |bytes: usize| TransportPlan {
        stages,
        max_in_flight: pipeline.max_in_flight,
        frame_bytes: bytes,
        frames_may_be_skipped: skip,
    };
    let mut services = Vec::new();
    for (v, &(w, h)) in sizes.iter().enumerate() {
        let plan = plan_for(w as usize * h as usize * 3);
        let view = Some(v as u16);
        services.push(StreamServices::create::<FramesStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Frames, &plan),
        )?);
        services.push(StreamServices::create::<DetectionsStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Detections, &plan),
        )?);
        services.push(StreamServices::create::<ConfidenceStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Confidence, &plan),
        )?);
        services.push(StreamServices::create::<ParticlesStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Particles, &plan),
        )?);
        services.push(StreamServices::create::<FeedbackStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Feedback, &plan),
        )?);
        services.push(StreamServices::create::<AppearanceStream>(
            node,
            prefix,
            view,
            &ServiceSettings::of(StreamKind::Appearance, &plan),
        )?);
    }
    let plan = plan_for(0);
    services.push(StreamServices::create::<SamplesStream>(
        node,
        prefix,
        None,
        &ServiceSettings::of(StreamKind::Samples, &plan),
    )?);
    services.push(StreamServices::create::<TracksStream>(
        node,
        prefix,
        None,
        &ServiceSettings::of(StreamKind::Tracks, &plan),
    )?);
    services.push(StreamServices::create::<TimingStream>(
        node,
        prefix,
        None,
        &ServiceSettings::of(StreamKind::Timing, &plan),
    )?);
    // A shadow stage's outputs, on their own services that only the launcher reads.
    for spec in pipeline.stages.iter().filter(|s| s.shadow) {
        for &kind in &spec.outputs {
            let each: Vec<Option<u16>> = if kind.per_view() {
                (0..sizes.len() as u16).map(Some).collect()
            } else {
                vec![None]
            };
            for view in each {
                let bytes = view.map_or(0, |v| sizes[v as usize].0 as usize * sizes[v as usize].1 as usize * 3);
                let settings = ServiceSettings::of(kind, &plan_for(bytes));
                let created = with_record_stream!(
                    kind,
                    StreamServices::create_side(node, prefix, view, Side::Shadow, &settings),
                    continue
                );
                services.push(created?);
            }
        }
    }
    Ok(services)
}

impl<'a> Run<'a> {
    #[allow(clippy::too_many_arguments)]
    fn start(
        opts: &'a RunOptions,
        pipeline: &Pipeline,
        manifest: &'a SequenceManifest,
        views: &'a [String],
        sizes: &'a [(u32, u32)],
        prefix: &RunPrefix,
        instances: &'a [Instance],
        node: &'a Node<ipc::Service>,
        timing: &'a Inbox<TimingStream>,
        tracks: &'a Inbox<TracksStream>,
        detections: &'a [Inbox<DetectionsStream>],
        recorder: Option<Recorder>,
        shadow: Option<ShadowTaps>,
        local_views: Vec<bool>,
    ) -> anyhow::Result<Run<'a>> {
        let stall_timeout = Duration::from_secs_f64(pipeline.stall_timeout_s);
        let frames = sizes
            .iter()
            .enumerate()
            .map(|(v, &(w, h))| {
                Outbox::<FramesStream>::open(
                    node,
                    prefix,
                    Some(v as u16),
                    w as usize * h as usize * 3,
                    false,
                    stall_timeout,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let videos = views
            .iter()
            .zip(&local_views)
            .map(|(v, local)| match manifest.view(v).unwrap().source() {
                _ if !local => Ok(None),
                FrameSource::Video(path) => VideoDecoder::open(path)
                    .map(Some)
                    .with_context(|| format!("video of view {v}")),
                FrameSource::Folder { .. } => Ok(None),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let info = instances
            .iter()
            .map(|i| InstanceInfo {
                name: i.name.clone(),
                view: i.view.map(|v| views[v].clone()),
            })
            .collect();
        let run = Run {
            opts,
            manifest,
            views,
            sizes,
            prefix: prefix.clone(),
            instances,
            max_in_flight: pipeline.max_in_flight,
            stall_timeout,
            ready_timeout: Duration::from_secs_f64(pipeline.ready_timeout_s),
            node,
            frames,
            videos,
            local_views,
            unusable: Vec::new(),
            skipped: Vec::new(),
            timing,
            tracks,
            processes: Vec::new(),
            latency: LatencyCollector::new(info, monotonic_ns()),
            track_rows: Vec::new(),
            frames_tracked: 0,
            frames_published: 0,
            detections,
            detection_rows: vec![Vec::new(); views.len()],
            recorder,
            shadow,
            done: vec![vec![false; instances.len()]; manifest.num_frames() as usize],
            ready: vec![false; instances.len()],
            finished: vec![false; instances.len()],
            failed: vec![false; instances.len()],
            started: Instant::now(),
            next: 0,
            end_sent: false,
            oldest: 0,
            restarts_used: vec![0; instances.len()],
            restarts: Vec::new(),
            stand_ins: Vec::new(),
            failed_since: vec![None; instances.len()],
            respawn_due: Vec::new(),
            respawning_since: None,
        };
        Ok(run)
    }

    /// Starts every stage and waits until all report ready.
    fn launch(&mut self, pipeline: &Pipeline, sequence: &Path) -> anyhow::Result<()> {
        self.spawn_all(pipeline, sequence)?;
        self.wait_ready(Duration::from_secs_f64(pipeline.ready_timeout_s))
    }

    fn spawn_all(&mut self, pipeline: &Pipeline, sequence: &Path) -> anyhow::Result<()> {
        let bin = std::env::current_exe().context("locating the crowdtrack executable")?;
        let views = self.views.join(",");
        let manifest = sequence.canonicalize().unwrap_or(sequence.to_path_buf());
        let pipeline_dir = pipeline.path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut index = 0;
        for spec in &pipeline.stages {
            let views_of: Vec<Option<usize>> = if spec.per_view {
                (0..self.views.len())
                    .filter(|v| self.local_views[*v])
                    .map(Some)
                    .collect()
            } else {
                vec![None]
            };
            for view in views_of {
                let inst = &self.instances[index];
                let argv = expand_command(
                    &spec.command,
                    &Placeholders {
                        bin: &bin.to_string_lossy(),
                        bin_dir: &bin
                            .parent()
                            .map(|d| d.to_string_lossy().into_owned())
                            .unwrap_or_default(),
                        prefix: self.prefix.as_str(),
                        stage: &inst.name,
                        stage_index: index,
                        view: view.map(|v| (self.views[v].as_str(), v)),
                        views: &views,
                        manifest: &manifest.to_string_lossy(),
                        out: &self.opts.out.to_string_lossy(),
                        pipeline_dir: &pipeline_dir.to_string_lossy(),
                        shadow: spec.shadow,
                    },
                )
                .map_err(|e| anyhow!("{}: stage `{}`: command: {e}", pipeline.path.display(), spec.name))?;
                let log = self.opts.out.join("logs").join(format!("{}.log", inst.name));
                self.processes
                    .push(StageProcess::spawn(&inst.name, &argv, &log, spec.nice)?);
                index += 1;
            }
        }
        Ok(())
    }

    /// Drains timing and track messages.
    fn drain(&mut self) -> anyhow::Result<()> {
        while let Some(msg) = self.timing.receive()? {
            for rec in msg.records() {
                let stage = rec.stage as usize;
                if stage >= self.instances.len() {
                    continue;
                }
                match TimingKind::from_u16(rec.kind) {
                    Some(TimingKind::Ready) => self.ready[stage] = true,
                    Some(TimingKind::Work) => {
                        self.latency.work(stage, rec.frame, rec.t0_ns, rec.t1_ns);
                        if let Some(row) = rec
                            .frame
                            .checked_sub(self.manifest.first_frame)
                            .and_then(|i| self.done.get_mut(i as usize))
                        {
                            row[stage] = true;
                        }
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
                        self.finished[stage] = true;
                        self.latency.finished(stage, rec.dropped);
                    }
                    Some(TimingKind::Failed) => self.failed[stage] = true,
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
                    collect_view_tracks(inbox, rows)?;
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

    /// A stage that exited or failed before finishing, as an error naming it.
    fn check_processes(&mut self) -> anyhow::Result<()> {
        self.check_restartable()?;
        // A stage's Finished record is sent before it exits: after seeing an exit, read the
        // records that may have arrived since the last drain before judging it. Stages that may
        // still be restarted are left unreaped: check_restartable reaps them.
        let mut exited = false;
        for (i, p) in self.processes.iter_mut().enumerate() {
            if !restartable(p, self.restarts_used[i], &self.instances[i]) {
                exited |= p.poll().is_some();
            }
        }
        if exited {
            self.drain()?;
        }
        for (i, p) in self.processes.iter_mut().enumerate() {
            if let Some(status) = p.exit.filter(|_| !p.reported)
                && !(status.success() && self.finished[i])
            {
                p.reported = true;
                return Err(stage_fault(
                    vec![p.name.clone()],
                    format!(
                        "stage `{}` (pid {}) {} before finishing; last lines of {}:\n{}",
                        p.name,
                        p.pid(),
                        describe_exit(&status),
                        p.log.display(),
                        p.log_tail(8)
                    ),
                ));
            }
            if restartable(p, self.restarts_used[i], &self.instances[i]) {
                // It reported failure and does not exit: killed, it goes the restart way.
                if self.failed[i] && p.exit.is_none() {
                    let since = *self.failed_since[i].get_or_insert_with(Instant::now);
                    if since.elapsed() > Duration::from_secs(2) {
                        p.kill();
                    }
                }
                continue;
            }
            if self.failed[i] && p.exit.is_none() {
                // It reported failure; wait for its exit status to report it.
                let start = Instant::now();
                while p.poll().is_none() && start.elapsed() < Duration::from_secs(2) {
                    std::thread::sleep(Duration::from_millis(5));
                }
                let status = p
                    .exit
                    .map(|s| describe_exit(&s))
                    .unwrap_or_else(|| "did not exit".into());
                return Err(stage_fault(
                    vec![p.name.clone()],
                    format!(
                        "stage `{}` failed ({status}); last lines of {}:\n{}",
                        p.name,
                        p.log.display(),
                        p.log_tail(8)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Stages with restarts left that exited before finishing: answered for and due to start
    /// again (see [`Self::stand_in_for`]). Looked at before the processes are reaped.
    fn check_restartable(&mut self) -> anyhow::Result<()> {
        let exited: Vec<(usize, std::process::ExitStatus)> = (0..self.processes.len())
            .filter(|&i| self.may_restart(i))
            .filter_map(|i| self.processes[i].peek_exit().map(|s| (i, s)))
            .collect();
        if exited.is_empty() {
            return Ok(());
        }
        // Its Finished record may have arrived since the last drain.
        self.drain()?;
        for (i, status) in exited {
            if status.success() && self.finished[i] {
                // Done: reaped as any stage that finished.
                self.processes[i].poll();
            } else {
                self.stand_in_for(i, &status)?;
            }
        }
        Ok(())
    }

    /// Whether instance `i` is running and would be restarted if it crashed now.
    fn may_restart(&self, i: usize) -> bool {
        restartable(&self.processes[i], self.restarts_used[i], &self.instances[i])
    }

    /// Handles the crash of restartable instance `i`: removes what its process left in shared
    /// memory before reaping it (so no peer sees a dead node), answers every frame it was given
    /// and did not finish with an empty message on each of its outputs, counts those frames as
    /// dropped by it, and schedules its restart (or, when its input has ended already, ends its
    /// outputs in its place).
    fn stand_in_for(&mut self, i: usize, status: &std::process::ExitStatus) -> anyhow::Result<()> {
        let exit = describe_exit(status);
        let inst = &self.instances[i];
        // The stand-ins first, so that no consumer ever sees an output without a publisher.
        // A per-view output of a stage that has no view (the fuser's feedback) gets one per view.
        for &kind in &inst.outputs {
            let views: Vec<Option<u16>> = match (kind.per_view(), inst.view) {
                (true, Some(v)) => vec![Some(v as u16)],
                (true, None) => (0..self.views.len() as u16).map(Some).collect(),
                (false, _) => vec![None],
            };
            for view in views {
                if !self
                    .stand_ins
                    .iter()
                    .any(|s| s.instance == i && s.kind == kind && s.view == view)
                {
                    let publisher = open_stand_in(self.node, &self.prefix, kind, view, inst.side, self.stall_timeout)
                        .map_err(|e| {
                        stage_fault(
                            vec![inst.name.clone()],
                            format!("answering for stage `{}`: {e:#}", inst.name),
                        )
                    })?;
                    self.stand_ins.push(StandInPort {
                        instance: i,
                        kind,
                        view,
                        publisher,
                    });
                }
            }
        }
        let p = &mut self.processes[i];
        if !remove_node_of(self.node, p.pid(), Duration::from_secs(1)) {
            p.poll();
            p.reported = true;
            return Err(stage_fault(
                vec![p.name.clone()],
                format!(
                    "stage `{}` (pid {}) {exit}; its iceoryx2 node could not be removed to restart it",
                    p.name,
                    p.pid()
                ),
            ));
        }
        p.poll();
        p.reported = true;
        let first = self.manifest.first_frame;
        // The frames in flight it had not finished (older ones are finished, or skipped by a
        // stage that may skip frames).
        let lost: Vec<usize> = (self.oldest..self.next).filter(|&f| !self.done[f][i]).collect();
        for port in self.stand_ins.iter().filter(|s| s.instance == i) {
            // The simulator labels what it makes from frame t's tracks t + 1.
            let label = |f: usize| first + f as u32 + u32::from(port.kind == StreamKind::Samples);
            for &f in &lost {
                port.publisher
                    .answer_empty(label(f))
                    .with_context(|| format!("answering frame {} for stage `{}`", first + f as u32, inst.name))?;
            }
            if self.end_sent {
                port.publisher.end(label(self.manifest.num_frames() as usize - 1))?;
            }
        }
        for &f in &lost {
            self.done[f][i] = true;
        }
        self.latency.lost(i, lost.len() as u64);
        self.restarts_used[i] += 1;
        self.failed[i] = false;
        self.failed_since[i] = None;
        let restarted = !self.end_sent;
        if restarted {
            self.ready[i] = false;
            self.respawn_due.push((i, exit.clone()));
        } else {
            self.finished[i] = true;
        }
        eprintln!(
            "stage `{}` (pid {}) {exit}: {} frame(s) it had not finished answered empty; {} ({} of {} restarts)",
            inst.name,
            self.processes[i].pid(),
            lost.len(),
            if restarted {
                "restarting it once the frames in flight are through"
            } else {
                "its input had ended, so not restarted"
            },
            self.restarts_used[i],
            inst.max_restarts
        );
        self.restarts.push(RestartRecord {
            stage: inst.name.clone(),
            exit,
            at_s: self.started.elapsed().as_secs_f64(),
            frames_lost: lost.iter().map(|&f| first + f as u32).collect(),
            restarted,
        });
        Ok(())
    }

    /// Starts crashed instances again once no frame is in flight (so none of theirs arrives
    /// late), then holds publishing until they report ready. Whether publishing must wait.
    fn restart_due(&mut self, in_flight: usize) -> anyhow::Result<bool> {
        if !self.respawn_due.is_empty() && in_flight == 0 {
            for (i, why) in std::mem::take(&mut self.respawn_due) {
                self.processes[i] = self.processes[i].respawn(&why, self.restarts_used[i])?;
            }
            self.respawning_since = Some(Instant::now());
        }
        if let Some(since) = self.respawning_since {
            if self.ready.iter().all(|r| *r) {
                self.respawning_since = None;
            } else if since.elapsed() > self.ready_timeout {
                let missing: Vec<String> = self
                    .instances
                    .iter()
                    .zip(&self.ready)
                    .filter(|(_, r)| !**r)
                    .map(|(i, _)| i.name.clone())
                    .collect();
                return Err(stage_fault(
                    missing.clone(),
                    format!(
                        "restarted stage(s) {} did not report ready within {:.0} s",
                        missing.join(", "),
                        self.ready_timeout.as_secs_f64()
                    ),
                ));
            }
        }
        Ok(!self.respawn_due.is_empty() || self.respawning_since.is_some())
    }

    /// Waits on the timing and track listeners with a short tick; `Err` on Ctrl-C/SIGTERM.
    fn wait(&self, waitset: &WaitSet<ipc::Service>) -> anyhow::Result<()> {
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

    fn waitset(&self) -> anyhow::Result<WaitSet<ipc::Service>> {
        WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| anyhow!("creating a WaitSet: {e:?}"))
    }

    fn wait_ready(&mut self, timeout: Duration) -> anyhow::Result<()> {
        let waitset = self.waitset()?;
        let timing = self.timing;
        let _g1 = waitset
            .attach_notification(timing.listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let start = Instant::now();
        loop {
            self.drain()?;
            self.check_processes()?;
            // A restartable stage that crashed while starting is started again.
            self.restart_due(0)?;
            let missing: Vec<&str> = self
                .instances
                .iter()
                .zip(&self.ready)
                .filter(|(_, r)| !**r)
                .map(|(i, _)| i.name.as_str())
                .collect();
            if missing.is_empty() {
                return Ok(());
            }
            if start.elapsed() > timeout {
                return Err(stage_fault(
                    missing.iter().map(|m| m.to_string()).collect(),
                    format!(
                        "stage(s) {} did not report ready within {:.0} s (see {}/logs)",
                        missing.join(", "),
                        timeout.as_secs_f64(),
                        self.opts.out.display()
                    ),
                ));
            }
            self.wait(&waitset)?;
        }
    }

    fn frame_complete(&self, index: usize) -> bool {
        self.done[index]
            .iter()
            .zip(self.instances)
            .all(|(d, inst)| *d || !inst.gates)
    }

    /// Publishes every frame, at most `max_in_flight` unfinished at a time, paced at `fps` if
    /// given; `live` skips frames instead of waiting (see [`RunOptions::live`]).
    fn play(&mut self, fps: Option<f64>, live: bool) -> anyhow::Result<()> {
        let waitset = self.waitset()?;
        let (timing, tracks) = (self.timing, self.tracks);
        let _g1 = waitset
            .attach_notification(timing.listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let _g2 = waitset
            .attach_notification(tracks.listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let total = self.manifest.num_frames() as usize;
        let progress = indicatif::ProgressBar::new(total as u64).with_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} playing {pos}/{len} frames [{bar:30}] {per_sec} eta {eta}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        self.started = Instant::now();
        let mut last_progress = Instant::now();
        loop {
            self.drain()?;
            self.check_processes()?;
            let next = self.next;
            while self.oldest < next && self.frame_complete(self.oldest) {
                self.oldest += 1;
                last_progress = Instant::now();
                progress.set_position(self.oldest as u64);
            }
            let oldest = self.oldest;
            let restarting = self.restart_due(next - oldest)?;
            // Waiting for a restarted stage to be ready is timed by ready_timeout_s; waiting
            // for the frames in flight before restarting it, by the stall timeout as always.
            if self.respawning_since.is_some() {
                last_progress = Instant::now();
            }
            if oldest == total && self.end_sent && self.finished.iter().all(|f| *f) {
                progress.finish_and_clear();
                return Ok(());
            }
            let due = fps.is_none_or(|f| self.started.elapsed().as_secs_f64() * f >= next as f64);
            let room = next - oldest < self.max_in_flight && !restarting;
            if next < total && due && live {
                // A live camera keeps only its newest frame: frames that fell due while the
                // pipeline was full are skipped when a later one is due.
                let newest = fps.map_or(next, |f| (self.started.elapsed().as_secs_f64() * f) as usize);
                let newest = newest.clamp(next, total - 1);
                if !room && newest > next {
                    self.skip(next);
                    self.next += 1;
                    continue;
                }
            }
            if next < total && room && due {
                self.publish(next)?;
                self.next += 1;
                continue;
            }
            if next == total && !self.end_sent && !restarting {
                for f in &self.frames {
                    f.send_end(self.manifest.last_frame)?;
                }
                self.end_sent = true;
            }
            if last_progress.elapsed() > self.stall_timeout {
                let waiting: Vec<&str> = if oldest < total {
                    self.instances
                        .iter()
                        .zip(&self.done[oldest])
                        .filter(|(i, d)| i.gates && !**d)
                        .map(|(i, _)| i.name.as_str())
                        .collect()
                } else {
                    self.instances
                        .iter()
                        .zip(&self.finished)
                        .filter(|(_, f)| !**f)
                        .map(|(i, _)| i.name.as_str())
                        .collect()
                };
                let what = if oldest < total {
                    format!("frame {}", self.manifest.first_frame as usize + oldest)
                } else {
                    "the end of the stream".into()
                };
                return Err(stage_fault(
                    waiting.iter().map(|w| w.to_string()).collect(),
                    format!(
                        "stall: {} did not finish {what} within {:.0} s",
                        waiting.join(", "),
                        self.stall_timeout.as_secs_f64()
                    ),
                ));
            }
            self.wait(&waitset)?;
        }
    }

    /// Skips frame `index` (never published): every stage counts as done with it.
    fn skip(&mut self, index: usize) {
        self.skipped.push(self.manifest.first_frame + index as u32);
        self.done[index].iter_mut().for_each(|d| *d = true);
    }

    /// Decodes frame `index` of every view straight into a loaned shared-memory slice and sends it.
    fn publish(&mut self, index: usize) -> anyhow::Result<()> {
        let frame = self.manifest.first_frame + index as u32;
        let start = monotonic_ns();
        for (v, name) in self.views.iter().enumerate() {
            if !self.local_views[v] {
                continue;
            }
            let (w, h) = self.sizes[v];
            let decode_start = monotonic_ns();
            let stamps = Stamps {
                source_ns: start,
                work_start_ns: decode_start,
                ..Stamps::default()
            };
            let set = |hdr: &mut FrameHeader| {
                hdr.width = w;
                hdr.height = h;
                hdr.pixel_format = PixelFormat::Rgb8 as u32;
                hdr.stride = w * 3;
            };
            let unusable = match &mut self.videos[v] {
                None => {
                    let path = self.manifest.view(name).unwrap().frame_path(frame).unwrap();
                    self.frames[v]
                        .send_filled(frame, w as usize * h as usize * 3, stamps, |hdr, bytes| {
                            decode_frame_into(&path, w, h, bytes).map(|_| set(hdr))
                        })?
                        .err()
                        .map(|e| e.to_string())
                }
                Some(video) => {
                    // Sequence frame f is the video's frame f - 1.
                    let index = frame as u64 - 1;
                    let mut status = Ok(VideoFrame::Decoded);
                    let outcome =
                        self.frames[v].send_filled(frame, w as usize * h as usize * 3, stamps, |hdr, bytes| {
                            status = video.frame_into(index, bytes);
                            match &status {
                                Ok(VideoFrame::Decoded) => {
                                    set(hdr);
                                    Ok(())
                                }
                                _ => Err(()),
                            }
                        })?;
                    match (outcome, status) {
                        (Ok(()), _) => None,
                        (Err(()), Ok(VideoFrame::Damaged(why))) => Some(format!("damaged ({why})")),
                        (Err(()), Ok(VideoFrame::Missing(why))) => Some(format!("missing: {why}")),
                        (Err(()), Err(e)) => return Err(anyhow!(e).context(format!("view {name}, frame {frame}"))),
                        (Err(()), Ok(VideoFrame::Decoded)) => unreachable!("a decoded frame is sent"),
                    }
                }
            };
            if let Some(why) = unusable {
                // No pixels for this frame: every stage answers it empty and counts it dropped.
                eprintln!("view {name}, frame {frame}: {why}; published without pixels");
                self.frames[v].send(frame, 0, stamps, |hdr, _| {
                    hdr.pixel_format = NO_PIXELS;
                })?;
                self.unusable.push(UnusableFrame {
                    view: name.clone(),
                    frame,
                    reason: why,
                });
            }
        }
        self.latency.published(frame, start, monotonic_ns());
        self.frames_published += 1;
        Ok(())
    }

    /// Stops every stage, writes the outputs and reports. A run that failed or was interrupted
    /// still writes what arrived before (its error is returned beside the summary); `Err` only
    /// when the outputs could not be written.
    fn shutdown(mut self, outcome: anyhow::Result<()>) -> anyhow::Result<(RunSummary, Option<anyhow::Error>)> {
        let interrupted = outcome.as_ref().err().is_some_and(|e| e.is::<Interrupted>());
        let grace = if outcome.is_ok() {
            Duration::from_secs(5)
        } else {
            Duration::from_millis(900)
        };
        stop_all(&mut self.processes, grace, outcome.is_err());
        // Remove what dead stages left behind (their nodes, ports and segments).
        self.node.try_cleanup_dead_nodes();
        let failure = outcome.err().map(|e| {
            if interrupted {
                anyhow!("interrupted: stopped {} stage(s) cleanly", self.processes.len())
            } else {
                e
            }
        });
        let _ = self.drain();
        let tracks = self.opts.out.join("tracks.csv");
        let file = std::fs::File::create(&tracks).with_context(|| format!("creating {}", tracks.display()))?;
        write_ground_csv(std::io::BufWriter::new(file), &self.track_rows)
            .with_context(|| format!("writing {}", tracks.display()))?;
        let per_view_detections = write_per_view(&self.opts.out, "detections.txt", self.views, &self.detection_rows)?;
        let recording = match self.recorder.take() {
            Some(r) => Some(r.finish()?),
            None => None,
        };
        if let Some(sh) = &self.shadow {
            let dir = self.opts.out.join("shadow");
            write_per_view(&dir, "detections.txt", self.views, &sh.detection_rows)?;
            // A tracker role's view tracks, both sides, as the shadow report scored them.
            write_per_view(&self.opts.out, "view-tracks.txt", self.views, &sh.view_tracks[0])?;
            write_per_view(&dir, "view-tracks.txt", self.views, &sh.view_tracks[1])?;
            if sh.tracks.is_some() {
                std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
                let path = dir.join("tracks.csv");
                let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
                write_ground_csv(std::io::BufWriter::new(file), &sh.track_rows)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
        }
        let wall = self.started.elapsed().as_secs_f64();
        let latency = self.latency.report(self.frames_published, wall);
        std::fs::write(
            self.opts.out.join("latency.json"),
            serde_json::to_string_pretty(&latency)?,
        )?;
        std::fs::write(
            self.opts.out.join("trace.json"),
            serde_json::to_string(&self.latency.trace())?,
        )?;
        // Scores of a run cut short would compare the two sides on different frames.
        let shadow = self.shadow.as_ref().filter(|_| failure.is_none()).map(|sh| {
            compare(
                &sh.role,
                &sh.spec,
                &latency,
                self.manifest,
                self.views,
                Outputs {
                    detections: &self.detection_rows,
                    tracks: &self.track_rows,
                    view_tracks: &sh.view_tracks[0],
                },
                Outputs {
                    detections: &sh.detection_rows,
                    tracks: &sh.track_rows,
                    view_tracks: &sh.view_tracks[1],
                },
            )
        });
        if !self.opts.json {
            eprintln!("{}", table(&latency));
            let o = &latency.overhead;
            eprintln!(
                "per frame: {:.1} ms of stage work; {:.1} ms between stages, of which {:.1} ms queued behind busy stages and {:.2} ms in transit ({:.1}% of the work)",
                o.work_ms_per_frame,
                o.edges_ms_per_frame,
                o.queued_ms_per_frame,
                o.transit_ms_per_frame,
                100.0 * o.transit_share_of_work
            );
            if let Some(r) = &shadow {
                eprintln!("{}", shadow_table(r));
            }
        }
        let (status, error, failed_stages) = match &failure {
            None => (RunStatus::Completed, None, Vec::new()),
            Some(e) => (
                if interrupted {
                    RunStatus::Interrupted
                } else {
                    RunStatus::Failed
                },
                Some(format!("{e:#}")),
                e.downcast_ref::<StageFault>()
                    .map(|f| f.stages.clone())
                    .unwrap_or_default(),
            ),
        };
        let summary = RunSummary {
            status,
            error,
            failed_stages,
            frames_tracked: self.frames_tracked,
            prefix: self.prefix.to_string(),
            views: self.views.to_vec(),
            frames: self.manifest.num_frames() as u64,
            track_rows: self.track_rows.len(),
            tracks,
            per_view_detections,
            latency,
            leftover_files_removed: 0,
            dead_runs_removed: Vec::new(),
            recording,
            replayed: Vec::new(),
            shadow,
            unusable_frames: std::mem::take(&mut self.unusable),
            skipped_frames: std::mem::take(&mut self.skipped),
            restarts: std::mem::take(&mut self.restarts),
            bridge: None,
        };
        Ok((summary, failure))
    }
}

/// Whether process `p` of `instance`, having used `used` restarts, is running and would be
/// restarted if it crashed now.
fn restartable(p: &StageProcess, used: u32, instance: &Instance) -> bool {
    p.exit.is_none() && !p.reported && used < instance.max_restarts
}

/// The run was stopped by SIGINT/SIGTERM.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
struct Interrupted;

/// Removes the files of crowdtrack runs with no live process (as `crowdtrack cleanup` does,
/// nodeless runs after a minute); their prefixes.
fn remove_dead_runs() -> Vec<String> {
    let mut removed = Vec::new();
    for r in scan_runs() {
        if r.state(Duration::from_secs(60)) == RunState::Dead && remove_dead_run(&r) > 0 {
            eprintln!(
                "removed {} file(s) ({:.1} MB) of dead run {} (its processes had all died)",
                r.files.len(),
                r.bytes as f64 / 1e6,
                r.prefix
            );
            removed.push(r.prefix);
        }
    }
    removed
}

/// A shadow stage's outputs as the launcher collects them, and the stage it shadows.
struct ShadowTaps {
    role: super::pipeline::StageSpec,
    spec: super::pipeline::StageSpec,
    detections: Vec<Inbox<DetectionsStream>>,
    tracks: Option<Inbox<TracksStream>>,
    /// A tracker role's particle sets, per view: the stage in the pipeline's, then the shadow's.
    particles: [Vec<Inbox<ParticlesStream>>; 2],
    detection_rows: Vec<Vec<TrackRow>>,
    track_rows: Vec<TrackRow>,
    /// The view tracks made of `particles` (boxes, view-local ids), per side and view.
    view_tracks: [Vec<Vec<TrackRow>>; 2],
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
/// [`REPORT_MISSED`] frames of a detection (the frame tracker's own report rule, by default).
fn collect_view_tracks(inbox: &Inbox<ParticlesStream>, rows: &mut Vec<TrackRow>) -> anyhow::Result<()> {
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
            if chunk[0].missed > REPORT_MISSED {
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

/// A view track is scored while it has missed at most this many frames (the frame tracker's
/// default `report_missed`).
pub const REPORT_MISSED: u32 = 1;

fn push_tracks(msg: &Received<TracksStream>, rows: &mut Vec<TrackRow>) {
    let frame = msg.header().frame;
    for t in msg.records() {
        rows.push(TrackRow::with_ground(frame, t.id as i64, GroundPoint::new(t.x, t.y)));
    }
}

/// Writes `DIR/views/<view>/<file>` (MOTChallenge) for every view with rows; the files.
fn write_per_view(out: &Path, file: &str, views: &[String], rows: &[Vec<TrackRow>]) -> anyhow::Result<Vec<PathBuf>> {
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

/// Bytes of shared memory the frame services of a run take: iceoryx2 sizes each publisher's
/// data segment for every subscriber's queue and borrowed samples plus its own loans (measured:
/// 56 frames of 1.3 MB per view for 8 stages and 2 frames in flight).
pub fn frame_memory(sizes: &[(u32, u32)], stages: usize, max_in_flight: usize) -> u64 {
    let samples = (stages as u64 + 1) * (max_in_flight as u64 + 2 + 2) + 2;
    sizes.iter().map(|&(w, h)| w as u64 * h as u64 * 3 * samples).sum()
}

/// Fails before anything is allocated when the frames of the run cannot fit in `shm`.
fn check_shared_memory(pipeline: &Pipeline, sizes: &[(u32, u32)], stages: usize, shm: &Path) -> anyhow::Result<()> {
    let need = frame_memory(sizes, stages, pipeline.max_in_flight);
    let Ok(path) = std::ffi::CString::new(shm.as_os_str().as_encoded_bytes()) else {
        return Ok(());
    };
    // SAFETY: statvfs writes into the struct we own; the path is a valid C string.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(path.as_ptr(), &mut st) } != 0 {
        return Ok(()); // no /dev/shm to ask: iceoryx2 reports what it cannot map
    }
    let free = st.f_bavail as u64 * st.f_frsize as u64;
    if need > free {
        bail!(
            "{}: the run's frames need about {} MB of shared memory ({} view(s), {} stage process(es), max_in_flight {}), and {} has {} MB free: lower max_in_flight, or run fewer stages or views",
            pipeline.path.display(),
            need >> 20,
            sizes.len(),
            stages,
            pipeline.max_in_flight,
            shm.display(),
            free >> 20
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_memory_is_estimated_and_checked_before_allocating() {
        // The measured case: 3 views of 768x576, 8 stages, 2 frames in flight: 74 MB a view.
        assert_eq!(frame_memory(&[(768, 576)], 8, 2), 56 * 768 * 576 * 3);
        let pipeline = Pipeline::parse(
            "max_in_flight = 64\n[[stage]]\nname = \"a\"\ncommand = \"x\"\n",
            Path::new("p.toml"),
        )
        .unwrap();
        check_shared_memory(&pipeline, &[(768, 576); 3], 8, Path::new("/dev/shm")).unwrap();
        // 16 views of 16384 x 16384: 400 TB, more than any /dev/shm holds.
        let e = check_shared_memory(&pipeline, &[(16384, 16384); 16], 40, Path::new("/dev/shm"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.toml: the run's frames need about") && e.contains("lower max_in_flight"),
            "{e}"
        );
    }
}

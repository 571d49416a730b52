//! What `crowdtrack run` was asked to do, and that request resolved before anything starts:
//! the pipeline (with `--replay`, `--shadow` and `--host` applied), the sequence and its views,
//! the run's prefix, every stage instance and the frames' sizes.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::sequence::{FrameSource, SequenceManifest, frame_dimensions, probe_video};
use crowdtrack_shared::transport::{RunPrefix, StreamKind};

use super::pipeline::Pipeline;
use super::progress::Instance;
use super::recording::{RecordingIndex, replace_replayed};
use super::services::{check_shared_memory, remove_dead_runs};
use super::shadow::{ShadowRequest, add_shadow};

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

/// A run's request resolved: what every part of the launcher starts from.
pub(super) struct Setup<'a> {
    pub(super) opts: &'a RunOptions,
    pub(super) pipeline: Pipeline,
    pub(super) sequence: PathBuf,
    pub(super) manifest: SequenceManifest,
    pub(super) views: Vec<String>,
    /// Views whose camera is on this host (all but on a run across hosts): only their frames
    /// are read and published here.
    pub(super) local_views: Vec<bool>,
    pub(super) prefix: RunPrefix,
    /// Every instance, in pipeline order.
    pub(super) instances: Vec<Instance>,
    /// Per view, its frames' width and height ((0, 0) for other hosts' views).
    pub(super) sizes: Vec<(u32, u32)>,
    /// Stages replaced by a recording's replayer, with `--replay`.
    pub(super) replayed: Vec<String>,
    /// Earlier runs whose files were removed before this one started.
    pub(super) dead_runs_removed: Vec<String>,
}

impl<'a> Setup<'a> {
    /// Loads and checks everything `opts` names; creates `DIR/logs` and removes dead runs'
    /// shared memory. Errors name the file, view or flag at fault.
    pub(super) fn resolve(opts: &'a RunOptions) -> anyhow::Result<Self> {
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
                    bail!(
                        "--host: --shadow, --record and --replay work on runs on one host only (not yet across hosts)"
                    );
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
        Ok(Setup {
            opts,
            pipeline,
            sequence,
            manifest,
            views,
            local_views,
            prefix,
            instances,
            sizes,
            replayed,
            dead_runs_removed,
        })
    }
}

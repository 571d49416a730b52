//! `crowdtrack run --record` and `--replay`: the launcher subscribes to the chosen streams and
//! writes each (per view) to `DIR/recording/<stream>[-<view>].ctrec` in the format of
//! [`crowdtrack_shared::recording`], with an index `recording.json`; a later run replaces every
//! stage whose declared outputs are all in a recording by `crowdtrack stage replay-recording`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::messages::{Plain, bytes_of};
use crowdtrack_shared::recording::{Layout, RecordingWriter, file_name};
use crowdtrack_shared::transport::{
    AppearanceStream, ConfidenceStream, DetectionsStream, FeedbackStream, FramesStream, Inbox, ParticlesStream,
    RunPrefix, SamplesStream, Stream, StreamKind, TracksStream,
};
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::pipeline::Pipeline;

/// The index of a recording folder (`recording.json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RecordingIndex {
    /// [`crowdtrack_shared::recording::VERSION`] of the files.
    pub version: u32,
    pub sequence: PathBuf,
    pub views: Vec<String>,
    pub first_frame: u32,
    pub last_frame: u32,
    pub files: Vec<RecordedFile>,
}

/// One recorded stream of one view.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RecordedFile {
    pub stream: String,
    pub view: Option<String>,
    pub file: String,
    pub messages: u64,
}

impl RecordingIndex {
    /// Reads `DIR/recording.json`.
    pub fn load(dir: &Path) -> anyhow::Result<RecordingIndex> {
        let path = dir.join("recording.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: not a recording folder (no readable recording.json)", dir.display()))?;
        let index: RecordingIndex =
            serde_json::from_str(&text).with_context(|| format!("{}: not a recording index", path.display()))?;
        if index.version != crowdtrack_shared::recording::VERSION {
            bail!(
                "{}: recording format version {}; this build reads version {}",
                path.display(),
                index.version,
                crowdtrack_shared::recording::VERSION
            );
        }
        Ok(index)
    }

    /// Whether the recording has `stream` for `view` (by name; `None` for streams not per view).
    pub fn has(&self, stream: StreamKind, view: Option<&str>) -> bool {
        self.files
            .iter()
            .any(|f| f.stream == stream.name() && f.view.as_deref() == view)
    }
}

/// One stream being recorded.
trait Tap {
    fn drain(&mut self) -> anyhow::Result<()>;
    fn finish(self: Box<Self>) -> anyhow::Result<RecordedFile>;
}

struct StreamTap<S: Stream> {
    inbox: Inbox<S>,
    writer: RecordingWriter,
    file: RecordedFile,
}

impl<S: Stream> Tap for StreamTap<S>
where
    S::Header: Plain,
    S::Record: Plain,
{
    fn drain(&mut self) -> anyhow::Result<()> {
        while let Some(msg) = self.inbox.receive()? {
            self.writer
                .write(bytes_of(std::slice::from_ref(msg.header())), bytes_of(msg.records()))?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> anyhow::Result<RecordedFile> {
        let StreamTap { writer, mut file, .. } = *self;
        file.messages = writer.finish()?;
        Ok(file)
    }
}

/// The [`Layout`] a recording of stream `S` has.
pub fn layout_of<S: Stream>() -> Layout {
    Layout {
        stream: S::KIND as u16,
        header_size: std::mem::size_of::<S::Header>() as u32,
        record_size: std::mem::size_of::<S::Record>() as u32,
    }
}

fn tap<S: Stream>(
    node: &Node<ipc::Service>,
    prefix: &RunPrefix,
    view: Option<(u16, &str)>,
    dir: &Path,
) -> anyhow::Result<Box<dyn Tap>>
where
    S::Header: Plain,
    S::Record: Plain,
{
    let file = file_name(S::KIND.name(), view.map(|v| v.1));
    Ok(Box::new(StreamTap::<S> {
        inbox: Inbox::open(node, prefix, view.map(|v| v.0))?,
        writer: RecordingWriter::create(&dir.join(&file), layout_of::<S>())?,
        file: RecordedFile {
            stream: S::KIND.name().into(),
            view: view.map(|v| v.1.to_string()),
            file,
            messages: 0,
        },
    }))
}

/// The streams `--record` accepts, by name (frames only when named).
pub fn parse_streams(list: &str) -> anyhow::Result<Vec<StreamKind>> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|name| {
            StreamKind::ALL
                .into_iter()
                .find(|k| k.name() == name && *k != StreamKind::Timing)
                .with_context(|| {
                    format!(
                        "--record: `{name}` is not a stream (frames, detections, confidence, particles, appearance, feedback, samples, tracks)"
                    )
                })
        })
        .collect()
}

/// Writes the chosen streams of a run while it plays.
pub struct Recorder {
    dir: PathBuf,
    taps: Vec<Box<dyn Tap>>,
    index: RecordingIndex,
}

impl Recorder {
    /// Subscribes to `streams` (every view's, for per-view streams) before any stage starts.
    pub fn new(
        node: &Node<ipc::Service>,
        prefix: &RunPrefix,
        streams: &[StreamKind],
        views: &[String],
        dir: &Path,
        index: RecordingIndex,
    ) -> anyhow::Result<Recorder> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut taps = Vec::new();
        for &kind in streams {
            let each: Vec<Option<(u16, &str)>> = if kind.per_view() {
                views
                    .iter()
                    .enumerate()
                    .map(|(i, v)| Some((i as u16, v.as_str())))
                    .collect()
            } else {
                vec![None]
            };
            for view in each {
                taps.push(match kind {
                    StreamKind::Frames => tap::<FramesStream>(node, prefix, view, dir)?,
                    StreamKind::Detections => tap::<DetectionsStream>(node, prefix, view, dir)?,
                    StreamKind::Confidence => tap::<ConfidenceStream>(node, prefix, view, dir)?,
                    StreamKind::Particles => tap::<ParticlesStream>(node, prefix, view, dir)?,
                    StreamKind::Feedback => tap::<FeedbackStream>(node, prefix, view, dir)?,
                    StreamKind::Appearance => tap::<AppearanceStream>(node, prefix, view, dir)?,
                    StreamKind::Samples => tap::<SamplesStream>(node, prefix, view, dir)?,
                    StreamKind::Tracks => tap::<TracksStream>(node, prefix, view, dir)?,
                    StreamKind::Timing => bail!("timing is not recorded"),
                });
            }
        }
        Ok(Recorder {
            dir: dir.to_path_buf(),
            taps,
            index,
        })
    }

    /// Writes every message that arrived since the last call.
    pub fn drain(&mut self) -> anyhow::Result<()> {
        self.taps.iter_mut().try_for_each(|t| t.drain())
    }

    /// Flushes the files and writes the index; the recording folder.
    pub fn finish(mut self) -> anyhow::Result<PathBuf> {
        self.drain()?;
        for t in self.taps {
            self.index.files.push(t.finish()?);
        }
        let path = self.dir.join("recording.json");
        std::fs::write(&path, serde_json::to_string_pretty(&self.index)?)
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(self.dir)
    }
}

/// Replaces the command of every stage whose declared outputs are all in `index` (for every
/// view of the run, if the stage runs per view) by the replayer; the names of the replaced.
pub fn replace_replayed(pipeline: &mut Pipeline, index: &RecordingIndex, dir: &Path, views: &[String]) -> Vec<String> {
    let mut replaced = Vec::new();
    for s in &mut pipeline.stages {
        if s.outputs.is_empty() {
            continue;
        }
        let covered = s.outputs.iter().all(|&k| {
            if s.per_view {
                views.iter().all(|v| index.has(k, Some(v)))
            } else {
                index.has(k, None)
            }
        });
        if covered {
            let streams: Vec<&str> = s.outputs.iter().map(|k| k.name()).collect();
            s.command = format!(
                "{{bin}} stage replay-recording {{common}} --recording {} --streams {}",
                shlex::try_quote(&dir.to_string_lossy())
                    .map_or_else(|_| dir.to_string_lossy().into_owned(), |q| q.into_owned()),
                streams.join(",")
            );
            replaced.push(format!("{} ({})", s.name, streams.join(", ")));
        }
    }
    replaced
}

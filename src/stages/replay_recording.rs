//! `crowdtrack stage replay-recording`: stands in for a stage by publishing its recorded
//! outputs (`crowdtrack run --record`) with their original frame numbers. It keeps in step with
//! the run by its view's frames (view 0 for stages not per view): when frame t arrives it sends
//! every recorded message of frame t or before, so downstream stages see the same inputs in the
//! same order as in the recorded run, and the launcher's window works as usual.

use std::path::{Path, PathBuf};

use anyhow::Context;
use crowdtrack_shared::messages::{FLAG_END_OF_STREAM, Plain, Stamps, StreamHeader, copy_from_bytes, monotonic_ns};
use crowdtrack_shared::recording::{Recording, file_name};
use crowdtrack_shared::transport::{
    Flow, FramesStream, Header, Outbox, StageArgs, StageError, StageRuntime, Stream, StreamKind,
};
use crowdtrack_shared::with_record_stream;

use crate::launcher::recording::{RecordingIndex, layout_of};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
    /// The recording folder (`DIR/recording` of a run with --record).
    #[arg(long, value_name = "DIR")]
    pub recording: PathBuf,
    /// The streams to replay, as the stage's `outputs` name them.
    #[arg(long, value_delimiter = ',', required = true)]
    pub streams: Vec<String>,
}

/// One recorded stream being replayed.
trait Player {
    /// Sends every recorded message of frame `frame` or before (end markers excepted); how many.
    fn send_through(&mut self, frame: u32, stamps: Stamps) -> Result<usize, StageError>;
    /// Sends what is left and the end marker after `last_frame`.
    fn send_end(&mut self, last_frame: u32) -> Result<(), StageError>;
    /// The last frame the recording has a message for.
    fn last_frame(&self) -> Option<u32>;
    fn path(&self) -> &Path;
}

struct StreamPlayer<S: Stream> {
    recording: Recording,
    next: usize,
    /// The last frame the recording has a message for (end marker aside).
    last_frame: Option<u32>,
    outbox: Outbox<S>,
}

impl<S: Stream> StreamPlayer<S>
where
    S::Header: Plain,
    S::Record: Plain,
{
    fn header(&self, i: usize) -> S::Header {
        let mut h = S::Header::default();
        copy_from_bytes(std::slice::from_mut(&mut h), self.recording.header(i));
        h
    }
}

impl<S: Stream> Player for StreamPlayer<S>
where
    S::Header: Plain,
    S::Record: Plain,
{
    fn send_through(&mut self, frame: u32, stamps: Stamps) -> Result<usize, StageError> {
        let mut sent = 0;
        while self.next < self.recording.messages.len() {
            let recorded = self.header(self.next);
            let h: StreamHeader = *recorded.stream();
            if h.frame > frame || h.flags & FLAG_END_OF_STREAM != 0 {
                break;
            }
            let bytes = self.recording.records(self.next);
            let count = self.recording.messages[self.next].count as usize;
            self.outbox.send(h.frame, count, stamps, |hdr, records| {
                *hdr = recorded;
                copy_from_bytes(records, bytes);
            })?;
            self.next += 1;
            sent += 1;
        }
        Ok(sent)
    }

    fn send_end(&mut self, last_frame: u32) -> Result<(), StageError> {
        self.send_through(u32::MAX, Stamps::default())?;
        self.outbox.send_end(last_frame)?;
        Ok(())
    }

    fn last_frame(&self) -> Option<u32> {
        self.last_frame
    }

    fn path(&self) -> &Path {
        &self.recording.path
    }
}

fn player<S: Stream>(rt: &StageRuntime, view: Option<u16>, path: &Path) -> anyhow::Result<Box<dyn Player>>
where
    S::Header: Plain,
    S::Record: Plain,
{
    let recording = Recording::open(path, layout_of::<S>(), S::KIND.name())?;
    let most = recording.messages.iter().map(|m| m.count as usize).max().unwrap_or(1);
    let mut player = StreamPlayer::<S> {
        recording,
        next: 0,
        last_frame: None,
        outbox: rt.outbox::<S>(view, most.max(1))?,
    };
    player.last_frame = (0..player.recording.messages.len())
        .rev()
        .map(|i| *player.header(i).stream())
        .find(|h| h.flags & FLAG_END_OF_STREAM == 0)
        .map(|h| h.frame);
    Ok(Box::new(player))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let index = RecordingIndex::load(&args.recording)?;
    let rt = StageRuntime::connect(&args.stage)?;
    let view = args.stage.view;
    let view_name = match view {
        Some(v) => Some(
            args.stage
                .views
                .get(v as usize)
                .with_context(|| format!("--view {v} is not in --views"))?
                .clone(),
        ),
        None => None,
    };
    let mut players = Vec::new();
    for name in &args.streams {
        let kind = StreamKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .with_context(|| format!("--streams: `{name}` is not a stream"))?;
        let stream_view = if kind.per_view() { view_name.as_deref() } else { None };
        anyhow::ensure!(
            index.has(kind, stream_view),
            "{}: no recording of {name}{}",
            args.recording.display(),
            stream_view.map(|v| format!(" for view {v}")).unwrap_or_default()
        );
        let path = args.recording.join(file_name(kind.name(), stream_view));
        let port_view = if kind.per_view() { view } else { None };
        players.push(with_record_stream!(
            kind,
            player(&rt, port_view, &path),
            anyhow::bail!("--streams: {name} cannot be replayed by a stage")
        )?);
    }
    // The clock: this view's frames, or the first view's for stages not per view.
    let frames = rt.inbox::<FramesStream>(Some(view.unwrap_or(0)))?;
    rt.ready()?;
    let mut handled = 0u64;
    let outcome = rt.run(&[frames.listener()], |_| {
        while let Some(msg) = frames.receive()? {
            let h = *msg.header();
            let frame = h.stream.frame;
            if msg.is_end() {
                for p in &mut players {
                    p.send_end(frame)?;
                }
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(Some(view.unwrap_or(0)), &msg)?;
            let stamps = Stamps::work_done(h.stream.stamps.source_ns, msg.received_ns, start);
            drop(msg);
            for p in &mut players {
                if p.send_through(frame, stamps)? == 0 && p.last_frame().is_none_or(|last| last < frame) {
                    return Err(StageError::stage(format!(
                        "{}: the recording ends before frame {frame} ({})",
                        p.path().display(),
                        p.last_frame()
                            .map_or("it holds no frames".into(), |l| format!("its last frame is {l}"))
                    )));
                }
            }
            rt.work(frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    rt.conclude(outcome, handled, frames.lost())
        .context("replay-recording stage")?;
    Ok(())
}

//! The stage runtime: what every stage process does around its algorithm. It joins the run's
//! services, reports ready, blocks on a WaitSet until input arrives (no busy polling), stops
//! cleanly on SIGTERM/SIGINT, notices dead peers and a vanished launcher, and sends timing
//! records (CLOCK_MONOTONIC) for the launcher's latency profile.

use std::path::PathBuf;
use std::time::Duration;

use iceoryx2::node::{DeadNodeView, NodeView};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use thiserror::Error;

use super::names::{RunPrefix, RunPrefixError, Side};
use super::ports::{Inbox, Outbox, Received, TransportError, open_node};
use super::streams::{Header, Stream, StreamKind, TimingStream};
use crate::messages::{Stamps, TimingKind, TimingRecord, monotonic_ns};

/// How long a send waits for a full receiver queue before reporting it as stalled.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(5);
/// How often a waiting stage checks on its peers and its launcher.
pub const TICK: Duration = Duration::from_millis(100);

/// The arguments the launcher gives every stage (its placeholders expand to these).
#[derive(clap::Args, Clone, Debug)]
pub struct StageArgs {
    /// The run's service prefix (`{prefix}`).
    #[arg(long)]
    pub prefix: String,
    /// This stage instance's index in the pipeline (`{stage_index}`).
    #[arg(long, default_value_t = 0)]
    pub stage_index: u32,
    /// This stage instance's name, for reports (`{stage}`).
    #[arg(long, default_value = "stage")]
    pub stage_name: String,
    /// The view index this instance serves, for per-view stages (`{view_index}`).
    #[arg(long)]
    pub view: Option<u16>,
    /// The sequence manifest (`{manifest}`).
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// The pipeline's views, by name, in index order (`{views}`).
    #[arg(long, value_delimiter = ',')]
    pub views: Vec<String>,
    /// Publish every output on the run's shadow services (`crowdtrack run --shadow` adds it to
    /// a shadow stage's `{common}`): the stage gets the pipeline's inputs, nothing reads its
    /// outputs but the launcher.
    #[arg(long)]
    pub shadow: bool,
}

/// Why a stage stopped with an error.
#[derive(Debug, Error)]
pub enum StageError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    Prefix(#[from] RunPrefixError),
    #[error("{0} peer process(es) of this run died")]
    PeerDied(u64),
    #[error("the launcher (pid {0}) is gone")]
    LauncherGone(i32),
    #[error("cannot wait for input: {0}")]
    Wait(String),
    #[error("{0}")]
    Stage(Box<dyn std::error::Error + Send + Sync>),
}

impl StageError {
    /// Wraps a stage's own error.
    pub fn stage(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> StageError {
        StageError::Stage(e.into())
    }
}

/// What woke the stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// Input arrived on the listener with this index.
    Input(usize),
    /// The periodic tick (after peer checks passed).
    Tick,
}

/// What the stage wants after handling a wake-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// All inputs ended and every output has sent its end marker.
    Finish,
}

/// Why [`StageRuntime::run`] returned normally.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    Finished,
    /// SIGTERM or SIGINT.
    Terminated,
}

/// Set (to the restart count) in the environment of a stage the launcher started again after
/// a crash: its inputs are running streams, so it counts gaps from the first message it gets.
pub const RESTARTED_ENV: &str = "CROWDTRACK_RESTARTED";

/// A connected stage.
pub struct StageRuntime {
    node: Node<ipc::Service>,
    prefix: RunPrefix,
    args: StageArgs,
    timing: Outbox<TimingStream>,
    launcher_pid: i32,
    restarted: bool,
}

impl StageRuntime {
    /// Joins the run named by `args.prefix` as a node named after the stage.
    pub fn connect(args: &StageArgs) -> Result<StageRuntime, StageError> {
        iceoryx2::prelude::set_log_level(LogLevel::Error);
        let prefix = RunPrefix::new(&args.prefix)?;
        let node_name = format!("{}#{}", args.stage_name, args.stage_index);
        let node = open_node(&prefix, &node_name)?;
        let timing = Outbox::<TimingStream>::open(&node, &prefix, None, 1, false, SEND_TIMEOUT)?;
        // SAFETY: getppid has no preconditions.
        let launcher_pid = unsafe { libc::getppid() };
        Ok(StageRuntime {
            node,
            prefix,
            args: args.clone(),
            timing,
            launcher_pid,
            restarted: std::env::var_os(RESTARTED_ENV).is_some(),
        })
    }

    pub fn args(&self) -> &StageArgs {
        &self.args
    }

    pub fn prefix(&self) -> &RunPrefix {
        &self.prefix
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// The view index of a per-view stage, or an error naming the missing `--view`.
    pub fn view(&self) -> Result<u16, StageError> {
        self.args
            .view
            .ok_or_else(|| StageError::stage("this stage runs per view: pass --view {view_index}"))
    }

    /// Opens an input.
    pub fn inbox<S: Stream>(&self, view: Option<u16>) -> Result<Inbox<S>, StageError> {
        let inbox = Inbox::open(&self.node, &self.prefix, view)?;
        Ok(if self.restarted { inbox.joined_late() } else { inbox })
    }

    /// Opens an output sized for `initial_len` records per message (it grows if needed); on the
    /// shadow services when the stage runs as a shadow.
    pub fn outbox<S: Stream>(&self, view: Option<u16>, initial_len: usize) -> Result<Outbox<S>, StageError> {
        let side = if self.args.shadow { Side::Shadow } else { Side::Main };
        Ok(Outbox::open_side(
            &self.node,
            &self.prefix,
            view,
            side,
            initial_len,
            true,
            SEND_TIMEOUT,
        )?)
    }

    fn record(&self, kind: TimingKind, rec: TimingRecord) -> Result<(), StageError> {
        let rec = TimingRecord {
            run: self.prefix.run_id(),
            stage: self.args.stage_index,
            kind: kind as u16,
            ..rec
        };
        self.timing.send(rec.frame, 1, Stamps::default(), |_, r| r[0] = rec)?;
        Ok(())
    }

    fn at(frame: u32, t0_ns: u64, t1_ns: u64) -> TimingRecord {
        TimingRecord {
            frame,
            view: u32::MAX,
            t0_ns,
            t1_ns,
            ..TimingRecord::default()
        }
    }

    /// Tells the launcher this stage is up. Open every port before calling it.
    pub fn ready(&self) -> Result<(), StageError> {
        let now = monotonic_ns();
        self.record(TimingKind::Ready, Self::at(0, now, now))
    }

    /// Reports work on `frame` from `start_ns` to `end_ns`.
    pub fn work(&self, frame: u32, start_ns: u64, end_ns: u64) -> Result<(), StageError> {
        self.record(TimingKind::Work, Self::at(frame, start_ns, end_ns))
    }

    /// Reports that a message of `stream` (view `view`) for `frame`, sent at `sent_ns`, was
    /// received at `received_ns`.
    pub fn edge(
        &self,
        stream: StreamKind,
        view: Option<u16>,
        frame: u32,
        sent_ns: u64,
        received_ns: u64,
    ) -> Result<(), StageError> {
        self.record(
            TimingKind::Edge,
            TimingRecord {
                stream: stream as u16,
                view: view.map_or(u32::MAX, u32::from),
                ..Self::at(frame, sent_ns, received_ns)
            },
        )
    }

    /// Records the edge a received message travelled: its stream, `view`, frame and send time
    /// from its header, and when it was taken off the queue.
    pub fn arrived<S: Stream>(&self, view: Option<u16>, msg: &Received<S>) -> Result<(), StageError> {
        let h = msg.header().stream();
        self.edge(S::KIND, view, h.frame, h.stamps.sent_ns, msg.received_ns)
    }

    /// Reports a clean finish: `frames` handled, `dropped` input messages lost.
    pub fn finish(&self, frames: u64, dropped: u64) -> Result<(), StageError> {
        let now = monotonic_ns();
        self.record(
            TimingKind::Finished,
            TimingRecord {
                value: frames,
                dropped,
                ..Self::at(0, now, now)
            },
        )
    }

    /// Reports a failure (best effort; the stage exits non-zero after it).
    pub fn fail(&self) {
        let now = monotonic_ns();
        let _ = self.record(TimingKind::Failed, Self::at(0, now, now));
    }

    /// Reports how [`Self::run`] ended: `Finished` (with frames handled and inputs lost) after a
    /// clean finish, nothing after SIGTERM/SIGINT, `Failed` after an error, which is returned
    /// prefixed with the stage's name.
    pub fn conclude(
        &self,
        outcome: Result<StopReason, StageError>,
        frames: u64,
        dropped: u64,
    ) -> Result<(), StageError> {
        match outcome {
            Ok(StopReason::Finished) => self.finish(frames, dropped),
            Ok(StopReason::Terminated) => Ok(()),
            Err(e) => {
                self.fail();
                Err(StageError::stage(format!("{}: {e}", self.args.stage_name)))
            }
        }
    }

    /// Blocks until input arrives on one of `listeners` or the tick passes, and calls
    /// `handler` for each; returns when it says [`Flow::Finish`], on SIGTERM/SIGINT, or with an
    /// error when a peer of this run died or the launcher is gone.
    pub fn run(
        &self,
        listeners: &[&Listener<ipc::Service>],
        mut handler: impl FnMut(Wake) -> Result<Flow, StageError>,
    ) -> Result<StopReason, StageError> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| StageError::Wait(format!("{e:?}")))?;
        let guards = listeners
            .iter()
            .map(|l| waitset.attach_notification(*l))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| StageError::Wait(format!("{e:?}")))?;
        let tick = waitset
            .attach_interval(TICK)
            .map_err(|e| StageError::Wait(format!("{e:?}")))?;
        // Input may have arrived before the WaitSet existed: look once before sleeping.
        for i in 0..listeners.len() {
            if handler(Wake::Input(i))? == Flow::Finish {
                return Ok(StopReason::Finished);
            }
        }
        loop {
            let mut outcome: Result<Option<StopReason>, StageError> = Ok(None);
            let result = waitset
                .wait_and_process_once(|id| {
                    outcome = (|| -> Result<Option<StopReason>, StageError> {
                        for (i, g) in guards.iter().enumerate() {
                            if id.has_event_from(g) {
                                let _ = listeners[i].try_wait(|_| {});
                                if handler(Wake::Input(i))? == Flow::Finish {
                                    return Ok(Some(StopReason::Finished));
                                }
                            }
                        }
                        if id.has_event_from(&tick) {
                            self.check_peers()?;
                            if handler(Wake::Tick)? == Flow::Finish {
                                return Ok(Some(StopReason::Finished));
                            }
                        }
                        Ok(None)
                    })();
                    if matches!(outcome, Ok(None)) {
                        CallbackProgression::Continue
                    } else {
                        CallbackProgression::Stop
                    }
                })
                .map_err(|e| StageError::Wait(format!("{e:?}")))?;
            if let Some(stop) = outcome? {
                return Ok(stop);
            }
            if matches!(
                result,
                WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt
            ) {
                return Ok(StopReason::Terminated);
            }
        }
    }

    fn check_peers(&self) -> Result<(), StageError> {
        // SAFETY: getppid has no preconditions.
        if unsafe { libc::getppid() } != self.launcher_pid {
            return Err(StageError::LauncherGone(self.launcher_pid));
        }
        // A node looks dead to iceoryx2 from the moment its owner starts removing it on a normal
        // exit (token gone, details not yet), so a node only counts as dead once its process is
        // gone too; iceoryx2's own `try_cleanup_dead_nodes` cannot tell the two apart and made
        // stages fail when a peer merely finished first. (Its `cleanups` count is also doubled.)
        // A node the launcher removed between the listing and the pid check (it does so before
        // reaping a stage it restarts) is not a death: candidates are listed again, and only
        // those still there count.
        let pid_of = |view: &DeadNodeView<ipc::Service>| view.id().pid::<ipc::Service>().map(|p| p.value()).ok();
        let mut exited = Vec::new();
        let _ = Node::<ipc::Service>::list(self.node.config(), |state| {
            if let NodeState::Dead(view) = state {
                let pid = pid_of(&view);
                if pid.is_none_or(|p| !process_exists(p)) {
                    exited.push(pid);
                }
            }
            CallbackProgression::Continue
        });
        let mut died = 0u64;
        if !exited.is_empty() {
            let _ = Node::<ipc::Service>::list(self.node.config(), |state| {
                if let NodeState::Dead(view) = state
                    && exited.contains(&pid_of(&view))
                {
                    died += 1;
                    let _ = view.blocking_remove_stale_resources(Duration::ZERO);
                }
                CallbackProgression::Continue
            });
        }
        if died > 0 {
            return Err(StageError::PeerDied(died));
        }
        Ok(())
    }
}

/// Whether a process with this pid exists (a zombie still does until it is reaped).
fn process_exists(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

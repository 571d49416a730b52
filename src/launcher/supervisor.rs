//! The stage processes: starting them, waiting until they are ready, judging their health
//! (a crash, a reported failure, an exit before finishing), answering for a crashed stage with
//! stand-in publishers and restarting it under its restart policy, and stopping them all.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use crowdtrack_shared::transport::{RunPrefix, StreamKind, remove_node_of};
use iceoryx2::prelude::*;

use super::children::{StageProcess, describe_exit, stop_all};
use super::collector::Collector;
use super::command_line::{Placeholders, expand_command};
use super::pipeline::Pipeline;
use super::progress::{Instance, Progress};
use super::restart::{RestartRecord, StandInPort, open_stand_in};
use super::setup::Setup;
use super::summary::stage_fault;

/// The run's stage processes and their restart bookkeeping.
pub(super) struct Supervisor<'a> {
    node: &'a Node<ipc::Service>,
    prefix: RunPrefix,
    views: Vec<String>,
    local_views: Vec<bool>,
    /// The run's output folder: stage logs go to its `logs/`.
    out: PathBuf,
    stall_timeout: Duration,
    ready_timeout: Duration,
    pub(super) processes: Vec<StageProcess>,
    /// Per instance, restarts used; every crash handled so far.
    restarts_used: Vec<u32>,
    pub(super) restarts: Vec<RestartRecord>,
    /// Publishers answering for crashed stages.
    stand_ins: Vec<StandInPort>,
    /// Per instance, when it reported failure without exiting (a restartable one is killed).
    failed_since: Vec<Option<Instant>>,
    /// Crashed instances to start again once the frames in flight are through, and since
    /// when restarted ones are awaited to report ready.
    respawn_due: Vec<(usize, String)>,
    pub(super) respawning_since: Option<Instant>,
}

impl<'a> Supervisor<'a> {
    /// No process started yet for the run `setup` describes.
    pub(super) fn new(node: &'a Node<ipc::Service>, setup: &Setup) -> Self {
        let n = setup.instances.len();
        Supervisor {
            node,
            prefix: setup.prefix.clone(),
            views: setup.views.clone(),
            local_views: setup.local_views.clone(),
            out: setup.opts.out.clone(),
            stall_timeout: Duration::from_secs_f64(setup.pipeline.stall_timeout_s),
            ready_timeout: Duration::from_secs_f64(setup.pipeline.ready_timeout_s),
            processes: Vec::new(),
            restarts_used: vec![0; n],
            restarts: Vec::new(),
            stand_ins: Vec::new(),
            failed_since: vec![None; n],
            respawn_due: Vec::new(),
            respawning_since: None,
        }
    }

    /// Starts every stage of `pipeline`, in pipeline order, its output logged to `DIR/logs`.
    pub(super) fn spawn_all(
        &mut self,
        pipeline: &Pipeline,
        sequence: &Path,
        progress: &Progress,
    ) -> anyhow::Result<()> {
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
                let inst = &progress.instances[index];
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
                        out: &self.out.to_string_lossy(),
                        pipeline_dir: &pipeline_dir.to_string_lossy(),
                        shadow: spec.shadow,
                    },
                )
                .map_err(|e| anyhow!("{}: stage `{}`: command: {e}", pipeline.path.display(), spec.name))?;
                let log = self.out.join("logs").join(format!("{}.log", inst.name));
                self.processes
                    .push(StageProcess::spawn(&inst.name, &argv, &log, spec.nice)?);
                index += 1;
            }
        }
        Ok(())
    }

    /// A stage that exited or failed before finishing, as an error naming it.
    pub(super) fn check_processes(
        &mut self,
        collector: &mut Collector<'_>,
        progress: &mut Progress,
    ) -> anyhow::Result<()> {
        self.check_restartable(collector, progress)?;
        // A stage's Finished record is sent before it exits: after seeing an exit, read the
        // records that may have arrived since the last drain before judging it. Stages that may
        // still be restarted are left unreaped: check_restartable reaps them.
        let mut exited = false;
        for (i, p) in self.processes.iter_mut().enumerate() {
            if !restartable(p, self.restarts_used[i], &progress.instances[i]) {
                exited |= p.poll().is_some();
            }
        }
        if exited {
            collector.drain(progress)?;
        }
        for (i, p) in self.processes.iter_mut().enumerate() {
            if let Some(status) = p.exit.filter(|_| !p.reported)
                && !(status.success() && progress.finished[i])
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
            if restartable(p, self.restarts_used[i], &progress.instances[i]) {
                // It reported failure and does not exit: killed, it goes the restart way.
                if progress.failed[i] && p.exit.is_none() {
                    let since = *self.failed_since[i].get_or_insert_with(Instant::now);
                    if since.elapsed() > Duration::from_secs(2) {
                        p.kill();
                    }
                }
                continue;
            }
            if progress.failed[i] && p.exit.is_none() {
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
    fn check_restartable(&mut self, collector: &mut Collector<'_>, progress: &mut Progress) -> anyhow::Result<()> {
        let exited: Vec<(usize, std::process::ExitStatus)> = (0..self.processes.len())
            .filter(|&i| self.may_restart(i, progress))
            .filter_map(|i| self.processes[i].peek_exit().map(|s| (i, s)))
            .collect();
        if exited.is_empty() {
            return Ok(());
        }
        // Its Finished record may have arrived since the last drain.
        collector.drain(progress)?;
        for (i, status) in exited {
            if status.success() && progress.finished[i] {
                // Done: reaped as any stage that finished.
                self.processes[i].poll();
            } else {
                self.stand_in_for(i, &status, collector, progress)?;
            }
        }
        Ok(())
    }

    /// Whether instance `i` is running and would be restarted if it crashed now.
    fn may_restart(&self, i: usize, progress: &Progress) -> bool {
        restartable(&self.processes[i], self.restarts_used[i], &progress.instances[i])
    }

    /// Handles the crash of restartable instance `i`: removes what its process left in shared
    /// memory before reaping it (so no peer sees a dead node), answers every frame it was given
    /// and did not finish with an empty message on each of its outputs, counts those frames as
    /// dropped by it, and schedules its restart (or, when its input has ended already, ends its
    /// outputs in its place).
    fn stand_in_for(
        &mut self,
        i: usize,
        status: &std::process::ExitStatus,
        collector: &mut Collector<'_>,
        progress: &mut Progress,
    ) -> anyhow::Result<()> {
        let exit = describe_exit(status);
        let inst = &progress.instances[i];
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
        let first = progress.first_frame;
        // The frames in flight it had not finished (older ones are finished, or skipped by a
        // stage that may skip frames).
        let lost: Vec<usize> = (progress.oldest..progress.next)
            .filter(|&f| !progress.done[f][i])
            .collect();
        for port in self.stand_ins.iter().filter(|s| s.instance == i) {
            // The simulator labels what it makes from frame t's tracks t + 1.
            let label = |f: usize| first + f as u32 + u32::from(port.kind == StreamKind::Samples);
            for &f in &lost {
                port.publisher
                    .answer_empty(label(f))
                    .with_context(|| format!("answering frame {} for stage `{}`", first + f as u32, inst.name))?;
            }
            if progress.end_sent {
                port.publisher.end(label(progress.done.len() - 1))?;
            }
        }
        for &f in &lost {
            progress.done[f][i] = true;
        }
        collector.latency.lost(i, lost.len() as u64);
        self.restarts_used[i] += 1;
        progress.failed[i] = false;
        self.failed_since[i] = None;
        let restarted = !progress.end_sent;
        if restarted {
            progress.ready[i] = false;
            self.respawn_due.push((i, exit.clone()));
        } else {
            progress.finished[i] = true;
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
            at_s: progress.started.elapsed().as_secs_f64(),
            frames_lost: lost.iter().map(|&f| first + f as u32).collect(),
            restarted,
        });
        Ok(())
    }

    /// Starts crashed instances again once no frame is in flight (so none of theirs arrives
    /// late), then holds publishing until they report ready. Whether publishing must wait.
    pub(super) fn restart_due(&mut self, in_flight: usize, progress: &Progress) -> anyhow::Result<bool> {
        if !self.respawn_due.is_empty() && in_flight == 0 {
            for (i, why) in std::mem::take(&mut self.respawn_due) {
                self.processes[i] = self.processes[i].respawn(&why, self.restarts_used[i])?;
            }
            self.respawning_since = Some(Instant::now());
        }
        if let Some(since) = self.respawning_since {
            if progress.ready.iter().all(|r| *r) {
                self.respawning_since = None;
            } else if since.elapsed() > self.ready_timeout {
                let missing = progress.not_ready();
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

    /// Waits until every instance reports ready, restarting those that crash while starting.
    pub(super) fn wait_ready(
        &mut self,
        timeout: Duration,
        collector: &mut Collector<'_>,
        progress: &mut Progress,
    ) -> anyhow::Result<()> {
        let waitset = collector.waitset()?;
        let _g1 = waitset
            .attach_notification(collector.timing_listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let start = Instant::now();
        loop {
            collector.drain(progress)?;
            self.check_processes(collector, progress)?;
            // A restartable stage that crashed while starting is started again.
            self.restart_due(0, progress)?;
            let missing = progress.not_ready();
            if missing.is_empty() {
                return Ok(());
            }
            if start.elapsed() > timeout {
                return Err(stage_fault(
                    missing.clone(),
                    format!(
                        "stage(s) {} did not report ready within {:.0} s (see {}/logs)",
                        missing.join(", "),
                        timeout.as_secs_f64(),
                        self.out.display()
                    ),
                ));
            }
            collector.wait(&waitset)?;
        }
    }

    /// Stops every stage (SIGTERM, then SIGKILL after `grace`) and removes what dead ones left
    /// behind (their nodes, ports and segments).
    pub(super) fn stop(&mut self, grace: Duration, failed: bool) {
        stop_all(&mut self.processes, grace, failed);
        self.node.try_cleanup_dead_nodes();
    }
}

/// Whether process `p` of `instance`, having used `used` restarts, is running and would be
/// restarted if it crashed now.
fn restartable(p: &StageProcess, used: u32, instance: &Instance) -> bool {
    p.exit.is_none() && !p.reported && used < instance.max_restarts
}

//! `crowdtrack run`: creates the run's services, starts the stages, plays the sequence into
//! shared memory, collects tracks and timing, and shuts everything down cleanly, also when a
//! stage dies or the user presses Ctrl-C. The parts: [`Setup`] resolves the request,
//! [`Supervisor`] owns the processes, [`Player`] the frames, [`Collector`] what comes back.

use std::time::Duration;

use anyhow::{Context, anyhow};
use crowdtrack_shared::transport::{open_node, remove_run_files, restrict_run_files};
use iceoryx2::prelude::*;

use super::collector::{Collector, Inboxes};
use super::latency::table;
use super::player::{Pace, Player};
use super::progress::Progress;
use super::services::create_services;
use super::setup::{RunOptions, Setup};
use super::shadow::{Outputs, compare, table as shadow_table};
use super::summary::{Interrupted, RunStatus, RunSummary, StageFault};
use super::supervisor::Supervisor;

/// Runs a pipeline to its end. Errors name the stage, file or field at fault; the run's
/// processes and shared memory are gone when this returns, whatever happened.
pub fn run(opts: &RunOptions) -> anyhow::Result<RunSummary> {
    iceoryx2::prelude::set_log_level(LogLevel::Error);
    let _cpu_awake = crate::cpu_latency::hold_if(opts.hold_cpu_awake);
    let mut setup = Setup::resolve(opts)?;
    let prefix = setup.prefix.clone();
    let result = (|| {
        let node = open_node(&prefix, "launcher")?;
        let services = create_services(&node, &prefix, &setup.pipeline, &setup.sizes, setup.instances.len())?;
        // iceoryx2 makes its management segment world-writable: every file of a run is the user's.
        restrict_run_files(&prefix).context("making the run's shared-memory files owner-only")?;
        let inboxes = Inboxes::open(&node, &prefix, setup.views.len())?;
        let collector = Collector::open(&inboxes, &node, &prefix, &setup)?;
        let supervisor = Supervisor::new(&node, &setup);
        let (first, frames) = (setup.manifest.first_frame, setup.manifest.num_frames() as usize);
        let progress = Progress::new(std::mem::take(&mut setup.instances), first, frames);
        let player = Player::open(&node, &setup)?;
        let mut r = Run {
            setup: &setup,
            collector,
            supervisor,
            player,
            progress,
        };
        let outcome = r.launch().and_then(|()| {
            r.player.play(
                Pace {
                    fps: opts.fps,
                    live: opts.live,
                },
                &mut r.supervisor,
                &mut r.collector,
                &mut r.progress,
            )
        });
        let summary = r.shutdown(outcome);
        drop((inboxes, services));
        summary
    })();
    let removed = remove_run_files(&prefix);
    let (mut summary, failure) = result?;
    summary.leftover_files_removed = removed;
    summary.replayed = setup.replayed.clone();
    summary.dead_runs_removed = setup.dead_runs_removed.clone();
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

/// A run under way: its request, and the parts that play, supervise and collect.
struct Run<'a> {
    setup: &'a Setup<'a>,
    collector: Collector<'a>,
    supervisor: Supervisor<'a>,
    player: Player<'a>,
    progress: Progress,
}

impl Run<'_> {
    /// Starts every stage and waits until all report ready.
    fn launch(&mut self) -> anyhow::Result<()> {
        let pipeline = &self.setup.pipeline;
        self.supervisor
            .spawn_all(pipeline, &self.setup.sequence, &self.progress)?;
        self.supervisor.wait_ready(
            Duration::from_secs_f64(pipeline.ready_timeout_s),
            &mut self.collector,
            &mut self.progress,
        )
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
        self.supervisor.stop(grace, outcome.is_err());
        let failure = outcome.err().map(|e| {
            if interrupted {
                anyhow!(
                    "interrupted: stopped {} stage(s) cleanly",
                    self.supervisor.processes.len()
                )
            } else {
                e
            }
        });
        let _ = self.collector.drain(&mut self.progress);
        let (tracks, per_view_detections, recording) = self.collector.write_outputs(&self.setup.opts.out)?;
        let wall = self.progress.started.elapsed().as_secs_f64();
        let latency = self.collector.latency.report(self.player.frames_published, wall);
        std::fs::write(
            self.setup.opts.out.join("latency.json"),
            serde_json::to_string_pretty(&latency)?,
        )?;
        std::fs::write(
            self.setup.opts.out.join("trace.json"),
            serde_json::to_string(&self.collector.latency.trace())?,
        )?;
        // Scores of a run cut short would compare the two sides on different frames.
        let shadow = self.collector.shadow.as_ref().filter(|_| failure.is_none()).map(|sh| {
            compare(
                &sh.role,
                &sh.spec,
                &latency,
                &self.setup.manifest,
                &self.setup.views,
                Outputs {
                    detections: &self.collector.detection_rows,
                    tracks: &self.collector.track_rows,
                    view_tracks: &sh.view_tracks[0],
                },
                Outputs {
                    detections: &sh.detection_rows,
                    tracks: &sh.track_rows,
                    view_tracks: &sh.view_tracks[1],
                },
            )
        });
        if !self.setup.opts.json {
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
            frames_tracked: self.collector.frames_tracked,
            prefix: self.setup.prefix.to_string(),
            views: self.setup.views.clone(),
            frames: self.setup.manifest.num_frames() as u64,
            track_rows: self.collector.track_rows.len(),
            tracks,
            per_view_detections,
            latency,
            leftover_files_removed: 0,
            dead_runs_removed: Vec::new(),
            recording,
            replayed: Vec::new(),
            shadow,
            unusable_frames: std::mem::take(&mut self.player.unusable),
            skipped_frames: std::mem::take(&mut self.progress.skipped),
            restarts: std::mem::take(&mut self.supervisor.restarts),
            bridge: None,
        };
        Ok((summary, failure))
    }
}

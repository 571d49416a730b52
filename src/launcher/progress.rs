//! The run's stage instances and what each has reported so far: ready, finished or failed, and
//! per frame which instances are done with it. The collector writes it from the stages' timing
//! records; the supervisor and the player read it to judge health and to pace frames.

use std::time::Instant;

use crowdtrack_shared::transport::{Side, StreamKind};

/// One process of the pipeline: a stage, or a per-view stage for one view.
pub(super) struct Instance {
    pub(super) name: String,
    pub(super) view: Option<usize>,
    /// Whether its Work records gate frame completion (stages that may skip frames do not).
    pub(super) gates: bool,
    /// Restarts allowed after a crash (0: a crash fails the run).
    pub(super) max_restarts: u32,
    /// Its declared output streams, and their side: where the launcher answers for it.
    pub(super) outputs: Vec<StreamKind>,
    pub(super) side: Side,
}

/// What every instance has reported, and how far the frames have got.
pub(super) struct Progress {
    pub(super) instances: Vec<Instance>,
    /// The sequence's first frame number: frame indices count from it.
    pub(super) first_frame: u32,
    pub(super) ready: Vec<bool>,
    pub(super) finished: Vec<bool>,
    pub(super) failed: Vec<bool>,
    /// Per frame (from the first), which instances reported work on it.
    pub(super) done: Vec<Vec<bool>>,
    /// Frames published or skipped so far (the next frame's index), and whether the frames'
    /// end-of-stream went out.
    pub(super) next: usize,
    pub(super) end_sent: bool,
    /// The oldest frame not finished by every stage (frames before it are finished).
    pub(super) oldest: usize,
    /// Frames skipped in a live run (never published).
    pub(super) skipped: Vec<u32>,
    /// When playing started: the clock of pacing, restarts and the run's wall time.
    pub(super) started: Instant,
}

impl Progress {
    /// Nothing reported yet by any of `instances`, for a sequence of `frames` frames.
    pub(super) fn new(instances: Vec<Instance>, first_frame: u32, frames: usize) -> Self {
        let n = instances.len();
        Progress {
            instances,
            first_frame,
            ready: vec![false; n],
            finished: vec![false; n],
            failed: vec![false; n],
            done: vec![vec![false; n]; frames],
            next: 0,
            end_sent: false,
            oldest: 0,
            skipped: Vec::new(),
            started: Instant::now(),
        }
    }

    /// Whether every gating instance is done with frame `index`.
    pub(super) fn frame_complete(&self, index: usize) -> bool {
        self.done[index]
            .iter()
            .zip(&self.instances)
            .all(|(d, inst)| *d || !inst.gates)
    }

    /// Marks frame `index` (by the frame number `frame` the stages reported) done by `stage`.
    pub(super) fn work_done(&mut self, stage: usize, frame: u32) {
        if let Some(row) = frame
            .checked_sub(self.first_frame)
            .and_then(|i| self.done.get_mut(i as usize))
        {
            row[stage] = true;
        }
    }

    /// Skips frame `index` (never published): every stage counts as done with it.
    pub(super) fn skip(&mut self, index: usize) {
        self.skipped.push(self.first_frame + index as u32);
        self.done[index].iter_mut().for_each(|d| *d = true);
    }

    /// The instances that have not reported ready.
    pub(super) fn not_ready(&self) -> Vec<String> {
        self.instances
            .iter()
            .zip(&self.ready)
            .filter(|(_, r)| !**r)
            .map(|(i, _)| i.name.clone())
            .collect()
    }
}

//! The global tracker of the seed paper's Sec. III.C, one frame at a time: every view's
//! particle sets and the simulator's samples in; every pedestrian's ground position, the
//! feedback for each view's trackers and the fused tracks' boxes in each view out. [`Fuser`]
//! holds the state and runs a frame's steps in order; the steps live with what they work on.

use crowdtrack_shared::geometry::TsaiCamera;

use crate::config::{Correspondence, FuserConfig};
use crate::frame::{FrameContext, ViewTracks};
use crate::identity::pedestrian::Pedestrian;
use crate::identity::roster::Roster;
use crate::placement::Placer;
use crate::projection::Projections;
use crate::view::ViewGeometry;

pub use crate::frame::{FrameSamples, ViewParticles};
pub use crate::identity::events::{EventKind, IdentityEvent};
pub use crate::output::{FrameOutput, Link, ViewBox};
pub use crate::stats::{FrameStats, RunStats};

/// The global tracker.
pub struct Fuser {
    config: FuserConfig,
    views: Vec<ViewGeometry>,
    /// This frame's view tracks.
    tracks: ViewTracks,
    /// The global pedestrians and the view tracks' links to them.
    roster: Roster,
    /// The simulator's samples of this frame and the placement's buffers.
    placer: Placer,
    /// Every pedestrian's place in every view this frame.
    projections: Projections,
    totals: RunStats,
    out: FrameOutput,
    /// The frame fused last, for the time between frames.
    last_frame: Option<u32>,
}

impl Fuser {
    /// A fuser over these cameras (view index = position in the list).
    pub fn new(config: FuserConfig, cameras: Vec<TsaiCamera>) -> Fuser {
        let n = cameras.len();
        let projections = Projections::new(&cameras);
        let placer = Placer::new(&config);
        Fuser {
            config,
            views: cameras.into_iter().map(ViewGeometry::new).collect(),
            tracks: ViewTracks::default(),
            roster: Roster::new(n),
            placer,
            projections,
            totals: RunStats::default(),
            out: FrameOutput {
                feedback: vec![Vec::new(); n],
                boxes: vec![Vec::new(); n],
                ..FrameOutput::default()
            },
            last_frame: None,
        }
    }

    pub fn config(&self) -> &FuserConfig {
        &self.config
    }

    pub fn views(&self) -> &[ViewGeometry] {
        &self.views
    }

    /// The live pedestrians, by id.
    pub fn pedestrians(&self) -> &[Pedestrian] {
        &self.roster.pedestrians
    }

    /// What the last [`Self::step`] produced.
    pub fn last_output(&self) -> &FrameOutput {
        &self.out
    }

    /// Totals of every frame so far.
    pub fn totals(&self) -> &RunStats {
        &self.totals
    }

    /// Fuses frame `frame` (frame numbers of the sequence, increasing: the time between two
    /// fused frames is their difference over the configuration's `fps`, so skipped frames
    /// count): `views[v]` holds view v's particle sets (Eq. 5 weights as shares of their
    /// maximum), `samples` the simulator's possible positions for this frame.
    ///
    /// The paper's procedure, with the identities it leaves out: every view track's principal
    /// axes on the ground; which pedestrian each track shows; every supported pedestrian placed
    /// (Eqs. 10-13); identities kept (births, merges, re-identification, ends); each G projected
    /// into every view; the tracks, the trackers' feedback and the boxes reported.
    pub fn step(&mut self, frame: u32, views: &[ViewParticles], samples: FrameSamples) -> &FrameOutput {
        assert_eq!(views.len(), self.views.len(), "one particle message per view");
        let mut stats = FrameStats::default();
        self.out.events.clear();
        self.placer.take_samples(samples);
        // Every view track's feet and its particles' principal axes on the ground.
        self.tracks
            .observe(&self.views, &self.config, &mut self.roster.links, views);
        self.tracks.count(&mut stats);
        // The time since the previous fused frame (one frame's for the first).
        let dt_s = match self.last_frame {
            Some(last) => self.config.elapsed_s(last, frame),
            None => 1.0 / self.config.fps,
        };
        self.last_frame = Some(frame);
        let ctx = self.tracks.context(frame, dt_s, &self.config, &self.views, views);
        let events = &mut self.out.events;
        self.roster.correspond(&ctx, &mut stats, events);
        // Eqs. 10-13 for every pedestrian a view track supports.
        self.roster.place_supported(&ctx, &mut self.placer, &mut stats);
        keep_identities(&ctx, &mut self.roster, &mut self.placer, &mut stats, events);
        // Every G back in every view: for the ghost check, the feedback and the boxes.
        self.projections.project_all(&ctx, &self.roster);
        self.roster.judge_clutter_and_ghosts(&ctx, &self.projections);
        self.out.report(&ctx, &self.roster, &self.projections, &mut stats);
        self.out.stats = stats;
        self.totals.frames += 1;
        self.totals.totals.add(&stats);
        &self.out
    }
}

/// The identity steps after placement: with automatic correspondence, pedestrians start (or
/// return), merge, learn what they look like and are re-identified; then those no view
/// supported coast, and those unsupported too long end.
fn keep_identities(
    ctx: &FrameContext,
    roster: &mut Roster,
    placer: &mut Placer,
    stats: &mut FrameStats,
    events: &mut Vec<IdentityEvent>,
) {
    if ctx.config.correspondence == Correspondence::Automatic {
        roster.births(ctx, placer, stats, events);
        roster.merge_twins(ctx, placer, stats, events);
        roster.learn_appearance(ctx);
        if ctx.config.reid {
            roster.reidentify(ctx, stats, events);
        }
    }
    roster.retire(ctx, placer, stats, events);
}

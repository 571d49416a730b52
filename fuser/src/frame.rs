//! One frame as the fuser's steps see it: its inputs (every view's particle sets, the
//! simulator's samples), the view tracks observed in them, and the context every step reads.

use crowdtrack_shared::geometry::GroundPoint;
use crowdtrack_shared::messages::{Appearance, GroundSample, Particle, weighted_foot};

use crate::config::FuserConfig;
use crate::identity::links::LinkTable;
use crate::intersection::AxisSet;
use crate::stats::FrameStats;
use crate::view::ViewGeometry;

/// One view's particle sets of a frame: trackers of `per_tracker` consecutive particles, and
/// the colour signatures its tracker sent (of some of those trackers; none without pixels).
#[derive(Clone, Copy, Debug)]
pub struct ViewParticles<'a> {
    pub particles: &'a [Particle],
    pub per_tracker: usize,
    pub signatures: &'a [Appearance],
}

/// The simulator's samples of a frame: pedestrians of `per_pedestrian` consecutive samples.
#[derive(Clone, Copy, Debug)]
pub struct FrameSamples<'a> {
    pub samples: &'a [GroundSample],
    pub per_pedestrian: usize,
}

impl FrameSamples<'_> {
    /// No samples (no simulator, or the first frame).
    pub const NONE: FrameSamples<'static> = FrameSamples {
        samples: &[],
        per_pedestrian: 0,
    };
}

/// One view track seen this frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observation {
    pub view: usize,
    pub track_id: u32,
    /// Its particles: `views[view].particles[start..start + len]`.
    pub start: usize,
    pub len: usize,
    pub box_w: f32,
    pub box_h: f32,
    /// Seconds since its tracker last had a detection (the tracker sends the frames since).
    pub missed_s: f64,
    /// Its colour signature this frame: `views[view].signatures[i]`.
    pub signature: Option<usize>,
    /// The weighted mean of its particles' feet, on the ground.
    pub foot: Option<GroundPoint>,
    /// Unit direction of its principal axis on the ground at the foot (towards the camera or
    /// away: the sign does not matter).
    pub along: [f64; 2],
    /// How far along the axis its foot may be off: the ground length of `foot_uncertainty`
    /// box heights at the foot (metres).
    pub along_m: f64,
}

impl Observation {
    /// How far ground point `p` is from where this track puts its person, in units of the
    /// gate: the offset across the track's principal axis over `gate` metres, and the offset
    /// along it over the larger of `gate` and the ground length of the feet's uncertainty
    /// there (a far view's foot pixel spans metres of depth, its axis still points at the
    /// person). `None` without feet on the ground.
    pub fn gated_distance(&self, p: &GroundPoint, gate: f64) -> Option<f64> {
        let f = self.foot?;
        let (dx, dy) = (p.x - f.x, p.y - f.y);
        let along = dx * self.along[0] + dy * self.along[1];
        let across = dx * self.along[1] - dy * self.along[0];
        Some(((across / gate).powi(2) + (along / gate.max(self.along_m)).powi(2)).sqrt())
    }
}

/// This frame's view tracks: one observation per tracker of every view, and its particles'
/// principal axes on the ground (for Eq. 10). Buffers are reused from frame to frame.
#[derive(Debug, Default)]
pub(crate) struct ViewTracks {
    pub observations: Vec<Observation>,
    /// Per observation: its particles' principal axes and weights.
    pub axes: Vec<AxisSet>,
}

impl ViewTracks {
    /// This frame's view tracks: their particles' axes and feet on the ground (`views`: the
    /// cameras, `inputs`: their particle sets). Every track is recorded in `links`, which
    /// forgets the tracks no view reports any more.
    pub fn observe(
        &mut self,
        views: &[ViewGeometry],
        config: &FuserConfig,
        links: &mut LinkTable,
        inputs: &[ViewParticles],
    ) {
        self.observations.clear();
        links.begin_frame();
        for (v, input) in inputs.iter().enumerate() {
            let per = input.per_tracker.max(1);
            for (c, chunk) in input.particles.chunks(per).enumerate() {
                let (fx, fy) = weighted_foot(chunk);
                let index = self.observations.len();
                let view = &views[v];
                let foot = view.foot(fx, fy).filter(|g| g.x.is_finite() && g.y.is_finite());
                let box_h = chunk[0].box_h as f64;
                // The axis direction and the ground length of the foot's vertical uncertainty.
                let (along, along_m) = match (foot, view.foot(fx, fy + 1.0)) {
                    (Some(a), Some(b)) if b.distance(&a) > 0.0 => {
                        let d = b.distance(&a);
                        (
                            [(b.x - a.x) / d, (b.y - a.y) / d],
                            d * config.foot_uncertainty * box_h.max(1.0),
                        )
                    }
                    _ => ([1.0, 0.0], 0.0),
                };
                let track_id = chunk[0].track_id;
                let signature = input.signatures.iter().position(|a| a.track_id == track_id);
                self.observations.push(Observation {
                    view: v,
                    track_id,
                    start: c * per,
                    len: chunk.len(),
                    box_w: chunk[0].box_w,
                    box_h: chunk[0].box_h,
                    missed_s: chunk[0].missed as f64 / config.fps,
                    signature,
                    foot,
                    along,
                    along_m,
                });
                if self.axes.len() <= index {
                    self.axes.push(AxisSet::default());
                }
                self.axes[index].fill(&views[v], chunk);
                let link = links.observe(v, track_id, index);
                if let Some(i) = signature {
                    link.appearance
                        .add(&input.signatures[i].signature, config.signature_horizon);
                }
            }
        }
        links.end_frame_observations();
    }

    /// Counts this frame's view tracks and those that came with a colour signature.
    pub fn count(&self, stats: &mut FrameStats) {
        stats.view_tracks = self.observations.len() as u64;
        stats.signatures = self.observations.iter().filter(|o| o.signature.is_some()).count() as u64;
    }

    /// What a frame's steps read, for frame `frame` of these view tracks, `dt_s` seconds after
    /// the previous fused frame.
    pub fn context<'a>(
        &'a self,
        frame: u32,
        dt_s: f64,
        config: &'a FuserConfig,
        views: &'a [ViewGeometry],
        input: &'a [ViewParticles<'a>],
    ) -> FrameContext<'a> {
        FrameContext {
            frame,
            dt_s,
            config,
            views,
            input,
            observations: &self.observations,
            axes: &self.axes,
        }
    }
}

/// What every step of a frame reads and none changes: the frame, the configuration, the
/// cameras, their particle sets and the view tracks observed in them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrameContext<'a> {
    pub frame: u32,
    /// Seconds since the previous fused frame (one frame's time for the first): skipped or
    /// missing frames count.
    pub dt_s: f64,
    pub config: &'a FuserConfig,
    /// Every view's camera (view index = position).
    pub views: &'a [ViewGeometry],
    /// Every view's particle sets and signatures this frame.
    pub input: &'a [ViewParticles<'a>],
    pub observations: &'a [Observation],
    /// Per observation: its particles' principal axes.
    pub axes: &'a [AxisSet],
}

impl FrameContext<'_> {
    /// Whether observation `o` is evidence this frame: its tracker had a detection recently
    /// (at most `support_missed_s` ago).
    pub fn usable(&self, o: usize) -> bool {
        self.observations[o].missed_s <= self.config.support_missed_s
    }

    /// Seconds from frame `since` to this frame.
    pub fn since(&self, since: u32) -> f64 {
        self.config.elapsed_s(since, self.frame)
    }
}

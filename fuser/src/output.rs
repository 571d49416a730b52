//! What one frame reports: every pedestrian's track, the feedback for each view's trackers,
//! the boxes per view, which view tracks supported whom, the identity decisions and the counts.

use crowdtrack_shared::geometry::BBox;
use crowdtrack_shared::messages::{Feedback, Track};

use crate::config::Correspondence;
use crate::frame::FrameContext;
use crate::identity::events::IdentityEvent;
use crate::identity::roster::Roster;
use crate::placement::Placement;
use crate::projection::{Projection, Projections};
use crate::stats::FrameStats;

/// A fused track's box in one view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewBox {
    pub id: u32,
    pub bbox: BBox,
}

/// What one frame produced; valid until the next call.
#[derive(Clone, Debug, Default)]
pub struct FrameOutput {
    /// Every reported pedestrian, by id: global id, position (m), velocity (m/s).
    pub tracks: Vec<Track>,
    /// Per view: the fused position of each linked track's pedestrian, for that track.
    pub feedback: Vec<Vec<Feedback>>,
    /// Per view: the reported pedestrians' boxes that fall in the image.
    pub boxes: Vec<Vec<ViewBox>>,
    /// Which view tracks supported which pedestrian this frame.
    pub links: Vec<Link>,
    /// Identity decisions taken this frame, in order.
    pub events: Vec<IdentityEvent>,
    pub stats: FrameStats,
}

/// View `view`'s track `track_id` supported pedestrian `pedestrian` this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Link {
    pub pedestrian: u32,
    pub view: u16,
    pub track_id: u32,
}

impl FrameOutput {
    /// Tracks, feedback and boxes of the reported pedestrians.
    pub(crate) fn report(
        &mut self,
        ctx: &FrameContext,
        roster: &Roster,
        projections: &Projections,
        stats: &mut FrameStats,
    ) {
        let nv = ctx.views.len();
        self.tracks.clear();
        for f in &mut self.feedback {
            f.clear();
        }
        for b in &mut self.boxes {
            b.clear();
        }
        self.links.clear();
        for (k, p) in roster.pedestrians.iter().enumerate() {
            let coasting = roster.placed[k].is_none();
            // Linked trackers get the fused position whether or not it is reported.
            for v in 0..nv {
                if let Some(Projection {
                    foot,
                    linked: Some((track_id, o)),
                    ..
                }) = projections.all[k * nv + v]
                    && !coasting
                {
                    self.feedback[v].push(Feedback {
                        track_id,
                        _reserved: 0,
                        u: foot[0],
                        v: foot[1],
                        x: p.position.x,
                        y: p.position.y,
                    });
                    if ctx.usable(o) {
                        self.links.push(Link {
                            pedestrian: p.id,
                            view: v as u16,
                            track_id,
                        });
                    }
                }
            }
            if coasting && ctx.since(p.last_seen) > ctx.config.report_unsupported_s {
                continue;
            }
            if p.ghost >= ctx.config.ghost_threshold {
                stats.ghosts += 1;
                continue;
            }
            let c = ctx.config;
            let automatic = c.correspondence == Correspondence::Automatic;
            if automatic && c.static_s > 0.0 && !p.moved && ctx.since(p.born) >= c.static_s {
                stats.static_clutter += 1;
                continue;
            }
            if !ctx.config.in_area(&p.position) {
                stats.outside_area += 1;
                continue;
            }
            match roster.placed[k] {
                Some(Placement::Axes) => stats.by_axes += 1,
                Some(Placement::OneView) => stats.one_view += 1,
                Some(Placement::ParallelFallback) => stats.parallel_fallback += 1,
                None => stats.coasting += 1,
            }
            stats.reported += 1;
            self.tracks.push(Track {
                id: p.id,
                _reserved: 0,
                x: p.position.x,
                y: p.position.y,
                vx: p.velocity[0],
                vy: p.velocity[1],
            });
            for v in 0..nv {
                if let Some(pr) = projections.all[k * nv + v] {
                    self.boxes[v].push(ViewBox {
                        id: p.id,
                        bbox: pr.bbox,
                    });
                }
            }
        }
    }
}

//! Automatic correspondence: tracked pedestrians that are likely not people and are not
//! reported. Static clutter never moved from where it was born; a ghost stands where more
//! views should see it than do (a false track of one view).

use crowdtrack_shared::geometry::BBox;

use super::roster::Roster;
use crate::config::{Correspondence, FuserConfig, kept_share};
use crate::frame::FrameContext;
use crate::projection::Projections;

impl Roster {
    /// Automatic correspondence: whether each pedestrian has moved from its birth point and,
    /// with [`FuserConfig::ghost_check`], how much it looks like a ghost; the report leaves out
    /// static clutter and ghosts.
    pub fn judge_clutter_and_ghosts(&mut self, ctx: &FrameContext, projections: &Projections) {
        if ctx.config.correspondence == Correspondence::Automatic {
            self.track_movement(ctx.config);
            if ctx.config.ghost_check {
                self.judge_ghosts(ctx, projections);
            }
        }
    }

    /// Marks the pedestrians that have gone farther than `static_radius_m` from where they
    /// were born (the others may be static clutter, see [`FuserConfig::static_s`]).
    fn track_movement(&mut self, config: &FuserConfig) {
        let r = config.static_radius_m;
        for p in &mut self.pedestrians {
            p.moved |= p.position.distance(&p.anchor) > r;
        }
    }

    /// Automatic correspondence: a pedestrian standing where more views should see it than do
    /// (its box wholly in their images, nobody nearer their cameras covering it, and none of
    /// their tracks near it) is a ghost, a false track of one view, and is not reported while
    /// the evidence lasts.
    fn judge_ghosts(&mut self, ctx: &FrameContext, projections: &Projections) {
        let nv = ctx.views.len();
        let c = ctx.config;
        // The share of the old average this frame keeps, over the time since the last one.
        let memory = kept_share(ctx.dt_s, c.ghost_memory_s);
        for k in 0..self.pedestrians.len() {
            if self.placed[k].is_none() {
                continue;
            }
            let id = self.pedestrians[k].id;
            let position = self.pedestrians[k].position;
            let mut supporting = 0u32;
            let mut unexplained = 0u32;
            for v in 0..nv {
                let supported = self
                    .links
                    .view(v)
                    .iter()
                    .any(|l| l.pedestrian == Some(id) && l.near() && l.observation.is_some_and(|o| ctx.usable(o)));
                if supported {
                    supporting += 1;
                    continue;
                }
                let Some(me) = projections.all[k * nv + v] else {
                    continue;
                };
                let (w, h) = (
                    ctx.views[v].camera().width() as f64,
                    ctx.views[v].camera().height() as f64,
                );
                let b = me.bbox;
                if b.x < 0.0 || b.y < 0.0 || b.x + b.w > w || b.y + b.h > h {
                    continue;
                }
                let tracked_here = ctx
                    .observations
                    .iter()
                    .any(|o| o.view == v && o.gated_distance(&position, c.link_gate_m).is_some_and(|d| d <= 1.0));
                if tracked_here {
                    continue;
                }
                let covered = (0..self.pedestrians.len()).any(|j| {
                    j != k
                        && projections.all[j * nv + v].is_some_and(|other| {
                            other.depth < me.depth && overlap_share(&b, &other.bbox) >= c.ghost_cover
                        })
                });
                if !covered {
                    unexplained += 1;
                }
            }
            let evidence = unexplained >= 2 && unexplained > supporting;
            let p = &mut self.pedestrians[k];
            p.ghost = memory * p.ghost + (1.0 - memory) * if evidence { 1.0 } else { 0.0 };
        }
    }
}

/// The share of box `a` that box `b` covers.
fn overlap_share(a: &BBox, b: &BBox) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    if w <= 0.0 || h <= 0.0 || a.w * a.h <= 0.0 {
        0.0
    } else {
        w * h / (a.w * a.h)
    }
}

//! Which pedestrian each view track shows. With annotations a track's id is its pedestrian's;
//! automatically, links are kept while their tracks stay near their pedestrians and free tracks
//! are linked to pedestrians without a track in their view, nearest pairs first.

use crowdtrack_shared::geometry::GroundPoint;

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::config::Correspondence;
use crate::frame::FrameContext;
use crate::stats::FrameStats;

impl Roster {
    /// Links this frame's view tracks to pedestrians as the configuration's correspondence
    /// says.
    pub fn correspond(&mut self, ctx: &FrameContext, stats: &mut FrameStats, events: &mut Vec<IdentityEvent>) {
        match ctx.config.correspondence {
            Correspondence::Annotations => self.link_by_id(ctx, stats, events),
            Correspondence::Automatic => self.link_by_distance(ctx, stats, events),
        }
    }

    /// Annotations: a track's id is its pedestrian's.
    fn link_by_id(&mut self, ctx: &FrameContext, stats: &mut FrameStats, events: &mut Vec<IdentityEvent>) {
        let frame = ctx.frame;
        for v in 0..self.links.views() {
            for l in self.links.view_mut(v) {
                l.pedestrian = Some(l.track_id);
                l.far_s = None;
            }
        }
        for o in 0..ctx.observations.len() {
            let ob = ctx.observations[o];
            if self.pedestrian_index(ob.track_id).is_none() {
                let at = ob.foot.unwrap_or(GroundPoint::new(0.0, 0.0));
                self.add_pedestrian(ob.track_id, frame, at);
                stats.births += 1;
                events.push(IdentityEvent::new(
                    EventKind::Birth,
                    ob.track_id,
                    Some(ob.view),
                    Some(ob.track_id),
                ));
            }
        }
    }

    /// Automatic: keep links whose tracks stay near their pedestrians, then link free tracks
    /// to pedestrians without a track in that view, nearest pairs first, within the gate.
    fn link_by_distance(&mut self, ctx: &FrameContext, stats: &mut FrameStats, events: &mut Vec<IdentityEvent>) {
        let frame = ctx.frame;
        let c = ctx.config;
        let n = self.pedestrians.len();
        for v in 0..self.links.views() {
            self.linked_in_view.clear();
            self.linked_in_view.resize(n, false);
            for l in self.links.view_mut(v) {
                let Some(id) = l.pedestrian else { continue };
                let Ok(k) = self.pedestrians.binary_search_by_key(&id, |p| p.id) else {
                    l.previous = l.pedestrian.take();
                    continue;
                };
                let predicted = self.pedestrians[k].predicted(frame, c.fps);
                // A coasting track keeps its link as it is: it is no evidence either way.
                let coasting = l.observation.is_some_and(|o| !ctx.usable(o));
                let near = l
                    .observation
                    .and_then(|o| ctx.observations[o].gated_distance(&predicted, c.keep_gate_m))
                    .is_some_and(|d| d <= 1.0);
                if near {
                    l.far_s = None;
                } else if !coasting {
                    // Far from the first such frame on: its time counts from there.
                    let far_s = l.far_s.map_or(0.0, |s| s + ctx.dt_s);
                    l.far_s = Some(far_s);
                    if far_s >= c.break_s {
                        l.previous = l.pedestrian.take();
                        l.far_s = None;
                        l.unlinked_since = None;
                        stats.link_breaks += 1;
                        events.push(IdentityEvent::new(EventKind::Break, id, Some(v), Some(l.track_id)));
                        continue;
                    }
                }
                self.linked_in_view[k] = true;
            }
            self.candidates.clear();
            for (t, l) in self.links.view(v).iter().enumerate() {
                if l.pedestrian.is_some() {
                    continue;
                }
                let Some(o) = l.observation.filter(|&o| ctx.usable(o)) else {
                    continue;
                };
                for (k, p) in self.pedestrians.iter().enumerate() {
                    if self.linked_in_view[k] {
                        continue;
                    }
                    // A prediction further ahead, or of a pedestrian nobody has seen for a
                    // while, may be farther off.
                    let gate = c.link_gate_at(c.elapsed_s(p.last_seen, p.frame), c.elapsed_s(p.frame, frame));
                    let d = ctx.observations[o].gated_distance(&p.predicted(frame, c.fps), gate);
                    if let Some(d) = d.filter(|d| *d <= 1.0) {
                        self.candidates.push((d, t, k));
                    }
                }
            }
            self.candidates
                .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
            for &(_, t, k) in &self.candidates {
                let id = self.pedestrians[k].id;
                let l = &mut self.links.view_mut(v)[t];
                if l.pedestrian.is_some() || self.linked_in_view[k] {
                    continue;
                }
                if l.previous.is_some_and(|p| p != id) {
                    stats.relinks += 1;
                }
                l.pedestrian = Some(id);
                l.previous = Some(id);
                l.far_s = None;
                l.unlinked_since = None;
                let track_id = l.track_id;
                self.linked_in_view[k] = true;
                events.push(IdentityEvent::new(EventKind::Link, id, Some(v), Some(track_id)));
            }
        }
    }
}

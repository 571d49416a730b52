//! Automatic correspondence: new pedestrians. A view track no pedestrian takes for a moment
//! starts one, with the other views' free tracks standing there; someone lost there not long
//! ago comes back with their id instead.

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::frame::FrameContext;
use crate::placement::Placer;
use crate::stats::FrameStats;

impl Roster {
    /// Automatic: tracks no pedestrian took for `birth_s` seconds (from their first frame
    /// unlinked) start pedestrians, with the other views' free tracks at the same place.
    pub fn births(
        &mut self,
        ctx: &FrameContext,
        placer: &mut Placer,
        stats: &mut FrameStats,
        events: &mut Vec<IdentityEvent>,
    ) {
        let frame = ctx.frame;
        for v in 0..self.links.views() {
            for l in self.links.view_mut(v) {
                if l.pedestrian.is_none() {
                    l.unlinked_since.get_or_insert(frame);
                }
            }
        }
        for v in 0..self.links.views() {
            let mut t = 0;
            while t < self.links.view(v).len() {
                let l = self.links.view(v)[t];
                t += 1;
                let (None, Some(o)) = (l.pedestrian, l.observation) else {
                    continue;
                };
                if !ctx.usable(o) {
                    continue;
                }
                let Some(foot) = ctx.observations[o].foot else {
                    continue;
                };
                let unlinked_s = l.unlinked_since.map_or(0.0, |since| ctx.since(since));
                if unlinked_s < ctx.config.birth_s || !ctx.config.in_area(&foot) {
                    continue;
                }
                let ob = ctx.observations[o];
                // The other views' free tracks standing there.
                placer.group.clear();
                placer.group.push(o);
                self.pending_links.clear();
                for w in 0..self.links.views() {
                    if w == v {
                        continue;
                    }
                    let nearest = self
                        .links
                        .view(w)
                        .iter()
                        .enumerate()
                        .filter(|(_, m)| m.pedestrian.is_none() && m.observation.is_some_and(|o| ctx.usable(o)))
                        .filter_map(|(i, m)| {
                            let d = ctx.observations[m.observation?].gated_distance(&foot, ctx.config.link_gate_m)?;
                            (d <= 1.0).then_some((d, i, m.observation?))
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    if let Some((_, i, mo)) = nearest {
                        self.pending_links.push((w, i));
                        placer.group.push(mo);
                    }
                }
                let crowded = self.pedestrians.iter().any(|p| {
                    let at = if p.frame == frame {
                        p.position
                    } else {
                        p.predicted(frame, ctx.config.fps)
                    };
                    ob.gated_distance(&at, ctx.config.birth_clearance_m)
                        .is_some_and(|d| d < 1.0)
                });
                if crowded {
                    continue;
                }
                // Next to a pedestrian this view already tracks, a lone track is more often a
                // second track of that person than a new person: another view must agree.
                let beside_tracked = placer.group.len() < 2
                    && self.pedestrians.iter().any(|p| {
                        p.position.distance(&foot) < ctx.config.crowd_radius_m
                            && self
                                .links
                                .view(v)
                                .iter()
                                .any(|m| m.pedestrian == Some(p.id) && m.observation.is_some_and(|o| ctx.usable(o)))
                    });
                if beside_tracked {
                    continue;
                }
                // Someone lost here not long ago comes back with their id.
                let returning = self
                    .lost
                    .iter()
                    .enumerate()
                    .filter(|(_, q)| ctx.since(q.frame) <= ctx.config.return_s)
                    .filter(|(_, q)| {
                        !ctx.config.reid || !q.moved || q.appearance.observations < ctx.config.reid_min_observations
                    })
                    .filter_map(|(i, q)| {
                        let gate = ctx.config.lost_gate_m(ctx.since(q.last_seen), ctx.config.return_gate_m);
                        let d = ob.gated_distance(&q.position, gate)?;
                        (d <= 1.0).then_some((d, i))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                    .map(|(_, i)| self.lost.remove(i));
                let id = returning.as_ref().map_or(self.next_id, |q| q.id);
                let k = self.add_pedestrian(id, frame, foot);
                let kind = if let Some(q) = returning {
                    let p = &mut self.pedestrians[k];
                    p.born = q.born;
                    p.anchor = q.anchor;
                    p.moved = q.moved;
                    p.appearance = q.appearance;
                    stats.returns += 1;
                    EventKind::Return
                } else {
                    stats.births += 1;
                    EventKind::Birth
                };
                self.placed.insert(k, None);
                self.links.view_mut(v)[t - 1].pedestrian = Some(id);
                self.links.view_mut(v)[t - 1].previous = Some(id);
                self.links.view_mut(v)[t - 1].unlinked_since = None;
                events.push(IdentityEvent::new(kind, id, Some(v), Some(l.track_id)));
                for &(w, i) in &self.pending_links {
                    let m = &mut self.links.view_mut(w)[i];
                    if m.previous.is_some_and(|p| p != id) {
                        stats.relinks += 1;
                    }
                    m.pedestrian = Some(id);
                    m.previous = Some(id);
                    m.unlinked_since = None;
                    let track_id = m.track_id;
                    events.push(IdentityEvent::new(EventKind::Link, id, Some(w), Some(track_id)));
                }
                self.place(ctx, k, placer, stats);
            }
        }
    }
}

//! Automatic correspondence: two pedestrians found to be one person (their tracks were linked
//! apart, in views that do not overlap) merge into the older.

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::frame::FrameContext;
use crate::placement::Placer;
use crate::stats::FrameStats;

impl Roster {
    /// Two supported pedestrians whose views do not overlap and who stand within
    /// `merge_gate_m` of each other for `merge_s` seconds in a row are one person whose
    /// tracks were linked apart (born in different frames, or a gate missed): the younger's
    /// tracks join the older, which is placed again from all of them; the younger ends.
    pub fn merge_twins(
        &mut self,
        ctx: &FrameContext,
        placer: &mut Placer,
        stats: &mut FrameStats,
        events: &mut Vec<IdentityEvent>,
    ) {
        let gate = ctx.config.merge_gate_m;
        let n = self.pedestrians.len();
        self.view_sets.clear();
        self.view_sets.resize(n, 0);
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                if let (Some(id), Some(o)) = (l.pedestrian, l.observation)
                    && l.near()
                    && ctx.usable(o)
                    && let Some(k) = self.pedestrian_index(id)
                {
                    self.view_sets[k] |= 1 << v.min(63);
                }
            }
        }
        for a in 0..n {
            if self.placed[a].is_none() {
                continue;
            }
            let pa = &self.pedestrians[a];
            let nearest = (0..n)
                .filter(|&b| b != a && self.placed[b].is_some() && self.view_sets[a] & self.view_sets[b] == 0)
                .map(|b| (self.pedestrians[b].position.distance(&pa.position), b))
                .filter(|(d, _)| *d <= gate)
                .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let twin = nearest.map(|(_, b)| self.pedestrians[b].id);
            let p = &mut self.pedestrians[a];
            // Together from the first frame they are on: its time counts from there.
            p.twin = match (twin, p.twin) {
                (Some(t), Some((u, together_s))) if t == u => Some((t, together_s + ctx.dt_s)),
                (Some(t), _) => Some((t, 0.0)),
                (None, _) => None,
            };
        }
        let mut a = 0;
        while a < self.pedestrians.len() {
            let Some((twin, together_s)) = self.pedestrians[a].twin else {
                a += 1;
                continue;
            };
            let Some(b) = self.pedestrian_index(twin) else {
                self.pedestrians[a].twin = None;
                a += 1;
                continue;
            };
            let mutual = self.pedestrians[b]
                .twin
                .is_some_and(|(t, _)| t == self.pedestrians[a].id);
            if together_s < ctx.config.merge_s || !mutual {
                a += 1;
                continue;
            }
            // The older (born first, then lower id) keeps its id.
            let (pa, pb) = (&self.pedestrians[a], &self.pedestrians[b]);
            let (keep, drop) = if (pa.born, pa.id) <= (pb.born, pb.id) {
                (a, b)
            } else {
                (b, a)
            };
            let (keep_id, drop_id) = (self.pedestrians[keep].id, self.pedestrians[drop].id);
            let dropped = self.pedestrians[drop].appearance;
            self.pedestrians[keep].appearance.absorb(&dropped);
            self.links.merge(drop_id, keep_id);
            self.pedestrians[keep].twin = None;
            self.pedestrians.remove(drop);
            self.placed.remove(drop);
            self.view_sets.remove(drop);
            stats.merges += 1;
            stats.ends += 1;
            events.push(IdentityEvent {
                other: Some(keep_id),
                ..IdentityEvent::new(EventKind::Merge, drop_id, None, None)
            });
            let keep = self.pedestrian_index(keep_id).expect("the kept pedestrian");
            // Place it again from every track it now has.
            placer.group.clear();
            for v in 0..self.links.views() {
                for l in self.links.view(v) {
                    if let (Some(id), Some(o)) = (l.pedestrian, l.observation)
                        && l.near()
                        && id == keep_id
                        && ctx.usable(o)
                    {
                        placer.group.push(o);
                    }
                }
            }
            self.place(ctx, keep, placer, stats);
            a = 0;
        }
    }
}

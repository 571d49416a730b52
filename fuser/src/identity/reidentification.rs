//! Automatic correspondence: re-identification by colour signature. Pedestrians learn what
//! they look like from their tracks' signatures; a young one that looks like one that ended
//! (and was born where that one could have walked to) takes its id.

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::frame::FrameContext;
use crate::stats::FrameStats;

impl Roster {
    /// Each pedestrian learns the colour signatures its linked tracks sent this frame (tracks
    /// that support it and stay near it).
    pub fn learn_appearance(&mut self, ctx: &FrameContext) {
        let horizon = ctx.config.signature_horizon;
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                let (Some(id), Some(o)) = (l.pedestrian, l.observation) else {
                    continue;
                };
                if !l.near() || !ctx.usable(o) {
                    continue;
                }
                let ob = &ctx.observations[o];
                if let (Some(i), Ok(k)) = (ob.signature, self.pedestrians.binary_search_by_key(&id, |p| p.id)) {
                    self.pedestrians[k]
                        .appearance
                        .add(&ctx.input[ob.view].signatures[i].signature, horizon);
                }
            }
        }
    }

    /// A pedestrian born not long ago who looks like one that ended (clearly more than like
    /// any other that ended) and was born where that one could have walked to, is that one
    /// back: it takes the old id, birth and history.
    pub fn reidentify(&mut self, ctx: &FrameContext, stats: &mut FrameStats, events: &mut Vec<IdentityEvent>) {
        let c = ctx.config;
        let mut k = 0;
        while k < self.pedestrians.len() {
            let p = &self.pedestrians[k];
            if p.recognised
                || ctx.since(p.born) > c.reid_window_s
                || p.appearance.observations < c.reid_min_observations
            {
                k += 1;
                continue;
            }
            let (mut best, mut second) = (None::<(f64, usize)>, 0.0f64);
            for (i, q) in self.lost.iter().enumerate() {
                let gone = q.last_seen;
                if gone >= p.born {
                    continue;
                }
                let reach = c.return_gate_m + c.reid_speed_mps * c.elapsed_s(gone, p.born);
                if q.position.distance(&p.anchor) > reach {
                    continue;
                }
                let Some(s) = p.appearance.similarity(&q.appearance, c.reid_min_observations) else {
                    continue;
                };
                let s = s as f64;
                match best {
                    Some((b, _)) if s <= b => second = second.max(s),
                    _ => {
                        second = second.max(best.map_or(0.0, |b| b.0));
                        best = Some((s, i));
                    }
                }
            }
            let Some((_, i)) = best.filter(|&(s, _)| s >= c.reid_similarity && s - second >= c.reid_margin) else {
                k += 1;
                continue;
            };
            let q = self.lost.remove(i);
            let mut p = self.pedestrians.remove(k);
            let placed = self.placed.remove(k);
            // Its own birth, anchor and movement stay: whether it is static clutter is a
            // question about this presence.
            let young = p.id;
            p.id = q.id;
            p.recognised = true;
            p.appearance.absorb(&q.appearance);
            let at = self.pedestrians.partition_point(|x| x.id < q.id);
            self.pedestrians.insert(at, p);
            self.placed.insert(at, placed);
            self.links.merge(young, q.id);
            stats.reidentified += 1;
            events.push(IdentityEvent {
                other: Some(young),
                ..IdentityEvent::new(EventKind::Reidentify, q.id, None, None)
            });
            // The list changed order: look again from the start (each is renamed once).
            k = 0;
        }
    }
}

//! The end of pedestrians: those no view supported this frame coast on their velocity, and
//! those unsupported for too long end (remembered a while, for returns and re-identification).

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::frame::FrameContext;
use crate::placement::Placer;
use crate::stats::FrameStats;

impl Roster {
    /// Pedestrians no view supported coast on their velocity; those unsupported too long end.
    /// With `coast_on_simulator`, they move to the simulator's prediction where it has one.
    pub fn retire(
        &mut self,
        ctx: &FrameContext,
        placer: &Placer,
        stats: &mut FrameStats,
        events: &mut Vec<IdentityEvent>,
    ) {
        let frame = ctx.frame;
        let c = ctx.config;
        let memory_s = if c.reid {
            c.return_s.max(c.reid_memory_s)
        } else {
            c.return_s
        };
        self.lost.retain(|p| ctx.since(p.frame) <= memory_s);
        let mut k = 0;
        while k < self.pedestrians.len() {
            if self.placed[k].is_some() {
                k += 1;
                continue;
            }
            let p = &mut self.pedestrians[k];
            let dt = c.elapsed_s(p.frame, frame);
            p.position = match c.coast_on_simulator.then(|| placer.sample_mean(p.id)).flatten() {
                Some(at) => {
                    stats.simulator_coasts += 1;
                    at
                }
                None => p.predicted(frame, c.fps),
            };
            p.frame = frame;
            p.velocity = p.velocity.map(|v| v * c.lost_velocity_decay_per_s.powf(dt));
            if ctx.since(p.last_seen) > c.end_s {
                let id = p.id;
                let gone = self.pedestrians.remove(k);
                if memory_s > 0.0 {
                    self.lost.push(gone);
                }
                self.placed.remove(k);
                self.links.forget(id);
                stats.ends += 1;
                events.push(IdentityEvent::new(EventKind::End, id, None, None));
            } else {
                k += 1;
            }
        }
    }
}

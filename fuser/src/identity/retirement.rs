//! The end of pedestrians: those no view supported this frame coast on their velocity, and
//! those unsupported for too long end (remembered a while, for returns and re-identification).

use super::events::{EventKind, IdentityEvent};
use super::roster::Roster;
use crate::frame::FrameContext;
use crate::stats::FrameStats;

impl Roster {
    /// Pedestrians no view supported coast on their velocity; those unsupported too long end.
    pub fn retire(&mut self, ctx: &FrameContext, stats: &mut FrameStats, events: &mut Vec<IdentityEvent>) {
        let frame = ctx.frame;
        let memory = if ctx.config.reid {
            ctx.config.return_frames.max(ctx.config.reid_memory_frames)
        } else {
            ctx.config.return_frames
        };
        self.lost.retain(|p| frame.saturating_sub(p.frame) <= memory);
        let mut k = 0;
        while k < self.pedestrians.len() {
            if self.placed[k].is_some() {
                k += 1;
                continue;
            }
            let p = &mut self.pedestrians[k];
            p.position = p.predicted(frame);
            p.frame = frame;
            p.unsupported += 1;
            p.velocity = p.velocity.map(|v| v * ctx.config.lost_velocity_decay);
            if p.unsupported > ctx.config.end_frames {
                let id = p.id;
                let gone = self.pedestrians.remove(k);
                if memory > 0 {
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

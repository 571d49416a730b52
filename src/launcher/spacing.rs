//! Even spacing of the frames a live run plays. A pipeline with several frames in flight
//! finishes them in bursts, and a player that admits a frame whenever there is room then plays
//! neighbouring frames in pairs with long gaps between (measured in docs/frame-rates.md: steps
//! of 1/7 s and 0.6-0.9 s in turn, 16 MOTA points worse than even steps). This admits a frame
//! only once the pipeline's recent time per finished frame has passed since the last one.

use std::collections::VecDeque;

/// Weight of the newest interval in the running mean of intervals between finished frames.
const SMOOTHING: f64 = 0.2;
/// Share of that mean a new frame must wait after the last admitted one (below 1, so that a
/// pipeline keeping up with the camera is never held back by its own jitter).
const SHARE: f64 = 0.9;

/// The times live frames were admitted and finished, in seconds since the run started.
#[derive(Debug, Default)]
pub(super) struct LiveSpacing {
    /// Indices of admitted frames not yet finished, oldest first.
    in_flight: VecDeque<usize>,
    last_admitted_s: Option<f64>,
    last_finished_s: Option<f64>,
    /// Running mean of the time between two finished frames.
    interval_s: Option<f64>,
}

impl LiveSpacing {
    /// Frame `index` was published at `now_s`.
    pub(super) fn admitted(&mut self, index: usize, now_s: f64) {
        self.in_flight.push_back(index);
        self.last_admitted_s = Some(now_s);
    }

    /// Every frame before `oldest` is finished at `now_s` (skipped frames were never admitted and
    /// do not count).
    pub(super) fn finished_before(&mut self, oldest: usize, now_s: f64) {
        while self.in_flight.front().is_some_and(|&i| i < oldest) {
            self.in_flight.pop_front();
            if let Some(last) = self.last_finished_s {
                let dt = now_s - last;
                self.interval_s = Some(match self.interval_s {
                    Some(m) => m + SMOOTHING * (dt - m),
                    None => dt,
                });
            }
            self.last_finished_s = Some(now_s);
        }
    }

    /// Whether a frame may be admitted at `now_s`: always until two frames have finished.
    pub(super) fn spaced(&self, now_s: f64) -> bool {
        match (self.last_admitted_s, self.interval_s) {
            (Some(last), Some(interval)) => now_s - last >= SHARE * interval,
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_finishing_in_pairs_are_admitted_one_mean_interval_apart() {
        let mut s = LiveSpacing::default();
        assert!(s.spaced(0.0), "nothing known yet");
        // A pipeline finishing two frames at once every 0.5 s: one every 0.25 s on average.
        let mut index = 0;
        for k in 0..20 {
            let t = 0.5 * k as f64;
            for _ in 0..2 {
                s.admitted(index, t);
                index += 1;
            }
            s.finished_before(index, t + 0.5);
        }
        let interval = s.interval_s.unwrap();
        assert!((0.15..0.35).contains(&interval), "{interval}");
        s.admitted(index, 20.0);
        assert!(!s.spaced(20.0 + 0.5 * interval), "the next frame waits");
        assert!(s.spaced(20.0 + interval), "and is admitted one interval on");
    }

    #[test]
    fn skipped_frames_do_not_count_as_finished() {
        let mut s = LiveSpacing::default();
        s.admitted(0, 0.0);
        s.finished_before(1, 1.0);
        s.admitted(5, 1.0);
        // Frames 1-4 were skipped: oldest passes them, and only frame 5 finishes.
        s.finished_before(6, 2.0);
        assert_eq!(s.interval_s, Some(1.0));
        assert!(s.in_flight.is_empty());
    }
}

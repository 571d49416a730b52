//! How far ahead the stage predicts. It receives the fused tracks of frame t and publishes
//! samples for the frame the fuser fuses next. Offline that is frame t + 1, one frame (1 / fps)
//! on. In a live run frames may be skipped and the next one is not known in advance, so the
//! stage assumes the gap between the last two fused frames it saw repeats, up to a limit.

/// The longest horizon (seconds): `max_horizon_s`, but never under one frame, so a slow
/// sequence still predicts its next frame.
pub fn longest_s(fps: f64, max_horizon_s: f64) -> f64 {
    max_horizon_s.max(1.0 / fps)
}

/// The horizon (seconds) for a gap of `frames` frames: frames / fps (at least one frame), at
/// most [`longest_s`].
pub fn for_gap_s(frames: u32, fps: f64, max_horizon_s: f64) -> f64 {
    (frames.max(1) as f64 / fps).min(longest_s(fps, max_horizon_s))
}

/// Chooses each frame's horizon from the frame numbers the stage has seen.
#[derive(Clone, Copy, Debug)]
pub struct HorizonClock {
    fps: f64,
    max_horizon_s: f64,
    last_frame: Option<u32>,
}

impl HorizonClock {
    /// A clock for a sequence at `fps` frames per second.
    pub fn new(fps: f64, max_horizon_s: f64) -> HorizonClock {
        HorizonClock {
            fps,
            max_horizon_s,
            last_frame: None,
        }
    }

    /// The horizon (seconds) to predict over from `frame`: the gap since the previous frame
    /// seen, one frame for the first (or for a frame number that did not grow).
    pub fn next(&mut self, frame: u32) -> f64 {
        let gap = self.last_frame.filter(|&l| frame > l).map_or(1, |l| frame - l);
        self.last_frame = Some(frame);
        for_gap_s(gap, self.fps, self.max_horizon_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_frames_predict_one_frame_and_gaps_repeat_up_to_the_limit() {
        let mut clock = HorizonClock::new(7.0, 1.0);
        assert_eq!(clock.next(10), 1.0 / 7.0);
        assert_eq!(clock.next(11), 1.0 / 7.0);
        // Two frames skipped: the next gap is assumed the same, three frames.
        assert_eq!(clock.next(14), 3.0 / 7.0);
        // Ten frames (1.43 s) are clamped to the limit.
        assert_eq!(clock.next(24), 1.0);
        assert_eq!(clock.next(25), 1.0 / 7.0);
        // A frame number that went back (a restart) counts as one frame.
        assert_eq!(clock.next(3), 1.0 / 7.0);
        // The same time at another rate: one frame at 2.33 frames/s is three at 7.
        let mut slow = HorizonClock::new(7.0 / 3.0, 1.0);
        slow.next(1);
        assert!((slow.next(2) - 3.0 / 7.0).abs() < 1e-12);
        assert_eq!(slow.next(5), 1.0);
    }

    #[test]
    fn the_limit_never_cuts_below_one_frame() {
        assert_eq!(for_gap_s(1, 0.5, 1.0), 2.0);
        assert_eq!(for_gap_s(3, 0.5, 1.0), 2.0);
        assert_eq!(for_gap_s(0, 7.0, 1.0), 1.0 / 7.0);
    }
}

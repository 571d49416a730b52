//! The sequence's time base: how frame numbers become seconds. Every motion, noise, gate and
//! timing parameter of the tracker is a time quantity; the time between two steps is the
//! frame-number difference over the frame rate, so skipped or missing frames count.

use thiserror::Error;

/// A frame rate the tracker cannot work with.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
#[error("frame rate {0} is not in (0, 1000] frames per second")]
pub struct FrameRateError(pub f64);

/// Frames per second of the sequence a tracker sees (the manifest's `fps`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeBase {
    fps: f64,
}

/// Time comparisons allow this share of a frame: a limit on a frame boundary includes that
/// frame whatever the rounding of `frames / fps` (limits are f32).
const FRAME_TOLERANCE: f64 = 1e-3;

impl TimeBase {
    /// The time base of a sequence recorded at `fps` frames per second.
    pub fn new(fps: f64) -> Result<TimeBase, FrameRateError> {
        if fps.is_finite() && fps > 0.0 && fps <= 1000.0 {
            Ok(TimeBase { fps })
        } else {
            Err(FrameRateError(fps))
        }
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Seconds spanned by `frames` frame intervals.
    pub fn seconds(&self, frames: u32) -> f32 {
        (frames as f64 / self.fps) as f32
    }

    /// Whether `frames` frame intervals last at most `limit_s` seconds.
    pub fn within(&self, frames: u32, limit_s: f32) -> bool {
        frames as f64 <= limit_s as f64 * self.fps + FRAME_TOLERANCE
    }

    /// Whether `frames` frame intervals last at least `limit_s` seconds.
    pub fn at_least(&self, frames: u32, limit_s: f32) -> bool {
        frames as f64 >= limit_s as f64 * self.fps - FRAME_TOLERANCE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_become_seconds_and_limits_on_a_frame_boundary_include_it() {
        let t = TimeBase::new(7.0).unwrap();
        assert!((t.seconds(3) - 3.0 / 7.0).abs() < 1e-7);
        // 1.5 s at 7 frames/s: 10 frames are within, 11 are not.
        assert!(t.within(10, 1.5) && !t.within(11, 1.5));
        // 0.4 s is exactly one frame at 2.5 frames/s, whatever the rounding of 0.4.
        let slow = TimeBase::new(2.5).unwrap();
        assert!(slow.at_least(1, 0.4) && slow.within(1, 0.4) && !slow.at_least(0, 0.4));
        for bad in [0.0, -7.0, f64::NAN, f64::INFINITY, 5000.0] {
            assert!(TimeBase::new(bad).is_err(), "{bad}");
        }
        assert_eq!(
            TimeBase::new(0.0).unwrap_err().to_string(),
            "frame rate 0 is not in (0, 1000] frames per second"
        );
    }
}

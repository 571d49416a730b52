//! Fixed-layout records that travel as payload slices.

#[cfg(feature = "transport")]
use iceoryx2::prelude::ZeroCopySend;

/// One detected person in a view: image box (pixels, top-left corner) and detector score.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Detection"))]
pub struct Detection {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
    /// The detector's score (SVM margin for HOG).
    pub score: f32,
    /// An id when the detections are replayed from annotations, else -1.
    pub id: i32,
}

/// One cell of a confidence map: the detector's score near the target scale, in [0, 1].
pub type ConfidenceCell = f32;

/// One particle of one tracker: the tracker's box size and the particle's state in the image
/// (position of the box's foot point and velocity, pixels and pixels per second: a rate that
/// means the same at any frame rate) and weight.
/// The weight is the particle's Eq. 5 weight as a share of Eq. 5's maximum (beta + gamma +
/// eta), in [0, 1], so a fuser can tell a confident view from an unsure one.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Particle"))]
pub struct Particle {
    /// The tracker's id in its view (the annotated id when trackers start from annotations).
    pub track_id: u32,
    pub box_w: f32,
    pub box_h: f32,
    pub x: f32,
    pub y: f32,
    pub u: f32,
    pub v: f32,
    pub weight: f32,
    /// Frames since the tracker last had a detection associated (0: this frame), counted by
    /// frame number, so frames skipped in between count; divided by the sequence's frame rate
    /// it is the time the tracker has coasted on its motion model, which is not evidence that
    /// the person is still there.
    pub missed: u32,
}

/// The weighted mean foot point `(x, y)` of one tracker's particles, pixels: its estimate,
/// as the tracker reports it. Non-finite and negative weights count as 0; with no positive
/// weight, the plain mean.
pub fn weighted_foot(particles: &[Particle]) -> (f64, f64) {
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for p in particles {
        let w = if p.weight.is_finite() {
            p.weight.max(0.0) as f64
        } else {
            0.0
        };
        sw += w;
        sx += w * p.x as f64;
        sy += w * p.y as f64;
    }
    if sw > 0.0 {
        (sx / sw, sy / sw)
    } else {
        let n = particles.len().max(1) as f64;
        (
            particles.iter().map(|p| p.x as f64).sum::<f64>() / n,
            particles.iter().map(|p| p.y as f64).sum::<f64>() / n,
        )
    }
}

/// One view track's colour signature this frame ([`crate::appearance`]), sent only when the
/// tracker had a detection for it and no nearer person covered it: what the fuser re-identifies
/// people by.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Appearance"))]
pub struct Appearance {
    /// The tracker's id in its view, as in its [`Particle`]s.
    pub track_id: u32,
    pub _reserved: u32,
    pub signature: crate::appearance::Signature,
}

impl Default for Appearance {
    fn default() -> Self {
        Appearance {
            track_id: 0,
            _reserved: 0,
            signature: [0.0; crate::appearance::SIGNATURE_BINS],
        }
    }
}

/// One possible next position of one pedestrian on the ground plane (metres).
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::GroundSample"))]
pub struct GroundSample {
    pub pedestrian_id: u32,
    pub _reserved: u32,
    pub x: f64,
    pub y: f64,
}

/// A pedestrian's fused ground-plane position (metres) and velocity (metres per second).
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Track"))]
pub struct Track {
    pub id: u32,
    pub _reserved: u32,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// The fused position of one pedestrian projected into one view: where that view's tracker
/// `track_id` (the view's own id, linked to the pedestrian) should pull its particles (foot
/// point, pixels), and the ground position it came from.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Feedback"))]
pub struct Feedback {
    pub track_id: u32,
    pub _reserved: u32,
    pub u: f64,
    pub v: f64,
    pub x: f64,
    pub y: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f32, y: f32, weight: f32) -> Particle {
        Particle {
            x,
            y,
            weight,
            ..Particle::default()
        }
    }

    #[test]
    fn the_foot_is_the_weighted_mean_and_bad_weights_count_as_zero() {
        let (x, y) = weighted_foot(&[at(0.0, 0.0, 1.0), at(4.0, 8.0, 3.0), at(100.0, 100.0, f32::NAN)]);
        assert_eq!((x, y), (3.0, 6.0));
        let (x, y) = weighted_foot(&[at(2.0, 2.0, 0.0), at(4.0, 6.0, -1.0)]);
        assert_eq!((x, y), (3.0, 4.0));
    }
}

//! Fixed-layout records that travel as payload slices.

use iceoryx2::prelude::ZeroCopySend;

/// One detected person in a view: image box (pixels, top-left corner) and detector score.
#[repr(C)]
#[derive(ZeroCopySend, Clone, Copy, Debug, Default, PartialEq)]
#[type_name("crowdtrack::Detection")]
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
/// (position of the box's foot point and velocity, pixels and pixels per frame) and weight.
#[repr(C)]
#[derive(ZeroCopySend, Clone, Copy, Debug, Default, PartialEq)]
#[type_name("crowdtrack::Particle")]
pub struct Particle {
    /// The pedestrian's global id.
    pub track_id: u32,
    pub box_w: f32,
    pub box_h: f32,
    pub x: f32,
    pub y: f32,
    pub u: f32,
    pub v: f32,
    pub weight: f32,
}

/// One possible next position of one pedestrian on the ground plane (metres).
#[repr(C)]
#[derive(ZeroCopySend, Clone, Copy, Debug, Default, PartialEq)]
#[type_name("crowdtrack::GroundSample")]
pub struct GroundSample {
    pub pedestrian_id: u32,
    pub _reserved: u32,
    pub x: f64,
    pub y: f64,
}

/// A pedestrian's fused ground-plane position (metres) and velocity (metres per frame).
#[repr(C)]
#[derive(ZeroCopySend, Clone, Copy, Debug, Default, PartialEq)]
#[type_name("crowdtrack::Track")]
pub struct Track {
    pub id: u32,
    pub _reserved: u32,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
}

/// The fused position of one pedestrian projected into one view: where that view's tracker
/// should pull its particles (foot point, pixels), and the ground position it came from.
#[repr(C)]
#[derive(ZeroCopySend, Clone, Copy, Debug, Default, PartialEq)]
#[type_name("crowdtrack::Feedback")]
pub struct Feedback {
    pub track_id: u32,
    pub _reserved: u32,
    pub u: f64,
    pub v: f64,
    pub x: f64,
    pub y: f64,
}

//! The streams of the pipeline and the record and header types each carries.

use std::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;

use crate::messages::{
    Appearance, ConfidenceMapHeader, Detection, Feedback, FrameHeader, GroundSample, NO_PIXELS, Particle,
    ParticlesHeader, PixelFormat, SamplesHeader, StreamHeader, TimingRecord, Track,
};

/// Which stream a service carries.
#[repr(u16)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StreamKind {
    /// Decoded frames of one view (launcher -> detector, frame-tracker).
    Frames = 1,
    /// Detected boxes of one view (detector -> frame-tracker).
    Detections = 2,
    /// The detector's confidence map of one view (detector -> frame-tracker).
    Confidence = 3,
    /// Every tracker's particle set in one view (frame-tracker -> fuser).
    Particles = 4,
    /// Fused positions projected into one view (fuser -> frame-tracker).
    Feedback = 5,
    /// The simulator's possible positions for every pedestrian (crowd-sim -> fuser).
    Samples = 6,
    /// Fused ground-plane tracks (fuser -> launcher, crowd-sim).
    Tracks = 7,
    /// Timing and status records (every stage -> launcher).
    Timing = 8,
    /// Colour signatures of one view's tracks (frame-tracker -> fuser).
    Appearance = 9,
}

impl StreamKind {
    /// All streams, in wire order.
    pub const ALL: [StreamKind; 9] = [
        StreamKind::Frames,
        StreamKind::Detections,
        StreamKind::Confidence,
        StreamKind::Particles,
        StreamKind::Feedback,
        StreamKind::Samples,
        StreamKind::Tracks,
        StreamKind::Timing,
        StreamKind::Appearance,
    ];

    /// The name used in service names and reports.
    pub fn name(self) -> &'static str {
        match self {
            StreamKind::Frames => "frames",
            StreamKind::Detections => "detections",
            StreamKind::Confidence => "confidence",
            StreamKind::Particles => "particles",
            StreamKind::Feedback => "feedback",
            StreamKind::Samples => "samples",
            StreamKind::Tracks => "tracks",
            StreamKind::Timing => "timing",
            StreamKind::Appearance => "appearance",
        }
    }

    /// Whether the stream exists once per view.
    pub fn per_view(self) -> bool {
        matches!(
            self,
            StreamKind::Frames
                | StreamKind::Detections
                | StreamKind::Confidence
                | StreamKind::Particles
                | StreamKind::Feedback
                | StreamKind::Appearance
        )
    }

    /// The stream with this wire value.
    pub fn from_u16(v: u16) -> Option<StreamKind> {
        StreamKind::ALL.into_iter().find(|k| *k as u16 == v)
    }
}

/// A user header that starts with the common [`StreamHeader`].
pub trait Header: Debug + Default + Copy + ZeroCopySend + 'static {
    fn stream(&self) -> &StreamHeader;
    fn stream_mut(&mut self) -> &mut StreamHeader;
    /// How many records the header says the payload holds, for headers that size it (`None`:
    /// any number). An inbox checks it against the payload before anyone indexes by it.
    fn expected_records(&self) -> Option<u64> {
        None
    }
    /// Makes the header describe an empty payload: what a malformed message is delivered as.
    fn describe_empty(&mut self) {}
}

impl Header for StreamHeader {
    fn stream(&self) -> &StreamHeader {
        self
    }
    fn stream_mut(&mut self) -> &mut StreamHeader {
        self
    }
}

macro_rules! header_with_stream {
    ($t:ty, |$h:ident| $expected:expr, |$e:ident| $empty:block) => {
        impl Header for $t {
            fn stream(&self) -> &StreamHeader {
                &self.stream
            }
            fn stream_mut(&mut self) -> &mut StreamHeader {
                &mut self.stream
            }
            fn expected_records(&self) -> Option<u64> {
                let $h = self;
                $expected
            }
            fn describe_empty(&mut self) {
                let $e = self;
                $empty
            }
        }
    };
}
header_with_stream!(
    FrameHeader,
    // Pixels in a known format fill `height` rows of `stride` bytes; stages ignore the others'.
    |h| PixelFormat::from_u32(h.pixel_format).map(|_| h.stride as u64 * h.height as u64),
    |h| {
        (h.width, h.height, h.stride, h.pixel_format) = (0, 0, 0, NO_PIXELS);
    }
);
header_with_stream!(ConfidenceMapHeader, |h| Some(h.width as u64 * h.height as u64), |h| {
    (h.width, h.height) = (0, 0);
});
header_with_stream!(
    ParticlesHeader,
    |h| Some(h.trackers as u64 * h.particles_per_tracker as u64),
    |h| {
        h.trackers = 0;
    }
);
header_with_stream!(
    SamplesHeader,
    |h| Some(h.pedestrians as u64 * h.samples_per_pedestrian as u64),
    |h| {
        h.pedestrians = 0;
    }
);

/// A stream's static description: its kind, record type and header type.
pub trait Stream: 'static {
    const KIND: StreamKind;
    type Record: Debug + Default + Copy + ZeroCopySend + 'static;
    type Header: Header;
}

/// Calls the generic function `$f::<S>(args)` with `S` the stream type of a stage's record
/// stream `$kind` (detections, confidence, particles, feedback, appearance, samples, tracks),
/// and evaluates `$other` for frames and timing: one match from a stream kind to its type for
/// every place that opens, bridges, records or replays streams by kind.
#[macro_export]
macro_rules! with_record_stream {
    ($kind:expr, $($f:ident)::+ ($($arg:expr),* $(,)?), $other:expr) => {{
        use $crate::transport::StreamKind as K;
        use $crate::transport as t;
        match $kind {
            K::Detections => $($f)::+::<t::DetectionsStream>($($arg),*),
            K::Confidence => $($f)::+::<t::ConfidenceStream>($($arg),*),
            K::Particles => $($f)::+::<t::ParticlesStream>($($arg),*),
            K::Feedback => $($f)::+::<t::FeedbackStream>($($arg),*),
            K::Appearance => $($f)::+::<t::AppearanceStream>($($arg),*),
            K::Samples => $($f)::+::<t::SamplesStream>($($arg),*),
            K::Tracks => $($f)::+::<t::TracksStream>($($arg),*),
            K::Frames | K::Timing => $other,
        }
    }};
}

macro_rules! stream {
    ($name:ident, $kind:ident, $record:ty, $header:ty, $doc:literal) => {
        #[doc = $doc]
        pub struct $name;
        impl Stream for $name {
            const KIND: StreamKind = StreamKind::$kind;
            type Record = $record;
            type Header = $header;
        }
    };
}
stream!(
    FramesStream,
    Frames,
    u8,
    FrameHeader,
    "Frame bytes with a [`FrameHeader`]."
);
stream!(
    DetectionsStream,
    Detections,
    Detection,
    StreamHeader,
    "[`Detection`] records of one frame."
);
stream!(
    ConfidenceStream,
    Confidence,
    f32,
    ConfidenceMapHeader,
    "Confidence map cells of one frame."
);
stream!(
    ParticlesStream,
    Particles,
    Particle,
    ParticlesHeader,
    "[`Particle`] records of one frame."
);
stream!(
    FeedbackStream,
    Feedback,
    Feedback,
    StreamHeader,
    "[`Feedback`] records of one frame."
);
stream!(
    SamplesStream,
    Samples,
    GroundSample,
    SamplesHeader,
    "[`GroundSample`] records of one frame."
);
stream!(
    TracksStream,
    Tracks,
    Track,
    StreamHeader,
    "[`Track`] records of one frame."
);
stream!(
    AppearanceStream,
    Appearance,
    Appearance,
    StreamHeader,
    "[`Appearance`] records of one frame."
);
stream!(
    TimingStream,
    Timing,
    TimingRecord,
    StreamHeader,
    "[`TimingRecord`]s of one stage."
);

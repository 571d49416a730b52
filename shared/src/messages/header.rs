//! User headers carried beside each stream's payload slice.

#[cfg(feature = "transport")]
use iceoryx2::prelude::ZeroCopySend;

/// Set in [`StreamHeader::flags`] on the last message of a stream: the sender has no more
/// frames, and the receiver should finish once it has handled everything before it.
pub const FLAG_END_OF_STREAM: u16 = 1;

/// CLOCK_MONOTONIC times (ns) of one message's life; 0 means "not stamped".
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::Stamps"))]
pub struct Stamps {
    /// When the launcher published the frame this message derives from (end-to-end origin).
    pub source_ns: u64,
    /// When the stage received the (last) input this message was computed from.
    pub received_ns: u64,
    /// When the stage started the work that produced this message.
    pub work_start_ns: u64,
    /// When that work ended.
    pub work_end_ns: u64,
    /// When the message was sent.
    pub sent_ns: u64,
}

impl Stamps {
    /// Stamps for an output derived from an input that left its source at `source_ns` and was
    /// received at `received_ns`, by work that started at `work_start_ns` and ends now.
    pub fn work_done(source_ns: u64, received_ns: u64, work_start_ns: u64) -> Stamps {
        Stamps {
            source_ns,
            received_ns,
            work_start_ns,
            work_end_ns: super::monotonic_ns(),
            sent_ns: 0,
        }
    }
}

/// The header every stream shares: which run, view and frame, and when.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::StreamHeader"))]
pub struct StreamHeader {
    /// The run's id (a hash of its service prefix), so stray messages of another run are caught.
    pub run: u64,
    /// Frame number (MOTChallenge numbering, from 1).
    pub frame: u32,
    /// View index in the pipeline's view list; `u16::MAX` for streams not tied to a view.
    pub view: u16,
    /// [`FLAG_END_OF_STREAM`] and future flags.
    pub flags: u16,
    /// Number of records in the payload slice.
    pub count: u32,
    /// Sequence number of this message on its service, from 0: gaps are dropped messages.
    pub sequence: u32,
    pub stamps: Stamps,
}

impl StreamHeader {
    /// Whether this is the end-of-stream marker.
    pub fn is_end(&self) -> bool {
        self.flags & FLAG_END_OF_STREAM != 0
    }
}

/// `FrameHeader::pixel_format` of a frame the launcher could not decode (a damaged or missing
/// video frame): no bytes, width and height 0. Stages answer it with empty outputs and count it
/// as a dropped input.
pub const NO_PIXELS: u32 = 0;

/// How a frame's bytes are laid out.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelFormat {
    /// Packed 8-bit RGB, row-major, no padding (what the launcher decodes into).
    Rgb8 = 1,
    /// 8-bit grey.
    Grey8 = 2,
}

impl PixelFormat {
    /// The format with this wire value.
    pub fn from_u32(v: u32) -> Option<PixelFormat> {
        match v {
            1 => Some(PixelFormat::Rgb8),
            2 => Some(PixelFormat::Grey8),
            _ => None,
        }
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            PixelFormat::Rgb8 => 3,
            PixelFormat::Grey8 => 1,
        }
    }
}

/// Header of a frame: the payload is the frame's bytes (`[u8]`).
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::FrameHeader"))]
pub struct FrameHeader {
    pub stream: StreamHeader,
    pub width: u32,
    pub height: u32,
    /// A [`PixelFormat`] wire value.
    pub pixel_format: u32,
    /// Bytes per image row.
    pub stride: u32,
}

/// Header of a detector confidence map: the payload is `width * height` cells, row-major.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::ConfidenceMapHeader"))]
pub struct ConfidenceMapHeader {
    pub stream: StreamHeader,
    pub width: u32,
    pub height: u32,
    /// Image pixels per map cell along each axis.
    pub cell_px: f32,
    pub _reserved: u32,
}

/// Header of a view's particle sets: `trackers` trackers, each contributing
/// `particles_per_tracker` consecutive [`crate::messages::Particle`] records.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::ParticlesHeader"))]
pub struct ParticlesHeader {
    pub stream: StreamHeader,
    pub trackers: u32,
    pub particles_per_tracker: u32,
}

/// Header of the simulator's samples: for each of `pedestrians` pedestrians,
/// `samples_per_pedestrian` consecutive [`crate::messages::GroundSample`] records.
#[repr(C)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "transport", type_name("crowdtrack::SamplesHeader"))]
pub struct SamplesHeader {
    pub stream: StreamHeader,
    pub pedestrians: u32,
    pub samples_per_pedestrian: u32,
}

//! The pipeline's message types: one `#[repr(C)]` type per stream, each (with the `transport`
//! feature) `ZeroCopySend` with an explicit type name so every process, whichever crate it was
//! built from, agrees on it. Without the feature they are plain records that algorithm
//! libraries read and write directly, so a stage hands them shared memory without a copy.
//!
//! Every stream is an iceoryx2 publish-subscribe service whose payload is a slice of
//! fixed-layout records (pixels, boxes, particles, ...) and whose user header says which run,
//! view and frame the records belong to, plus CLOCK_MONOTONIC stamps for the latency profile.
//! Variable-size data travels as such slices, never as serialized blobs.

mod header;
mod records;
mod timing;

pub use header::{
    ConfidenceMapHeader, FLAG_END_OF_STREAM, FrameHeader, ParticlesHeader, PixelFormat, SamplesHeader, Stamps,
    StreamHeader,
};
pub use records::{Appearance, ConfidenceCell, Detection, Feedback, GroundSample, Particle, Track};
pub use timing::{TimingKind, TimingRecord};

/// CLOCK_MONOTONIC now, in nanoseconds: system-wide on Linux, so stamps taken in different
/// processes compare directly.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

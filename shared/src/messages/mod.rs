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
    ConfidenceMapHeader, FLAG_END_OF_STREAM, FrameHeader, NO_PIXELS, ParticlesHeader, PixelFormat, SamplesHeader,
    Stamps, StreamHeader,
};
pub use records::{Appearance, ConfidenceCell, Detection, Feedback, GroundSample, Particle, Track, weighted_foot};
pub use timing::{TimingKind, TimingRecord};

/// CLOCK_MONOTONIC now, in nanoseconds: system-wide on Linux, so stamps taken in different
/// processes compare directly.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Types whose every bit pattern is a valid value and whose size has no padding: the message
/// headers and records (integers and floats only, explicit `_reserved` fields), so their bytes
/// can be written to a recording and copied back ([`crate::recording`]).
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers and floats with no padding bytes.
pub unsafe trait Plain: Copy + 'static {}

macro_rules! plain {
    ($($t:ty = $size:expr),* $(,)?) => {$(
        // SAFETY: integers and floats only; the size assertion below rules out padding.
        unsafe impl Plain for $t {}
        const _: () = assert!(std::mem::size_of::<$t>() == $size, "padding in a message type");
    )*};
}
plain!(
    u8 = 1,
    f32 = 4,
    Stamps = 40,
    StreamHeader = 64,
    FrameHeader = 80,
    ConfidenceMapHeader = 80,
    ParticlesHeader = 72,
    SamplesHeader = 72,
    Detection = 24,
    Particle = 36,
    Appearance = 8 + 4 * crate::appearance::SIGNATURE_BINS,
    GroundSample = 24,
    Track = 40,
    Feedback = 40,
    TimingRecord = 56,
);

/// The bytes of `values`, as they lie in memory (little-endian on every target we build for).
pub fn bytes_of<T: Plain>(values: &[T]) -> &[u8] {
    // SAFETY: `Plain` types have no padding, so every byte is initialised.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), std::mem::size_of_val(values)) }
}

/// Overwrites `values` with `bytes` (which must be exactly as long).
pub fn copy_from_bytes<T: Plain>(values: &mut [T], bytes: &[u8]) {
    assert_eq!(std::mem::size_of_val(values), bytes.len(), "byte length of the records");
    // SAFETY: the lengths agree and every bit pattern is a valid `Plain` value.
    unsafe {
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), values.as_mut_ptr().cast::<u8>(), bytes.len());
    }
}

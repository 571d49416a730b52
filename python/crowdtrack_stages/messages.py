"""The pipeline's record and header layouts as ctypes structures.

Each mirrors the ``#[repr(C)]`` type of the same name in ``shared/src/messages`` and declares
the same iceoryx2 type name (``crowdtrack::...``), so a Python port opens the services the
launcher created from the Rust types. ``tests/python_stages.rs`` checks every size, alignment
and field offset against the Rust definitions.
"""

import ctypes
import time
from enum import IntEnum

#: Set in ``StreamHeader.flags`` on a stream's last message (no records, no more frames).
FLAG_END_OF_STREAM = 1
#: ``FrameHeader.pixel_format`` of a frame the launcher could not decode: no bytes, 0x0.
NO_PIXELS = 0
#: ``StreamHeader.view`` of a stream that is not tied to a view.
NO_VIEW = 0xFFFF
#: Values in an appearance signature (torso and legs colour histograms of 4^3 bins each).
SIGNATURE_BINS = 2 * 4 * 4 * 4


def monotonic_ns() -> int:
    """CLOCK_MONOTONIC now, in nanoseconds: the clock every stamp of a run is taken with."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def _named(type_name: str):
    """Class decorator giving a structure the iceoryx2 type name of its Rust twin."""

    def wrap(cls):
        cls.type_name = staticmethod(lambda: type_name)
        return cls

    return wrap


class StreamKind(IntEnum):
    """Which stream a service carries (``shared::transport::StreamKind``, wire values)."""

    FRAMES = 1
    DETECTIONS = 2
    CONFIDENCE = 3
    PARTICLES = 4
    FEEDBACK = 5
    SAMPLES = 6
    TRACKS = 7
    TIMING = 8
    APPEARANCE = 9

    @property
    def service(self) -> str:
        """The name used in service names: ``crowdtrack/<prefix>/<this>[/<view>]``."""
        return self.name.lower()


class PixelFormat(IntEnum):
    """How a frame's bytes are laid out."""

    RGB8 = 1
    GREY8 = 2


class TimingKind(IntEnum):
    """What a ``TimingRecord`` reports to the launcher."""

    READY = 1
    WORK = 2
    EDGE = 3
    FINISHED = 4
    FAILED = 5


@_named("crowdtrack::Stamps")
class Stamps(ctypes.Structure):
    """CLOCK_MONOTONIC times (ns) of one message's life; 0 means not stamped."""

    _fields_ = [
        ("source_ns", ctypes.c_uint64),
        ("received_ns", ctypes.c_uint64),
        ("work_start_ns", ctypes.c_uint64),
        ("work_end_ns", ctypes.c_uint64),
        ("sent_ns", ctypes.c_uint64),
    ]


@_named("crowdtrack::StreamHeader")
class StreamHeader(ctypes.Structure):
    """The header every stream shares: run, frame, view, flags, record count, sequence."""

    _fields_ = [
        ("run", ctypes.c_uint64),
        ("frame", ctypes.c_uint32),
        ("view", ctypes.c_uint16),
        ("flags", ctypes.c_uint16),
        ("count", ctypes.c_uint32),
        ("sequence", ctypes.c_uint32),
        ("stamps", Stamps),
    ]


@_named("crowdtrack::FrameHeader")
class FrameHeader(ctypes.Structure):
    """Header of a frame; the payload is its bytes."""

    _fields_ = [
        ("stream", StreamHeader),
        ("width", ctypes.c_uint32),
        ("height", ctypes.c_uint32),
        ("pixel_format", ctypes.c_uint32),
        ("stride", ctypes.c_uint32),
    ]


@_named("crowdtrack::ConfidenceMapHeader")
class ConfidenceMapHeader(ctypes.Structure):
    """Header of a detector confidence map: ``width * height`` f32 cells, row-major."""

    _fields_ = [
        ("stream", StreamHeader),
        ("width", ctypes.c_uint32),
        ("height", ctypes.c_uint32),
        ("cell_px", ctypes.c_float),
        ("_reserved", ctypes.c_uint32),
    ]


@_named("crowdtrack::ParticlesHeader")
class ParticlesHeader(ctypes.Structure):
    """Header of a view's particle sets."""

    _fields_ = [
        ("stream", StreamHeader),
        ("trackers", ctypes.c_uint32),
        ("particles_per_tracker", ctypes.c_uint32),
    ]


@_named("crowdtrack::SamplesHeader")
class SamplesHeader(ctypes.Structure):
    """Header of the simulator's samples."""

    _fields_ = [
        ("stream", StreamHeader),
        ("pedestrians", ctypes.c_uint32),
        ("samples_per_pedestrian", ctypes.c_uint32),
    ]


def expected_records(header):
    """How many records ``header`` says its payload holds, or None for headers that do not
    size it: the same rule as ``shared::transport::Header::expected_records``."""
    if isinstance(header, FrameHeader):
        known = header.pixel_format in (PixelFormat.RGB8, PixelFormat.GREY8)
        return header.stride * header.height if known else None
    if isinstance(header, ConfidenceMapHeader):
        return header.width * header.height
    if isinstance(header, ParticlesHeader):
        return header.trackers * header.particles_per_tracker
    if isinstance(header, SamplesHeader):
        return header.pedestrians * header.samples_per_pedestrian
    return None


def describe_empty(header):
    """Makes ``header`` (a copy) describe an empty payload, as a malformed message is delivered."""
    if isinstance(header, FrameHeader):
        header.width = header.height = header.stride = 0
        header.pixel_format = NO_PIXELS
    elif isinstance(header, ConfidenceMapHeader):
        header.width = header.height = 0
    elif isinstance(header, ParticlesHeader):
        header.trackers = 0
    elif isinstance(header, SamplesHeader):
        header.pedestrians = 0


@_named("crowdtrack::Detection")
class Detection(ctypes.Structure):
    """One detected person: image box (pixels, top-left corner), score, id (-1 if none)."""

    _fields_ = [
        ("x", ctypes.c_float),
        ("y", ctypes.c_float),
        ("w", ctypes.c_float),
        ("h", ctypes.c_float),
        ("score", ctypes.c_float),
        ("id", ctypes.c_int32),
    ]


@_named("crowdtrack::Particle")
class Particle(ctypes.Structure):
    """One particle of one view tracker (foot point, velocity, Eq. 5 weight share)."""

    _fields_ = [
        ("track_id", ctypes.c_uint32),
        ("box_w", ctypes.c_float),
        ("box_h", ctypes.c_float),
        ("x", ctypes.c_float),
        ("y", ctypes.c_float),
        ("u", ctypes.c_float),
        ("v", ctypes.c_float),
        ("weight", ctypes.c_float),
        ("missed", ctypes.c_uint32),
    ]


@_named("crowdtrack::Appearance")
class Appearance(ctypes.Structure):
    """One view track's colour signature this frame."""

    _fields_ = [
        ("track_id", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("signature", ctypes.c_float * SIGNATURE_BINS),
    ]


@_named("crowdtrack::GroundSample")
class GroundSample(ctypes.Structure):
    """One possible next ground position (metres) of one pedestrian."""

    _fields_ = [
        ("pedestrian_id", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("x", ctypes.c_double),
        ("y", ctypes.c_double),
    ]


@_named("crowdtrack::Track")
class Track(ctypes.Structure):
    """A pedestrian's fused ground position (metres) and velocity (metres per frame)."""

    _fields_ = [
        ("id", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("x", ctypes.c_double),
        ("y", ctypes.c_double),
        ("vx", ctypes.c_double),
        ("vy", ctypes.c_double),
    ]


@_named("crowdtrack::Feedback")
class Feedback(ctypes.Structure):
    """A fused position projected into one view, for that view's tracker ``track_id``."""

    _fields_ = [
        ("track_id", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("u", ctypes.c_double),
        ("v", ctypes.c_double),
        ("x", ctypes.c_double),
        ("y", ctypes.c_double),
    ]


@_named("crowdtrack::TimingRecord")
class TimingRecord(ctypes.Structure):
    """One timing or status event of one stage instance (to the launcher)."""

    _fields_ = [
        ("run", ctypes.c_uint64),
        ("stage", ctypes.c_uint32),
        ("kind", ctypes.c_uint16),
        ("stream", ctypes.c_uint16),
        ("frame", ctypes.c_uint32),
        ("view", ctypes.c_uint32),
        ("t0_ns", ctypes.c_uint64),
        ("t1_ns", ctypes.c_uint64),
        ("value", ctypes.c_uint64),
        ("dropped", ctypes.c_uint64),
    ]


#: Per stream: (record type, header type), as ``shared::transport::streams`` pairs them.
STREAMS = {
    StreamKind.FRAMES: (ctypes.c_uint8, FrameHeader),
    StreamKind.DETECTIONS: (Detection, StreamHeader),
    StreamKind.CONFIDENCE: (ctypes.c_float, ConfidenceMapHeader),
    StreamKind.PARTICLES: (Particle, ParticlesHeader),
    StreamKind.FEEDBACK: (Feedback, StreamHeader),
    StreamKind.SAMPLES: (GroundSample, SamplesHeader),
    StreamKind.TRACKS: (Track, StreamHeader),
    StreamKind.TIMING: (TimingRecord, StreamHeader),
    StreamKind.APPEARANCE: (Appearance, StreamHeader),
}

#: Every structure, for layout checks.
STRUCTURES = [
    Stamps,
    StreamHeader,
    FrameHeader,
    ConfidenceMapHeader,
    ParticlesHeader,
    SamplesHeader,
    Detection,
    Particle,
    Appearance,
    GroundSample,
    Track,
    Feedback,
    TimingRecord,
]


def layouts() -> dict:
    """Size, alignment and field offsets of every structure, keyed by its type name."""
    out = {}
    for cls in STRUCTURES:
        out[cls.type_name()] = {
            "size": ctypes.sizeof(cls),
            "align": ctypes.alignment(cls),
            "fields": {name: getattr(cls, name).offset for name, _ in cls._fields_},
        }
    return out

"""Typed ports over iceoryx2's Python bindings, as ``shared::transport::ports`` does in Rust.

The launcher creates every service of a run (settings from ``shared::transport::settings``);
a stage only opens them, by the names ``crowdtrack/<prefix>/<stream>[/<view>]``, with the
iceoryx2 configuration of the run (every file prefixed ``<prefix>_``). An :class:`Outbox`
loans a slice in shared memory, lets the caller fill it in place, stamps and numbers the
header, sends and notifies; an :class:`Inbox` takes messages in place, checks they belong to
this run and counts sequence gaps as lost messages.
"""

import ctypes
import os
import re
import sys

import iceoryx2 as iox2
import numpy as np

from .messages import (
    FLAG_END_OF_STREAM,
    NO_VIEW,
    STREAMS,
    Stamps,
    StreamKind,
    describe_empty,
    expected_records,
    monotonic_ns,
)

_PREFIX = re.compile(r"^[a-z][a-z0-9_]{0,39}$")


class TransportError(Exception):
    """A transport failure, naming the service it happened on."""


def check_prefix(prefix: str) -> str:
    """The run prefix if valid: 1-40 characters of a-z, 0-9 and _, starting with a letter."""
    if not _PREFIX.match(prefix):
        raise TransportError(
            f"run prefix `{prefix}` must be 1-40 characters of a-z, 0-9 and _, starting with a letter"
        )
    return prefix


def run_id(prefix: str) -> int:
    """The run id every header carries: FNV-1a of the prefix (``RunPrefix::run_id``)."""
    h = 0xCBF29CE484222325
    for b in prefix.encode():
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def service_name(prefix: str, stream: StreamKind, view, shadow: bool = False) -> str:
    """``crowdtrack/<prefix>/<stream>[/<view>]``; with ``shadow``, ``crowdtrack/<prefix>/shadow/...``
    (a shadow stage's outputs, which only the launcher reads)."""
    base = f"crowdtrack/{prefix}/{'shadow/' if shadow else ''}{stream.service}"
    return base if view is None else f"{base}/{view}"


def open_node(prefix: str, name: str):
    """A node of the run ``prefix`` (iceoryx2 files prefixed ``<prefix>_``), named ``name``.

    Signals are left to the stage runtime: SIGTERM and SIGINT end its WaitSet's wait."""
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(f"{prefix}_")
    try:
        return (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(name))
            .config(config)
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )
    except Exception as e:  # the bindings raise their own exception types
        raise TransportError(f"cannot create the iceoryx2 node `{name}`: {e!r}") from e


def _open_services(node, name: str, stream: StreamKind):
    record, header = STREAMS[stream]
    try:
        sname = iox2.ServiceName.new(name)
        pubsub = (
            node.service_builder(sname)
            .publish_subscribe(iox2.Slice[record])
            .user_header(header)
            .open()
        )
    except Exception as e:
        raise TransportError(f"service `{name}`: cannot open: {e!r}") from e
    try:
        events = node.service_builder(sname).event().open()
    except Exception as e:
        raise TransportError(f"service `{name}`: cannot open event: {e!r}") from e
    return pubsub, events


def _ctype_to_numpy(ctype) -> np.dtype:
    """The numpy dtype of a record type (structures become structured dtypes, same layout)."""
    return np.dtype(ctype)


def stream_of(header):
    """The common ``StreamHeader`` of a header: the header itself or its ``stream`` field."""
    return getattr(header, "stream", header)


class Received:
    """One received message, read in place in shared memory. It holds the sample: views made
    by :meth:`array` keep it alive, and it returns to the publisher when the last goes."""

    def __init__(self, sample, header, received_ns: int, record, malformed: bool = False):
        self._sample = sample
        self.header = header
        self.received_ns = received_ns
        self._record = record
        # The header disagreed with the payload: the records read as empty.
        self.malformed = malformed

    @property
    def stream(self):
        """The common ``StreamHeader`` (the header itself or its ``stream`` field)."""
        return stream_of(self.header)

    def is_end(self) -> bool:
        return bool(self.stream.flags & FLAG_END_OF_STREAM)

    def records(self):
        """The records as a ctypes array over shared memory (no copy)."""
        payload = self._sample.payload()
        count = 0 if self.malformed else payload.len()
        array = (self._record * count).from_address(payload.as_ptr())
        array._owner = payload  # the slice keeps the sample alive
        return array

    def array(self, dtype=None) -> np.ndarray:
        """The records as a read-only numpy array over shared memory (no copy)."""
        records = self.records()
        dtype = dtype or _ctype_to_numpy(self._record)
        view = np.frombuffer(records, dtype=dtype) if len(records) else np.empty(0, dtype=dtype)
        view.flags.writeable = False
        return view


class Inbox:
    """Receives one stream of the run; checks the run id and counts lost messages."""

    def __init__(self, node, prefix: str, stream: StreamKind, view=None):
        self.name = service_name(prefix, stream, view)
        self.kind = stream
        self.view = view
        self._record, self._header = STREAMS[stream]
        self._pubsub, self._events = _open_services(node, self.name, stream)
        try:
            self._subscriber = self._pubsub.subscriber_builder().create()
            self.listener = self._events.listener_builder().create()
        except Exception as e:
            raise TransportError(f"service `{self.name}`: cannot create subscriber: {e!r}") from e
        self._run = run_id(prefix)
        self._next = {}
        self.lost = 0
        # Messages whose header disagreed with their payload (also counted in ``lost``).
        self.malformed = 0
        self.ended = False
        # Set by a restarted stage (the launcher's CROWDTRACK_RESTARTED): see ``receive``.
        self.joined_late = bool(os.environ.get("CROWDTRACK_RESTARTED"))

    def publishers(self) -> int:
        """Publishers connected now."""
        return self._pubsub.dynamic_config.number_of_publishers

    def clear_wakeups(self) -> None:
        self.listener.try_wait()

    def receive(self):
        """The next message, or None."""
        try:
            sample = self._subscriber.receive()
        except Exception as e:
            raise TransportError(f"service `{self.name}`: cannot receive: {e!r}") from e
        if sample is None:
            return None
        received_ns = monotonic_ns()
        header = sample.user_header().contents
        stream = stream_of(header)
        if stream.run != self._run:
            raise TransportError(
                f"service `{self.name}`: message from another run (run id {stream.run:x}, expected {self._run:x})"
            )
        publisher = sample.header.publisher_id.value
        # A restarted stage joined running streams: gaps count from the first message it gets.
        expected = self._next.get(publisher, stream.sequence if self.joined_late else 0)
        self.lost += (stream.sequence - expected) & 0xFFFFFFFF
        self._next[publisher] = (stream.sequence + 1) & 0xFFFFFFFF
        if stream.flags & FLAG_END_OF_STREAM:
            self.ended = True
        expected = expected_records(header)
        found = sample.payload().len()
        if expected is not None and expected != found:
            # Checked, not trusted: reported, delivered empty (a copy of the header, emptied)
            # and counted among the lost, as the Rust inboxes do.
            print(
                f"{self.name}: frame {stream.frame}: the header describes {expected} records, "
                f"the payload holds {found}: records dropped",
                file=sys.stderr,
            )
            self.lost += 1
            self.malformed += 1
            header = type(header).from_buffer_copy(header)
            describe_empty(header)
            return Received(sample, header, received_ns, self._record, malformed=True)
        return Received(sample, header, received_ns, self._record)


class Outbox:
    """Publishes one stream of the run. Lossless: a full receiver queue makes ``send`` wait
    (iceoryx2's RetryUntilDelivered); the launcher's stall timeout ends a run that waits too long."""

    def __init__(
        self, node, prefix: str, stream: StreamKind, view=None, initial_len: int = 64, growable=True, shadow=False
    ):
        self.name = service_name(prefix, stream, view, shadow)
        self.kind = stream
        self._record, self._header = STREAMS[stream]
        self._pubsub, self._events = _open_services(node, self.name, stream)
        strategy = iox2.AllocationStrategy.PowerOfTwo if growable else iox2.AllocationStrategy.Static
        try:
            self._publisher = (
                self._pubsub.publisher_builder()
                .initial_max_slice_len(max(1, initial_len))
                .allocation_strategy(strategy)
                .backpressure_strategy(iox2.BackpressureStrategy.RetryUntilDelivered)
                .create()
            )
            self._notifier = self._events.notifier_builder().create()
        except Exception as e:
            raise TransportError(f"service `{self.name}`: cannot create publisher: {e!r}") from e
        self._run = run_id(prefix)
        self._view = NO_VIEW if view is None else view
        self._sequence = 0

    def subscribers(self) -> int:
        return self._pubsub.dynamic_config.number_of_subscribers

    def send(self, frame: int, length: int, stamps: Stamps = None, fill=None) -> None:
        """Sends ``length`` records for ``frame``. ``fill(header, records)`` gets the header
        (stream fields are set afterwards) and a numpy array over the loaned records, and must
        write every record: the loan is not zeroed."""
        self._send(frame, 0, length, stamps or Stamps(), fill)

    def send_end(self, last_frame: int) -> None:
        """Sends the end-of-stream marker after ``last_frame``."""
        self._send(last_frame, FLAG_END_OF_STREAM, 0, Stamps(), None)

    def _send(self, frame, flags, length, stamps, fill):
        try:
            sample = self._publisher.loan_slice_uninit(length)
        except Exception as e:
            raise TransportError(f"service `{self.name}`: cannot loan {length} records: {e!r}") from e
        header = sample.user_header().contents
        ctypes.memset(ctypes.addressof(header), 0, ctypes.sizeof(header))
        if fill is not None:
            payload = sample.payload()
            records = (self._record * length).from_address(payload.as_ptr())
            view = np.frombuffer(records, dtype=_ctype_to_numpy(self._record)) if length else None
            fill(header, view)
        stream = stream_of(header)
        stream.run = self._run
        stream.frame = frame
        stream.view = self._view
        stream.flags = flags
        stream.count = length
        stream.sequence = self._sequence
        stream.stamps = stamps
        stream.stamps.sent_ns = monotonic_ns()
        try:
            sample.assume_init().send()
            self._notifier.notify()
        except Exception as e:
            raise TransportError(f"service `{self.name}`: cannot send: {e!r}") from e
        self._sequence = (self._sequence + 1) & 0xFFFFFFFF

"""The stage runtime in Python: what every stage process does around its algorithm, as
``shared::transport::runtime`` does for the Rust stages.

It joins the run's services, reports ready, blocks on an iceoryx2 WaitSet until input arrives
(no polling), stops cleanly on SIGTERM/SIGINT, notices dead peers and a vanished launcher, and
sends the timing records (CLOCK_MONOTONIC) the launcher's latency table and trace are made of.
:func:`main` turns any exception into a ``Failed`` record, a traceback on stderr and exit
status 1, which the launcher reports like a failed Rust stage.
"""

import argparse
import os
import sys
import traceback

import iceoryx2 as iox2

from .messages import Stamps, StreamKind, TimingKind, monotonic_ns
from .transport import Inbox, Outbox, check_prefix, open_node, run_id

#: How often a waiting stage checks on its peers and its launcher (seconds).
TICK_S = 0.1

#: What :meth:`StageRuntime.run` returns.
FINISHED, TERMINATED = "finished", "terminated"
#: What a handler returns: keep going, or every input ended and every end marker was sent.
CONTINUE, FINISH = "continue", "finish"
#: What a handler is woken for besides an input's index.
TICK = "tick"


class StageError(Exception):
    """A stage stopped with an error."""


def stage_parser(description: str, epilog: str = "") -> argparse.ArgumentParser:
    """An argument parser with the arguments the launcher gives every stage (``{common}``)."""
    ap = argparse.ArgumentParser(
        description=description, epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    g = ap.add_argument_group("pipeline (the launcher's {common})")
    g.add_argument("--prefix", required=True, help="the run's service prefix ({prefix})")
    g.add_argument("--stage-index", type=int, default=0, help="this instance's index ({stage_index})")
    g.add_argument("--stage-name", default="stage", help="this instance's name, for reports ({stage})")
    g.add_argument("--view", type=int, help="the view index of a per-view stage ({view_index})")
    g.add_argument("--manifest", help="the sequence manifest ({manifest})")
    g.add_argument("--views", type=lambda s: s.split(","), default=[], help="the views, comma-separated ({views})")
    g.add_argument(
        "--shadow", action="store_true", help="publish outputs on the run's shadow services (crowdtrack run --shadow)"
    )
    return ap


def _process_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class StageRuntime:
    """A stage connected to its run."""

    def __init__(self, args: argparse.Namespace):
        iox2.set_log_level(iox2.LogLevel.Error)
        self.args = args
        self.prefix = check_prefix(args.prefix)
        self.node = open_node(self.prefix, f"{args.stage_name}#{args.stage_index}")
        self._timing = Outbox(self.node, self.prefix, StreamKind.TIMING, None, initial_len=1, growable=False)
        self._run = run_id(self.prefix)
        self._launcher_pid = os.getppid()

    @property
    def view(self) -> int:
        """The view index of a per-view stage."""
        if self.args.view is None:
            raise StageError("this stage runs per view: pass --view {view_index}")
        return self.args.view

    def inbox(self, stream: StreamKind, view=None) -> Inbox:
        """Opens an input."""
        return Inbox(self.node, self.prefix, stream, view)

    def outbox(self, stream: StreamKind, view=None, initial_len: int = 64) -> Outbox:
        """Opens an output sized for ``initial_len`` records per message (it grows if needed)."""
        return Outbox(self.node, self.prefix, stream, view, initial_len, shadow=self.args.shadow)

    def _record(self, kind: TimingKind, frame=0, t0=0, t1=0, stream=0, view=0xFFFFFFFF, value=0, dropped=0):
        rec = (self._run, self.args.stage_index, int(kind), int(stream), frame, view, t0, t1, value, dropped)

        def fill(_, records):
            records[0] = rec

        self._timing.send(frame, 1, Stamps(), fill)

    def ready(self) -> None:
        """Tells the launcher this stage is up. Open every port before calling it."""
        now = monotonic_ns()
        self._record(TimingKind.READY, 0, now, now)

    def work(self, frame: int, start_ns: int, end_ns: int) -> None:
        """Reports work on ``frame`` from ``start_ns`` to ``end_ns``."""
        self._record(TimingKind.WORK, frame, start_ns, end_ns)

    def arrived(self, inbox: Inbox, msg) -> None:
        """Records the edge a received message travelled (send time from its header, and
        when it was taken off the queue)."""
        h = msg.stream
        view = 0xFFFFFFFF if inbox.view is None else inbox.view
        self._record(TimingKind.EDGE, h.frame, h.stamps.sent_ns, msg.received_ns, inbox.kind, view)

    def finish(self, frames: int, dropped: int) -> None:
        """Reports a clean finish: ``frames`` handled, ``dropped`` inputs lost or unusable."""
        now = monotonic_ns()
        self._record(TimingKind.FINISHED, 0, now, now, value=frames, dropped=dropped)

    def fail(self) -> None:
        """Reports a failure (best effort; the stage exits non-zero after it)."""
        try:
            now = monotonic_ns()
            self._record(TimingKind.FAILED, 0, now, now)
        except Exception:
            pass

    def run(self, inboxes, handler) -> str:
        """Blocks until input arrives on one of ``inboxes`` or the tick passes and calls
        ``handler(index)`` or ``handler(TICK)``; returns FINISHED when it says FINISH,
        TERMINATED on SIGTERM/SIGINT; raises when a peer died or the launcher is gone."""
        waitset = (
            iox2.WaitSetBuilder.new()
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )
        guards = [waitset.attach_notification(i.listener) for i in inboxes]
        tick = waitset.attach_interval(iox2.Duration.from_secs_f64(TICK_S))
        # Input may have arrived before the WaitSet existed: look once before sleeping.
        for i in range(len(inboxes)):
            if handler(i) == FINISH:
                return FINISHED
        while True:
            fired, result = waitset.wait_and_process()
            for attachment in fired:
                for i, g in enumerate(guards):
                    if attachment.has_event_from(g):
                        inboxes[i].clear_wakeups()
                        if handler(i) == FINISH:
                            return FINISHED
                if attachment.has_event_from(tick):
                    self._check_peers()
                    if handler(TICK) == FINISH:
                        return FINISHED
            if result in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
                return TERMINATED

    def _check_peers(self) -> None:
        if os.getppid() != self._launcher_pid:
            raise StageError(f"the launcher (pid {self._launcher_pid}) is gone")
        # As in Rust: a node counts as dead only once its process is gone too (a peer that
        # merely finished first looks dead while it removes itself).
        # A node the launcher removed between the listing and the pid check (it does so before
        # reaping a stage it restarts) is not a death: candidates are listed again, and only
        # those still there count.
        def dead_views():
            for state in iox2.Node.list(iox2.ServiceType.Ipc, self.node.config):
                if isinstance(state, iox2.NodeState.Dead):
                    yield state[0]

        exited = {v.id.pid() for v in dead_views() if not _process_exists(v.id.pid())}
        died = 0
        for view in dead_views() if exited else []:
            if view.id.pid() in exited:
                died += 1
                try:
                    view.try_remove_stale_resources()
                except Exception:
                    pass
        if died:
            raise StageError(f"{died} peer process(es) of this run died")

    def conclude(self, outcome: str, frames: int, dropped: int) -> None:
        """Reports how :meth:`run` ended: ``Finished`` with the counts, nothing after SIGTERM."""
        if outcome == FINISHED:
            self.finish(frames, dropped)


def main(stage) -> None:
    """Runs ``stage(runtime_factory)`` as a stage process's main: any exception is reported to
    the launcher as a failure (when connected), printed with its traceback, and exits 1."""
    connected = []

    def connect(args) -> StageRuntime:
        rt = StageRuntime(args)
        connected.append(rt)
        return rt

    try:
        stage(connect)
    except SystemExit:
        raise
    except BaseException as e:  # noqa: BLE001 - every failure must reach the launcher
        for rt in connected:
            rt.fail()
        name = connected[0].args.stage_name if connected else os.path.basename(sys.argv[0])
        traceback.print_exc()
        print(f"{name}: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)

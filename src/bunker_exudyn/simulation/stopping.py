"""Stopping a run on a signal with everything it computed.

A signal that raises inside Exudyn's solver (KeyboardInterrupt in a Python user function) was
reported as a solver error. :func:`stop_on_signals` instead turns SIGINT and SIGTERM into a
:class:`StopRequest` that the running :class:`~bunker_exudyn.simulation.runner.Runner` reads before every
step: the solve stops at the last completed step, the result keeps all samples, and its status
is ``interrupted at t = ... s`` (SIGINT) or ``terminated at t = ... s`` (SIGTERM). A second
SIGINT raises KeyboardInterrupt as usual. Before a Runner holds the request (building the model,
wrapping the belt: seconds in which nothing is computed that a result could keep) the signal
stops the command at once: it raises :class:`Terminated` (SIGTERM) or KeyboardInterrupt (SIGINT).

Work that is not one solve (a sweep waiting on its workers) uses :func:`raise_on_sigterm`
instead: SIGTERM raises :class:`Terminated`, a KeyboardInterrupt, so the code that already keeps
its results on Ctrl-C (the sweep's ledger and tables) keeps them on SIGTERM too, and the CLI
exits 143.
"""
from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Iterator

#: Status word and exit code of each handled signal.
SIGNAL_STOPS = {signal.SIGINT: ("interrupted", 130), signal.SIGTERM: ("terminated", 143)}


class StopRequest:
    """Set by a signal handler; a run stops at its next step once ``reason`` is set.
    ``running`` is set by the Runner that reads the request: until then a signal raises instead
    (there is no step to stop at)."""

    def __init__(self) -> None:
        self.reason: str | None = None
        self.exit_code: int = 0
        self.running = False

    def request(self, reason: str, exit_code: int) -> None:
        if self.reason is None:
            self.reason, self.exit_code = reason, exit_code


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """SIGINT and SIGTERM set the yielded :class:`StopRequest` while the block runs (the
    previous handlers are restored after it). Only in the main thread (signals reach only it)."""
    stop = StopRequest()
    previous = {}

    def handler(signum, frame) -> None:
        reason, code = SIGNAL_STOPS[signum]
        if not stop.running:  # no solve to stop at a step yet (building, wrapping the belt)
            stop.request(reason, code)
            raise Terminated("terminated (SIGTERM)") if signum == signal.SIGTERM else KeyboardInterrupt
        if stop.reason is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt  # a second Ctrl-C: stop at once
        stop.request(reason, code)

    try:
        for signum in SIGNAL_STOPS:
            previous[signum] = signal.signal(signum, handler)
    except ValueError:  # not the main thread: signals keep their handlers
        pass
    try:
        yield stop
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an exception by :func:`raise_on_sigterm` (exit code 143)."""


@contextmanager
def raise_on_sigterm() -> Iterator[None]:
    """While the block runs, SIGTERM raises :class:`Terminated` in the main thread (the previous
    handler is restored after it; outside the main thread nothing changes)."""
    def handler(signum, frame) -> None:
        raise Terminated("terminated (SIGTERM)")

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)

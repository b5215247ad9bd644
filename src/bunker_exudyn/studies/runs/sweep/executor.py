"""Where the points run: this process, local worker processes, or a Dask cluster
(:class:`concurrent.futures.Executor` in every case).
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from bunker_exudyn.schema import one_line
from bunker_exudyn.studies.runs.sweep.spec import SweepError


class SerialExecutor(Executor):
    """Runs each submitted call at once in the calling process (``--workers 0``, tests).

    An ``Exception`` goes into the future; a ``BaseException`` such as KeyboardInterrupt
    propagates, as a Ctrl-C in the calling process would.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


#: prctl option: the signal the kernel sends a process when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1
#: How long ``--scheduler`` waits for a Dask scheduler to answer before the sweep stops with a
#: one-line error. [s]
SCHEDULER_TIMEOUT_S = 10.0


def die_with_parent(parent_pid: int) -> None:
    """Worker initializer: end this worker (SIGTERM) when the sweep process dies, so an orphan
    never runs on or blocks on its pipe (issue 18, class 6). Linux: the kernel's parent-death
    signal; elsewhere nothing is set (the pool's own broken-pipe handling remains)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the signal was set
        os._exit(143)


@contextlib.contextmanager
def open_executor(workers: int | None = 1, scheduler: str | None = None) -> Iterator[tuple[Executor, int]]:
    """The executor of a sweep and how many points to keep in flight.

    Parameters
    ----------
    workers : int or None
        Local worker processes (0: in this process; None: 1). With ``scheduler``: the most
        points in flight (None: the cluster's thread count). [-]
    scheduler : str or None
        Dask scheduler address (``tcp://host:8786``): run on that cluster through
        ``Client.get_executor()``; the sweep folder must be on a file system the workers share.

    Yields
    ------
    (Executor, int)
    """
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise SweepError("--scheduler: dask.distributed is not installed (install it with: "
                             "pip install 'dask[distributed]')") from None
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"--scheduler: cannot connect to {scheduler} ({one_line(exc)})") from None
        try:
            slots = workers or max(1, sum(client.nthreads().values()))
            executor = client.get_executor()
            yield executor, slots
            executor.shutdown(wait=True)
        finally:
            client.close()
        return
    if workers == 0:
        yield SerialExecutor(), 1
        return
    executor = ProcessPoolExecutor(max_workers=workers or 1, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=die_with_parent, initargs=(os.getpid(),))
    try:
        yield executor, workers or 1
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown(wait=True)

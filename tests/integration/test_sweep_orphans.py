"""Sweep workers die with their parent (issue 18, class 6).

A sweep process is killed (SIGKILL: no handler can run) while its worker is busy; the worker must
end within seconds instead of running on (here a 60 s sleep) and blocking on its pipe.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

PARENT = textwrap.dedent("""\
    import os, time
    from bunker_exudyn.studies.runs.sweep.executor import open_executor
    with open_executor(1) as (executor, _):
        print(executor.submit(os.getpid).result(), flush=True)   # the worker's pid
        executor.submit(time.sleep, 60)                          # keep it busy
        time.sleep(60)
    """)


def _alive(pid: int) -> bool:
    stat = Path(f"/proc/{pid}/stat")
    try:
        state = stat.read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie has ended (a container's init may not reap it at once)


def test_an_orphaned_worker_ends_with_its_parent():
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        time.sleep(0.5)  # the worker is in its 60 s sleep
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(worker), "the worker outlived its killed parent"
    finally:
        parent.kill()
        if "worker" in locals() and _alive(worker):
            os.kill(worker, signal.SIGKILL)

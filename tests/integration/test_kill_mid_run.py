"""A run killed mid-way leaves a readable result file with its data up to the last checkpoint
(issue 7: results are written so that a crash or kill never leaves a corrupt HDF5)."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result


def test_killed_run_leaves_a_readable_checkpoint(tmp_path):
    out = tmp_path / "run"
    script = str(Path(sys.executable).with_name("bunker-exudyn"))
    # a run far too long to finish here, checkpointing every second of wall time
    proc = subprocess.Popen([script, "run", "straight", "--out", str(out), "--elements", "40", "--duration", "60",
                             "--settle-s", "0.02", "--checkpoint-every-s", "1", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=tmp_path)
    target = out / "result.h5"
    try:
        deadline = time.monotonic() + 240.0
        first = None
        while time.monotonic() < deadline:
            if target.exists():
                if first is None:
                    first = target.stat().st_mtime_ns
                elif target.stat().st_mtime_ns != first:
                    break  # a second checkpoint replaced the first: the run is well under way
            if proc.poll() is not None:
                raise AssertionError(f"run ended early: {proc.stderr.read().decode()}")
            time.sleep(0.2)
        assert target.exists(), "no checkpoint written within 240 s"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    result = Result.from_hdf5(target)  # readable: the checkpoint was replaced atomically
    assert result.status.startswith("running: checkpoint at t = ")
    t = result["time_s"]
    assert len(t) >= 2 and np.all(np.diff(t) > 0)
    assert result["chassis/position_m"].shape == (len(t), 3)

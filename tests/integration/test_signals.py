"""Signals stop a run with everything it computed: SIGINT gives the status
``interrupted at t = ...`` and exit 130, SIGTERM ``terminated at t = ...`` and exit 143, with the
result written (they were reported as a solver error, exit 1, or left a checkpoint status)."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from bunker_exudyn.io.results import Result


@pytest.mark.parametrize("signum, word, code", [(signal.SIGINT, "interrupted", 130), (signal.SIGTERM, "terminated", 143)])
def test_a_signal_stops_the_run_and_keeps_its_result(tmp_path, signum, word, code):
    out = tmp_path / "run"
    process = subprocess.Popen([sys.executable, "-m", "bunker_exudyn", "run", "straight", "--duration", "20",
                                "--elements", "40", "--settle-s", "0.1", "--out", str(out)],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0
        line = ""
        while time.monotonic() < deadline:  # wait for the first progress line after settling
            line = process.stderr.readline()
            if line.strip().startswith("t =") or process.poll() is not None:
                break
        assert line.strip().startswith("t ="), line
        process.send_signal(signum)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == code, stderr[-800:]
    result = Result.from_hdf5(out / "result.h5")
    assert result.status.startswith(f"{word} at t = "), result.status
    assert result["time_s"][-1] > 0.0  # the driving samples up to the signal are kept
    assert f"{word} at t =" in stderr

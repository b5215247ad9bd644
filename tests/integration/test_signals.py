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
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py

#: How long the full-model test lets a run go on after its first progress line (printed at the
#: run's t = 0, settling over) before the signal: samples after t = 0 must be there to keep (a
#: step of its 40-element run takes milliseconds). [s]
SAMPLES_AFTER_S = 1.0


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
        time.sleep(SAMPLES_AFTER_S)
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


def _signal_when(argv, cwd, ready, signum=signal.SIGTERM) -> tuple[int, str]:
    """Run the CLI with ``argv``, send ``signum`` once ``ready(process)`` returns, and return
    (exit code, stderr after that)."""
    process = subprocess.Popen([sys.executable, "-m", "bunker_exudyn", *argv], cwd=cwd, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        ready(process)
        process.send_signal(signum)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    return process.returncode, stderr


def _first_progress_line(process) -> None:
    """Wait for the first progress line of the run (tracking has no settling: it prints at the
    first sample; the reduced model drives the whole figure-eight in about a second, so the
    signal goes at once)."""
    line = process.stderr.readline()
    while line and not line.strip().startswith("t ="):
        line = process.stderr.readline()
    assert line.strip().startswith("t ="), line


def test_sigterm_stops_tracking_and_keeps_its_result(tmp_path):
    """The reduced model tracking a figure-eight at 0.1 m/s (minutes of wall time): SIGTERM after
    the first progress line ends it with its data, status ``terminated at t = ...``, exit 143."""
    out = tmp_path / "track"
    code, stderr = _signal_when(["run", "tracking", "--model", "reduced", "--path", "figure-eight", "--v-m-per-s",
                                 "0.1", "--out", str(out)], tmp_path, _first_progress_line)
    assert code == 143, stderr[-800:]
    result = Result.from_hdf5(out / "result.h5")
    summary = result.attributes["summary"]
    assert '"status": "terminated at t = ' in summary, summary[:300]
    assert result["time_s"][-1] > 0.0  # the samples up to the signal are kept


SWEEP = tiny_rest_sweep("chassis.mass_kg", [120.0, 150.0, 180.0])


def test_sigterm_stops_a_sweep_with_its_ledger_and_tables(tmp_path):
    """SIGTERM while a point runs: the point is recorded as interrupted, the table of the finished
    points is written, exit 143; a rerun would resume (tests/unit/test_sweep.py covers resuming)."""
    spec, out = tmp_path / "grid.toml", tmp_path / "sweep"
    spec.write_text(SWEEP)
    ledger = out / "ledger.jsonl"

    def a_point_runs(process) -> None:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not (ledger.is_file() and '"running"' in ledger.read_text()):
            time.sleep(0.05)
        assert '"running"' in ledger.read_text()
    code, stderr = _signal_when(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"], tmp_path,
                                a_point_runs)
    assert code == 143, stderr[-800:]
    assert "terminated" in stderr
    assert '"reason": "Terminated"' in ledger.read_text()
    assert (out / "sweep.csv").is_file()


def test_sigterm_during_settling_keeps_the_settling_samples(tmp_path):
    """A signal at another moment: while the vehicle settles (before t = 0). The run stops there
    with its settling samples (negative times) and says when."""
    out = tmp_path / "run"

    def settling(process) -> None:
        line = process.stderr.readline()
        while line and "settling:" not in line:
            line = process.stderr.readline()
        assert "settling:" in line, line
    code, stderr = _signal_when(["run", "straight", "--duration", "5", "--elements", "40", "--settle-s", "3",
                                 "--out", str(out)], tmp_path, settling)
    assert code == 143, stderr[-800:]
    result = Result.from_hdf5(out / "result.h5")
    assert result.status.startswith("terminated at t = -"), result.status
    assert len(result["time_s"]) >= 1 and result["time_s"][-1] < 0.0

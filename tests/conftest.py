"""Shared test fixtures: the built-in parameter set and the recorded-input folder; and, on a
machine whose kernel cache is empty (a fresh CI), the kernels compiled once before the test
workers start."""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from bunker_exudyn.jit import kernels_cached
from bunker_exudyn.params.vehicle import load_vehicle


def pytest_sessionstart(session) -> None:
    """Compile the kernels once, in the session's main process, before pytest-xdist starts its
    workers: with an empty cache every worker, and every process a test starts meanwhile (a
    command, a sweep's or Dask's workers), would compile the same kernels at the same time
    (about a minute each on 2 cores). One short rest on the plastic soil with its memory compiles
    the full model's kernels and the memory's, and keeps the 40-element layout that many tests
    use. A failure here is not the tests' to judge: it is reported in one line and the tests then
    compile as they go."""
    if hasattr(session.config, "workerinput") or kernels_cached() is not False:
        return
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        done = subprocess.run([sys.executable, "-m", "bunker_exudyn", "run", "rest", "--terrain",
                               "sandy_loam_paper_plastic", "--duration", "0.02", "--settle-s", "0.02", "--elements",
                               "40", "--out", out, "--quiet"], capture_output=True, text=True, timeout=900)
    outcome = "compiled" if done.returncode == 0 else f"failed (exit {done.returncode}): {done.stderr.strip()[-200:]}"
    print(f"\nkernel cache warm-up {outcome} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)

#: ../shared/data/recorded_inputs seen from the project root (never copied into the repo)
RECORDED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "recorded_inputs"


@pytest.fixture(scope="session")
def params():
    return load_vehicle()


@pytest.fixture(scope="session")
def recorded_dir() -> Path:
    if not RECORDED.is_dir():
        pytest.skip(f"recorded inputs not found at {RECORDED} (the shared/ folder beside the project)")
    return RECORDED

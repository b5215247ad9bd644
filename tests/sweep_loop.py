"""The sweep loop's test doubles (tests/unit/test_sweep.py; the worker-process test in
tests/integration/test_sweep_processes.py): a specification of six points and runners that
complete at once, fail one point or kill their own worker process (no Exudyn run)."""
from __future__ import annotations

import math
import os
import signal
from pathlib import Path

from bunker_exudyn.studies.runs import sweep

VALID = """
schema_version = 1
metrics = ["steady_yaw_rate", "slip_left"]
[base]
study = "straight"
duration_s = 1.0
elements = 40
[sampling]
method = "grid"
[[vary]]
path = "belt.grouser_height_m"
values = [0.010, 0.015]
[[vary]]
path = "soil.k_phi_N_per_m_n2"
range = [1.0e6, 2.0e6]
count = 3
"""


def spec_file(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def calls_log(task: sweep.PointTask) -> Path:
    return Path(task.out_dir).parents[1] / "calls.log"


def fake_runner(task: sweep.PointTask) -> dict:
    """Completes at once; logs each call; metric = grouser height x 1000 + k_phi / 1e6."""
    with open(calls_log(task), "a") as log:
        log.write(f"{task.index}\n")
    v = task.values
    if v.get("belt.grouser_height_m") == 0.015 and v.get("soil.k_phi_N_per_m_n2") == 2.0e6:
        return {"status": "error: ValueError: synthetic failure", "metrics": {}, "wall_time_s": 0.01}
    m = 1000 * v["belt.grouser_height_m"] + v["soil.k_phi_N_per_m_n2"] / 1e6
    return {"status": "completed", "metrics": {"steady_yaw_rate_rad_per_s": m, "slip_left": math.nan},
            "wall_time_s": 0.01}


def killing_runner(task: sweep.PointTask) -> dict:
    """Kills its own worker process at point 2 the first time (a marker file remembers)."""
    marker = Path(task.out_dir).parents[1] / "killed.marker"
    if task.index == 2 and not marker.exists():
        marker.write_text("x")
        os.kill(os.getpid(), signal.SIGKILL)
    return fake_runner(task)


def finished_once(out: Path, n: int) -> list[dict]:
    records = sweep.Ledger(out / sweep.LEDGER_NAME).records()
    finished = [r for r in records if r["event"] == "finished"]
    assert sorted(r["point"] for r in finished) == list(range(n))  # every point exactly once
    return finished

"""``bunker-exudyn sweep`` on a Dask cluster: two tiny runs with 2 local worker
processes and on a ``dask.distributed.LocalCluster`` (2 worker processes) gives identical metrics.

The runs are deterministic, so the metrics must agree bitwise point by point; they are compared
from the ledgers (JSON floats round-trip exactly) and from ``sweep.csv``."""
from __future__ import annotations

import json
import logging

import pandas as pd
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.runs.sweep import LEDGER_NAME, Ledger
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py

distributed = pytest.importorskip("dask.distributed")

GRID = tiny_rest_sweep("belt.grouser_height_m", [0.010, 0.015],
                       ("peak_ground_pressure", "max_sinkage", "imu_peak_acceleration"))
METRICS = ["peak_ground_pressure_Pa", "max_sinkage_m", "imu_peak_acceleration_m_per_s2"]


def _finished(out) -> dict[int, dict]:
    """Last finished ledger record of every point."""
    return {r["point"]: r for r in Ledger(out / LEDGER_NAME).records() if r["event"] == "finished"}


@pytest.fixture(scope="module")
def both_ways(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep_dask")
    spec = folder / "grid.toml"
    spec.write_text(GRID)
    local, dask = folder / "local", folder / "dask"
    code_local = main(["sweep", str(spec), "--out", str(local), "--workers", "2", "--quiet"])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.ERROR) as cluster:
        code_dask = main(["sweep", str(spec), "--out", str(dask), "--scheduler", cluster.scheduler_address,
                          "--quiet"])
    return (code_local, local), (code_dask, dask)


def test_both_executors_complete_both_points(both_ways):
    for code, out in both_ways:
        assert code == 0, out
        finished = _finished(out)
        assert sorted(finished) == list(range(2))
        assert all(r["status"] == "completed" for r in finished.values()), out
        assert pd.read_csv(out / "sweep.csv")["status"].tolist() == ["completed"] * 2


def test_dask_points_ran_in_the_cluster_workers(both_ways):
    (_, local), (_, dask) = both_ways
    pids_local = {r["pid"] for r in _finished(local).values()}
    pids_dask = {r["pid"] for r in _finished(dask).values()}
    assert 1 <= len(pids_dask) <= 2 and not pids_dask & pids_local


def test_metrics_are_identical_point_by_point(both_ways):
    (_, local), (_, dask) = both_ways
    a, b = _finished(local), _finished(dask)
    for point in range(2):
        assert a[point]["parameters"] == b[point]["parameters"]
        assert json.dumps(a[point]["metrics"], sort_keys=True) == json.dumps(b[point]["metrics"], sort_keys=True), point
    # the metrics depend on the varied quantities (the comparison is not of constants)
    assert len({a[p]["metrics"]["peak_ground_pressure_Pa"] for p in a}) > 1
    ta, tb = (pd.read_csv(out / "sweep.csv") for out in (local, dask))
    columns = ["point", "belt.grouser_height_m"] + METRICS
    pd.testing.assert_frame_equal(ta[columns], tb[columns], check_exact=True)

"""``bunker-exudyn sweep``: one real tiny sweep (2 points, 1 worker process) and its resume;
bad input exits 2 with one line."""
from __future__ import annotations

import json

import h5py
import pandas as pd
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.studies.runs.sweep import LEDGER_NAME, Ledger
from bunker_exudyn.studies.runs.sweep import executor
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py

METRICS = ("peak_ground_pressure", "max_sinkage", "imu_peak_acceleration", "steady_yaw_rate")
TINY = tiny_rest_sweep("belt.grouser_height_m", [0.010, 0.015], METRICS)


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    spec = folder / "tiny.toml"
    spec.write_text(TINY)
    out = folder / "out"
    code = main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"])
    return spec, out, code


def test_tiny_sweep_writes_points_ledger_and_tables(tiny_sweep):
    spec, out, code = tiny_sweep
    assert code == 0
    records = Ledger(out / LEDGER_NAME).records()
    assert [r["event"] for r in records] == ["sweep", "running", "finished", "running", "finished"]  # 1 worker
    finished = sorted((r for r in records if r["event"] == "finished"), key=lambda r: r["point"])
    assert [r["parameters"]["belt.grouser_height_m"] for r in finished] == [0.010, 0.015]
    for record in finished:
        assert record["status"] == "completed" and record["wall_time_s"] > 0
        assert record["metrics"]["peak_ground_pressure_Pa"] > 1e4  # 180 kg on a few contact points
        assert record["metrics"]["steady_yaw_rate_rad_per_s"] is None  # 0.02 s: no steady window
        assert "steady window" in record["metric_notes"]["steady_yaw_rate"]
        with h5py.File(out / record["result"]) as f:
            assert f.attrs["status"] == "completed"
            assert json.loads(f.attrs["sweep_point"])["parameters"] == record["parameters"]
    table = pd.read_csv(out / "sweep.csv")
    assert table["status"].tolist() == ["completed", "completed"]
    assert table["peak_ground_pressure_Pa"].notna().all()
    for name in ("sweep.jsonl", "sensitivity.csv", "metrics_vs_parameters.png", "sensitivity.png", "spec.toml"):
        assert (out / name).stat().st_size > 0, name


def test_points_with_one_vehicle_share_one_settling(tiny_sweep, tmp_path):
    # the tiny sweep varies the vehicle: each point settles and keeps its own state
    _, out, _ = tiny_sweep
    assert len(list((out / "settled").glob("*.npz"))) == 2
    # a sweep over the manoeuvre settles once: the second point restores the first one's state
    spec = tmp_path / "manoeuvre.toml"
    spec.write_text(tiny_rest_sweep("v_m_per_s", [0.3, 0.5], METRICS, study="step-steer"))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "0", "--quiet"]) == 0
    kept = list((tmp_path / "o" / "settled").glob("*.npz"))
    assert len(kept) == 1
    states = []
    for record in Ledger(tmp_path / "o" / LEDGER_NAME).records():
        if record["event"] == "finished":
            with h5py.File(tmp_path / "o" / record["result"]) as f:
                states.append((record["point"], f.attrs["settled_state"]))
    assert sorted(states) == [(0, f"computed, kept in {kept[0]}"), (1, f"restored from {kept[0]}")]


def test_rerun_resumes_without_running_a_point(tiny_sweep, capsys):
    spec, out, _ = tiny_sweep
    before = (out / LEDGER_NAME).read_bytes()
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["reran"] == 0
    assert (out / LEDGER_NAME).read_bytes() == before


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "SPEC", "--out", "OUT", "--workers", "-1"], "--workers"),
    (["sweep", "MISSING", "--out", "OUT"], "cannot read"),
    (["sweep", "BAD", "--out", "OUT"], "did you mean 'metrics'"),
    (["sweep", "SPEC", "--out", "OUT", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler"),
    (["sweep", "CHANGED", "--out", "DONE"], "--restart"),
])
def test_bad_input_exits_2_with_one_line(tiny_sweep, tmp_path, capsys, monkeypatch, argv, needle):
    spec, done, _ = tiny_sweep
    # nothing listens on port 1: the connection is refused at once, and Dask retries until its
    # timeout (10 s for a user, who may be waiting for a cluster that is still starting)
    monkeypatch.setattr(executor, "SCHEDULER_TIMEOUT_S", 1.0)
    (tmp_path / "bad.toml").write_text(TINY.replace("metrics =", "metric ="))
    (tmp_path / "changed.toml").write_text(TINY.replace("0.015]", "0.020]"))
    names = {"SPEC": str(spec), "MISSING": str(tmp_path / "none.toml"), "BAD": str(tmp_path / "bad.toml"),
             "CHANGED": str(tmp_path / "changed.toml"), "OUT": str(tmp_path / "o"), "DONE": str(done)}
    assert main([names.get(a, a) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert needle in err, err

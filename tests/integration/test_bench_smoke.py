"""The benchmark script runs end to end (one short case; no timing assertions)."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path


def test_bench_smoke(tmp_path, capsys):
    path = Path(__file__).resolve().parents[2] / "bench" / "bench.py"
    spec = importlib.util.spec_from_file_location("bench", path)
    bench = importlib.util.module_from_spec(spec)
    sys.modules["bench"] = bench  # dataclasses look their module up there
    spec.loader.exec_module(bench)
    out = tmp_path / "bench.json"
    assert bench.main(["--smoke", "--settle-cache", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["reference_wall_per_sim"] > 0
    row = data["rows"][0]
    assert row["case"] == "straight" and row["elements"] == 40
    assert row["steady_wall_per_sim"] > 0 and row["newton_per_step"] > 0
    # shares of one (wall) total: the parts are disjoint, so they cannot sum to more than 1
    # (they did when the total was CPU time and the cores were shared); no share is asserted
    # (in a fresh install the first calls also compile the kernels)
    shares = row["shares"]
    assert all(0.0 < shares[k] <= 1.0 for k in ("jacobian", "factorization", "rhs")), shares
    assert sum(shares.values()) <= 1.02, shares
    assert row["path"] == "compiled" and len(row["final_position_m"]) == 3
    # the second run restored the first one's settled state, so it settled 10 ms, not 50
    assert row["settled_state"].startswith("computed, kept in")
    assert row["restored"]["settled_state"].startswith("restored from")
    assert row["restored"]["settle_wall_s"] < row["settle_wall_s"]
    printed = capsys.readouterr().out
    assert "wall s / sim s" in printed and "settling restored from the cache" in printed


def test_reduced_bench_smoke(capsys):
    path = Path(__file__).resolve().parents[2] / "bench" / "bench_reduced.py"
    spec = importlib.util.spec_from_file_location("bench_reduced", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--seconds", "1"]) == 0
    out = capsys.readouterr().out
    assert "open loop" in out and "closed loop, 20 ms control" in out

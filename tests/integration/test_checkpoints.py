"""Sweep points and ``validate`` studies checkpoint their result while they run (issue 7: a
killed run leaves a readable file with its data so far). The kill itself is tested for ``run``
in test_kill_mid_run.py; here the checkpoint interval is set to ~0 and every write of a result
file is recorded, so the test sees the partial results that a kill would leave behind."""
from __future__ import annotations

from pathlib import Path

import pytest

from bunker_exudyn.io.results import Result
from bunker_exudyn.studies.runs import sweep
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py

TINY = tiny_rest_sweep("belt.grouser_height_m", [0.012])


@pytest.fixture
def writes(monkeypatch):
    """(path, status) of every result file written."""
    seen: list[tuple[Path, str]] = []
    original = Result.to_hdf5

    def recording(self, path):
        seen.append((Path(path), self.status))
        return original(self, path)
    monkeypatch.setattr(Result, "to_hdf5", recording)
    return seen


def test_sweep_point_checkpoints_into_its_partial_folder(tmp_path, monkeypatch, writes):
    spec_path = tmp_path / "tiny.toml"
    spec_path.write_text(TINY)
    spec = sweep.load_spec(spec_path)
    monkeypatch.setattr(sweep.runner, "CHECKPOINT_EVERY_S", 1e-9)
    final = tmp_path / "out" / "points" / "0000"
    final.parent.mkdir(parents=True)
    stale = final.with_name(".0000.partial-1")  # left by a killed worker
    stale.mkdir()
    task = sweep.PointTask(0, dict(spec.base), dict(spec.points[0]), spec.metrics, spec.metric_options, str(final))
    record = sweep.run_point(task)
    assert record["status"] == "completed"
    checkpoints = [path for path, status in writes if status.startswith("running: checkpoint at t = ")]
    assert checkpoints and all(p.parent.name.startswith(".0000.partial-") for p in checkpoints)
    assert Result.from_hdf5(final / "result.h5").completed
    assert not stale.exists() and not list(final.parent.glob(".0000.partial-*"))


def test_validate_checkpoints_each_study(tmp_path, monkeypatch, writes):
    from bunker_exudyn.studies.views import report
    from bunker_exudyn.studies.runs import validation
    first = next(iter(validation.VALIDATION_CASES))
    monkeypatch.setattr(validation, "VALIDATION_CASES", {first: validation.VALIDATION_CASES[first]})
    out = tmp_path / "val"
    _, summaries = report.run_validation(out, duration_s=0.02, elements=40, settle_s=0.02, lead_in_s=0.01,
                                         checkpoint_every_s=1e-9)
    assert [s["study"] for s in summaries] == [first]
    for summary in summaries:
        name = summary["study"]
        statuses = [status for path, status in writes if path == out / name / "result.h5"]
        assert any(s.startswith("running: checkpoint at t = ") for s in statuses), name
        assert statuses[-1] == "completed", name

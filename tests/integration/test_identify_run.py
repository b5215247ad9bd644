"""`bunker-exudyn identify` without --runs runs the full model on the identification manoeuvre
and fits it (shortened here to 1 s and N = 40: the command path, not the fit quality, which
tests/unit/test_identification.py and the issue note cover)."""
from __future__ import annotations

import json

from bunker_exudyn import cli
from bunker_exudyn.reduced import ReducedParameters
from bunker_exudyn.studies import identification


def test_identify_runs_the_full_model_then_fits(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(identification, "IDENTIFICATION_DURATION_S", 1.0)
    out = tmp_path / "reduced.toml"
    code = cli.main(["identify", "--terrain", "linoleum", "--elements", "40", "--quiet", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    report = json.loads(captured.out)
    run_dir = tmp_path / "reduced_identification_run"
    assert (run_dir / "result.h5").is_file() and (run_dir / "summary.json").is_file()
    params = ReducedParameters.from_toml(out)
    assert params.terrain == "linoleum" and "identification" in params.source
    # the first command (V = 0.5 m/s at 0.5 s) is in the shortened run: the fit follows it
    assert report["fit"]["identification"]["forward_speed_m_per_s"]["tic"] < 0.1

"""`bunker-exudyn identify` without --runs runs the full model on the identification manoeuvre
and fits it (shortened here to 1 s and N = 40: the command path, not the fit quality, which
tests/unit/test_identification.py and the issue note cover)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from reduced_truth import synthetic_run as _synthetic_run  # tests/reduced_truth.py

from bunker_exudyn import cli
from bunker_exudyn.model.reduced import ReducedParameters
from bunker_exudyn.studies.runs import identification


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


def _cli() -> list[str]:
    return [str(Path(sys.executable).with_name("bunker-exudyn"))]


def test_identify_cli_on_given_runs_and_its_bad_inputs(tmp_path, capsys):
    """The installed command on a given run (a process of its own: the console script and its
    exit code), then its bad inputs through the command line's ``main`` in this process (exit 2,
    one line on stderr; the same code path as the console script's, which would cost an
    interpreter's start, 2-3 s, per case)."""
    run = _synthetic_run(identification.identification_profile(), identification.IDENTIFICATION_DURATION_S, "identification")
    run.to_hdf5(tmp_path / "ident.h5")
    out = tmp_path / "reduced.toml"
    done = subprocess.run(_cli() + ["identify", "--terrain", "linoleum", "--runs", str(tmp_path / "ident.h5"),
                                    "--validate", str(tmp_path / "ident.h5"), "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert ReducedParameters.from_toml(out).terrain == "linoleum"
    assert out.with_suffix(".validation.json").is_file()
    (tmp_path / "junk.h5").write_text("not hdf5")
    # a run too short for the low-passed comparison (once exit 3 from the filter)
    _synthetic_run(identification.identification_profile(), 0.02, "identification").to_hdf5(tmp_path / "short.h5")
    for argv, match in ((["--runs", str(tmp_path / "nosuch.h5")], "--runs"),
                        (["--runs", str(tmp_path / "short.h5")], "needs at least 19"),
                        (["--runs", str(tmp_path / "junk.h5")], "not a readable result file"),
                        (["--runs", str(tmp_path / "ident.h5"), "--terrain", "nosuchsoil"], "--terrain")):
        args = ["identify", "--terrain", "linoleum", "--out", str(tmp_path / "x.toml")] + argv
        code = cli.main(args)
        err = capsys.readouterr().err
        assert code == 2, (argv, err)
        assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1

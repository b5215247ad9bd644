"""The README's stepping-API example runs exactly as printed (full model, 0.3 s after settling)."""
from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_stepping_example_runs(tmp_path, monkeypatch, capsys):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Controller in the loop"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 10  # "a ten-line example"
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    assert re.search(r"t = 0\.30 s, V = 0\.\d+ m/s", out), out  # the state after the last step (issue 35)
    from bunker_exudyn.io.results import Result
    saved = Result.from_hdf5(tmp_path / "results" / "closed_loop" / "result.h5")
    assert saved.completed and abs(saved["time_s"][-1] - 0.3) < 1e-9


def test_readme_gymnasium_example_runs(capsys):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Gymnasium, FMU, ROS 2"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme_gym_example"})
    out = capsys.readouterr().out
    # the pure pursuit reaches the end of the 8 m lane change, close to the path
    match = re.search(r"path end reached at t = (\d+\.\d+) s, cross-track error (\d+\.\d) mm", out)
    assert match, out
    assert 15.0 < float(match.group(1)) < 20.0 and float(match.group(2)) < 50.0

"""The tutorial notebook (docs/tutorial.ipynb) runs cell by cell as printed, on its short
horizon, without Jupyter: each code cell is executed in one namespace, in a temporary folder."""
from __future__ import annotations

import json
from pathlib import Path

NOTEBOOK = Path(__file__).resolve().parents[2] / "docs" / "tutorial.ipynb"


def test_tutorial_notebook_runs(tmp_path, monkeypatch, capsys):
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    cells = [cell for cell in notebook["cells"] if cell["cell_type"] == "code"]
    assert len(cells) >= 4
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "tutorial"}
    for k, cell in enumerate(cells):
        exec(compile("".join(cell["source"]), f"tutorial.ipynb cell {k}", "exec"), namespace)
    out = capsys.readouterr().out
    assert out.startswith("completed")
    assert "drive work" in out and "belt_bushings" in out
    assert (tmp_path / "results" / "tutorial" / "manoeuvre.png").is_file()


def test_tutorial_is_stored_with_its_outputs():
    """A reader on GitHub sees what each cell prints (issue 35): every code cell that prints has
    its output stored, from an execution of the cells in order (execution counts 1, 2, ...)."""
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    cells = [cell for cell in notebook["cells"] if cell["cell_type"] == "code"]
    assert [cell["execution_count"] for cell in cells] == list(range(1, len(cells) + 1))
    printing = [cell for cell in cells if "print(" in "".join(cell["source"])]
    assert printing and all(cell["outputs"] for cell in printing)
    first = "".join(printing[0]["outputs"][0]["text"])
    assert first.startswith("completed")

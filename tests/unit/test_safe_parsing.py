"""Files are parsed without code execution, and the HTML report escapes every name.

* a scan of the package's syntax trees: no pickle/marshal/shelve/yaml imports, no eval, exec,
  compile or __import__ calls, every ``np.load`` with ``allow_pickle=False``;
* a pickled ``.npy`` whose unpickling would run code, and a ``--set`` value that is Python code,
  are refused and run nothing;
* a report over a run whose every name (study, description, directory, figure file, metric
  signal, unit, note, reference file) is markup contains only the report's own tags.
"""
from __future__ import annotations

import ast
import html.parser
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

import bunker_exudyn
from bunker_exudyn.params.vehicle import ParameterError, parse_overrides
from bunker_exudyn.studies.views.report import write_report
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain

PACKAGE = Path(bunker_exudyn.__file__).resolve().parent
ROOT = PACKAGE.parent
#: the package's source folders (mapped under bunker_exudyn by setup.cfg package_dir)
SOURCES = [PACKAGE] + [ROOT / name for name in ("track", "terramechanics", "studies") if (ROOT / name).is_dir()]
UNSAFE_MODULES = {"pickle", "cPickle", "_pickle", "dill", "cloudpickle", "joblib", "marshal", "shelve", "yaml",
                  "jsonpickle"}
UNSAFE_CALLS = {"eval", "exec", "compile", "__import__", "execfile"}


def _python_files() -> list[Path]:
    files = sorted({p.resolve() for folder in SOURCES for p in folder.rglob("*.py")})
    assert len(files) > 20, files  # the scan sees the package
    return files


def test_no_unsafe_deserialisation_or_code_execution_in_the_package() -> None:
    problems = []
    for path in _python_files():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        relative = path.relative_to(ROOT)
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom, ast.Call)):
                continue
            where = f"{relative}:{node.lineno}"
            if isinstance(node, ast.Import):
                problems += [f"{where} import {a.name}" for a in node.names if a.name.split(".")[0] in UNSAFE_MODULES]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in UNSAFE_MODULES:
                problems.append(f"{where} from {node.module} import ...")
            elif isinstance(node, ast.Call):
                func = node.func
                name = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
                if isinstance(func, ast.Name) and name in UNSAFE_CALLS:
                    problems.append(f"{where} {name}(...)")
                if name in ("read_pickle", "load_pickle", "unsafe_load"):
                    problems.append(f"{where} {name}(...)")
                if name == "load" and isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) \
                        and func.value.id in ("np", "numpy"):
                    flags = {k.arg: k.value for k in node.keywords}
                    if not (isinstance(flags.get("allow_pickle"), ast.Constant) and flags["allow_pickle"].value is False):
                        problems.append(f"{where} np.load without allow_pickle=False")
    assert not problems, problems


def test_mat_files_are_read_by_scipy_loadmat_only() -> None:
    """MAT files go through scipy.io.loadmat (a data reader: MATLAB objects and function handles
    come back as arrays, nothing is executed); there is no other MAT or HDF5-object loader."""
    calls = []
    for path in _python_files():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and "mat" in node.func.attr.lower() \
                    and node.func.attr.startswith("load"):
                calls.append((path.name, node.func.attr, [k.arg for k in node.keywords]))
    assert calls == [("recorded_inputs.py", "loadmat", ["variable_names"])], calls


class _Marker:
    """Unpickling this writes a file: the proof that a loader executed code."""

    path = ""

    def __reduce__(self):
        return (Path(self.path).write_text, ("code ran",))


def test_pickled_npy_with_code_is_refused_and_runs_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "marker.txt"
    _Marker.path = str(marker)
    heights = np.empty((2, 2), dtype=object)
    heights[:] = [[_Marker(), 0.0], [0.0, 0.0]]
    np.save(tmp_path / "h.npy", heights, allow_pickle=True)
    (tmp_path / "t.toml").write_text('schema_version = 1\ntype = "grid"\nheights = "h.npy"\nx_m = [0.0, 1.0]\n'
                                     'y_m = [0.0, 1.0]\nsoil = "linoleum"\n')
    with pytest.raises(TerrainError, match="allow_pickle"):
        load_terrain(tmp_path / "t.toml")
    assert not marker.exists()


def test_override_value_that_is_code_is_refused_and_runs_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "marker.txt"
    for code in (f"__import__('pathlib').Path({str(marker)!r}).write_text('x')",
                 f"exec(\"open({str(marker)!r}, 'w')\")"):
        with pytest.raises(ParameterError, match="--set"):
            parse_overrides([f"belt.thickness_m={code}"])
    assert not marker.exists()


# --------------------------------------------------------------------------------------------
# the HTML report
# --------------------------------------------------------------------------------------------
EVIL = '<script>alert("x")</script>'
ALLOWED_TAGS = {"html", "head", "meta", "title", "style", "body", "h1", "h2", "h3", "p", "table", "tr", "th", "td",
                "a", "section", "figure", "img", "figcaption", "h4", "details", "summary", "ul", "li"}


class _Tags(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, list]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, attrs))


def _evil_run(tmp_path: Path) -> Path:
    run = tmp_path / "run <b>bold<i> & 'q'"
    run.mkdir()
    with h5py.File(run / "result.h5", "w") as f:
        for key in ("study", "description", "terrain", "soil", "inputs_source", "status", "git_commit",
                    "vehicle_parameters_file"):
            f.attrs[key] = f"{key} {EVIL}"
        f.attrs["initial_pose"] = json.dumps({EVIL: 1.0})
        f.attrs["summary"] = json.dumps({EVIL: EVIL, "status": EVIL})
        f.attrs["bytes_attr"] = b"\xff\xfe not UTF-8"
    (run / "metrics.json").write_text(json.dumps({
        "reference_file": EVIL, "reference_sha256": EVIL, "criterion": EVIL,
        "signals": [{"signal": EVIL, "unit": EVIL, "tic": 0.1, "paper_tic": None},
                    {"signal": "yaw", "unit": "rad", "tic": None, "note": EVIL}]}))
    png = b"\x89PNG\r\n\x1a\n" + b"\x00" * 16
    (run / 'x" onerror="alert(1).png').write_bytes(png)
    (run / "<img src=x>.png").write_bytes(png)
    (run / "fake.png").write_bytes(b"<script>not a png</script>")
    return run


def test_report_escapes_every_name(tmp_path: Path) -> None:
    out = write_report([_evil_run(tmp_path)], tmp_path / "report.html")
    text = out.read_text(encoding="utf-8")
    parser = _Tags()
    parser.feed(text)
    for tag, attrs in parser.tags:
        assert tag in ALLOWED_TAGS, tag
        for name, value in attrs:
            assert not name.startswith("on"), (tag, name, value)
            if name in ("src", "href"):
                assert value.startswith(("data:image/png;base64,", "#run-")), value
    assert "<script" not in text.lower() and "<b>" not in text
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;" in text
    assert "run &lt;b&gt;bold&lt;i&gt; &amp; &#x27;q&#x27;" in text  # the directory name
    assert "x&quot; onerror=&quot;alert(1).png" in text and "&lt;img src=x&gt;.png" in text  # figure file names
    assert "fake.png: not a PNG file, left out" in text

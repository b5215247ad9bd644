"""Running the README's and docs/' commands and python blocks (issue 35), for
tests/integration/test_doc_commands_run*.py (each takes a share of the documents, so that the
test workers share the cost).

The commands run in the order the documents print them, in one workspace folder (so
``report results/fig15 results/fig21`` reads the runs printed before it), through the CLI's own
``main``; the python blocks run afterwards, each in a fresh interpreter in that folder. Exit code
0 (and no traceback) is the test. Synopses (``run STUDY --out DIR [...]``) and sentence fragments
(``bunker-exudyn run``) are not runnable; tests/unit/test_doc_commands.py checks them against the
parser.

Substitutions, so that the tier costs about a minute instead of hours:

* ``run`` and ``validate``: ``--duration 0.1`` (or the printed duration if shorter),
  ``--settle-s 0.05``, ``--elements 40`` where the command names no element count (the command
  line's path is the test, not the belt: the build, settling and run cost half) and ``--quiet``; a full-model ``run tracking`` so cut ends before the path's
  end, which it reports with exit code 1 ("path end not reached"): that is its success here; the
  reduced model's tracking run drives its whole path (about a second);
* ``sweep SPEC``: a copy of the specification with ``duration_s = 0.1``, ``settle_s = 0.05`` and
  ``elements = 40`` (where it names none) in its ``[base]``, each ``values`` list cut to its first value (one point, the same machinery:
  ledger, tables, metrics), and ``--workers 0`` (in process);
* the worked-example files of docs/formats.md (``my_field.toml``, ``my_clay.toml``, ...) are
  written into the workspace, as the page tells the reader to; ``my_imu.csv`` (the reference a
  reader brings) is a two-signal file over the first 0.1 s; a relative path into
  ``../shared/data`` is taken from beside the project (the command is skipped, saying so, where
  that folder is absent);
* the python block of docs/results.md reads ``out/result.h5``: the workspace's ``out`` is the
  folder of the first documented ``run``;
* not run here: ``identify`` (its identification run is 19 s of simulated time;
  tests/integration/test_identify_run.py runs it on a short horizon) and the python blocks that
  tests/integration/test_readme_example.py runs as printed.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

from bunker_exudyn import cli
from bunker_exudyn.cli.common import UsageError
from doc_blocks import ROOT, arguments, documented_commands, is_synopsis, python_blocks  # tests/doc_blocks.py
from native_crash import run_once_more_after_a_signal  # tests/native_crash.py

SHORT_S, SETTLE_S, ELEMENTS = 0.1, 0.05, 40
#: Python blocks run by tests/integration/test_readme_example.py as printed (a line of each). [-]
RUN_ELSEWHERE = ("imu_noise=bx.ImuNoise(gyro_white_rad_per_s=0.002, seed=1)", "import gymnasium")
#: Commands not run here, and why. [-]
NOT_RUN = {"identify": "its identification run is 19 s simulated (tests/integration/test_identify_run.py)"}
FORMATS_BLOCK = re.compile(r"^```[a-z]*\n# file: (\S+)\n(.*?)^```", re.S | re.M)


def runnable(documents: tuple[str, ...] | None = None, exclude: tuple[str, ...] = ()) -> list[tuple[str, str]]:
    """The concrete documented commands (each once), in document order; of ``documents`` only
    (paths relative to the project, e.g. ``docs/formats.md``) and none of ``exclude``."""
    seen, out = set(), []
    for where, line in documented_commands():
        if (documents is not None and where not in documents) or where in exclude:
            continue
        argv = arguments(line)
        if not argv or argv[0] in ("--version", "COMMAND") or is_synopsis(line):
            continue
        try:
            cli.build_parser().parse_args(argv)
        except (UsageError, SystemExit):
            continue  # a fragment in a sentence (no --out): not an example
        if " ".join(argv) not in seen:
            seen.add(" ".join(argv))
            out.append((where, line))
    return out


def _option(argv: list[str], name: str, value: str) -> list[str]:
    """``argv`` with option ``name`` set to ``value`` (replaced where present, else appended)."""
    if name in argv:
        argv = list(argv)
        argv[argv.index(name) + 1] = value
        return argv
    return argv + [name, value]


def substituted(argv: list[str], workspace: Path) -> list[str]:
    """The command as it runs here (the module text lists the substitutions)."""
    command = argv[0]
    if command == "run" and argv[1] == "tracking" and argv[argv.index("--model") + 1 if "--model" in argv else 0] == "reduced":
        return argv + ["--quiet"]  # the reduced model drives the whole path in about a second
    if command in ("run", "validate"):
        printed = float(argv[argv.index("--duration") + 1]) if "--duration" in argv else SHORT_S
        argv = _option(argv, "--duration", f"{min(printed, SHORT_S):g}")
        argv = _option(argv, "--settle-s", f"{SETTLE_S:g}")
        argv = argv if "--elements" in argv else argv + ["--elements", str(ELEMENTS)]
        argv = argv + ["--quiet"] if "--quiet" not in argv else argv
    if "--inputs" in argv:
        given = argv[argv.index("--inputs") + 1]
        if given.startswith("../"):
            shared = (ROOT / given).resolve()
            if not shared.is_file():
                pytest.skip(f"{given}: the shared data folder beside the project is not here")
            argv = _option(argv, "--inputs", str(shared))
    if command == "sweep":
        spec = workspace / argv[1]
        text = spec.read_text(encoding="utf-8")
        base = tomllib.loads(text)["base"]
        short = re.sub(r"(?m)^duration_s = .*$", f"duration_s = {SHORT_S:g}", text)
        # one level per varied quantity: a sweep of one point runs the same machinery
        short = re.sub(r"(?m)^values = \[([^,\]]+)(,[^\]]*)?\]", r"values = [\1]", short)
        if "settle_s" not in base:
            short = short.replace("[base]\n", f"[base]\nsettle_s = {SETTLE_S:g}\n", 1)
        if "elements" not in base:
            short = short.replace("[base]\n", f"[base]\nelements = {ELEMENTS}\n", 1)
        copy = spec.with_name(f"short_{spec.name}")
        copy.write_text(short, encoding="utf-8")
        argv = _option([argv[0], str(copy)] + argv[2:], "--workers", "0")
    return argv


def make_workspace(folder: Path) -> Path:
    """The reader's folder: docs/formats.md's example files and the reference they bring."""
    for name, body in FORMATS_BLOCK.findall((ROOT / "docs" / "formats.md").read_text(encoding="utf-8")):
        (folder / name).write_text(f"# file: {name}\n{body}", encoding="utf-8")
    (folder / "my_imu.csv").write_text("time_s,pitch_deg,pitch_rate_deg_per_s\n0.0,0.0,0.0\n0.05,0.0,0.0\n0.1,0.0,0.0\n",
                                       encoding="utf-8")
    return folder


def run_command(where: str, line: str, workspace: Path, monkeypatch, capsys) -> None:
    """Run one documented command in ``workspace`` (substituted); fails on a non-zero exit."""
    argv = arguments(line)
    if argv[0] in NOT_RUN:
        pytest.skip(f"{argv[0]} not run here: {NOT_RUN[argv[0]]}")
    monkeypatch.chdir(workspace)
    argv = substituted(argv, workspace)
    code = cli.main(argv)
    err = capsys.readouterr().err
    if code == 1 and argv[1] == "tracking" and "path end not reached in" in err:
        code = 0  # a full-model tracking run cut to SHORT_S stops before the path's end, and says so
    assert code == 0, f"{where}: {' '.join(argv)} exited {code}: {err[-800:]}"
    assert "Traceback" not in err


def python_blocks_to_run() -> list[tuple[str, str]]:
    """The documented python blocks, each once, but those test_readme_example runs."""
    seen, out = set(), []
    for where, code in python_blocks():
        if any(marker in code for marker in RUN_ELSEWHERE) or code in seen:
            continue
        seen.add(code)
        out.append((where, code))
    return out


def run_block(where: str, code: str, workspace: Path, commands: list[tuple[str, str]]) -> None:
    """Run one python block in a fresh interpreter in ``workspace`` (after ``commands`` ran)."""
    if "out/result.h5" in code and not (workspace / "out").exists():
        first = next(arguments(line) for _, line in commands if arguments(line)[0] == "run")
        shutil.copytree(workspace / first[first.index("--out") + 1], workspace / "out")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    argv, options = [sys.executable, "-c", textwrap.dedent(code)], dict(cwd=workspace, env=env, capture_output=True,
                                                                       text=True, timeout=300)
    # fmpy's process can die in a native heap abort (tests/native_crash.py): once more, with a warning
    done = (run_once_more_after_a_signal(argv, f"the python block of {where} (fmpy)", **options) if "fmpy" in code
            else subprocess.run(argv, **options))
    assert done.returncode == 0, f"{where}:\n{code}\n{done.stderr[-1500:]}"

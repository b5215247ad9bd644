"""Seeded fuzz and fault injection of the whole command line (issue 18): every option of every
subcommand, read from the parser itself, given hostile values and hostile files.

Values: empty, blank, NaN, infinities, negative, zero, tiny, large, huge and subnormal numbers, a 5000-digit
integer, booleans, ``1_0``, hex, full-width digits, NUL bytes, a FIFO (which blocks whoever opens
it for reading), /dev/zero, a directory, a missing path, a file in place of a folder, a deeply
nested TOML, an oversized sparse file, a corrupt HDF5 file and a result whose ``time_s`` holds
strings. Every case must end with a documented exit code other than "internal error" (0, 1, 2, 4;
never 3), a bad input with exactly one ``error:`` line, and within 30 s (a SIGALRM turns a hang
into a failure). The expensive work after validation (a solve, a sweep, an animation, the
validation suite) is replaced by a stub that records "validated, would run": this tier is about
what happens to input, the runs are tested elsewhere. The seed is fixed (BUNKER_FUZZ_SEED and
BUNKER_FUZZ_SCALE explore more locally).
"""
from __future__ import annotations

import argparse
import os
import random
import signal
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest

from bunker_exudyn import cli

SEED = int(os.environ.get("BUNKER_FUZZ_SEED", "20261217"))
SCALE = float(os.environ.get("BUNKER_FUZZ_SCALE", "1"))
DOCUMENTED = {0, 1, 2, 4}  # 3 (internal error) is a crash; 130/143 need a signal


class WouldRun(BaseException):
    """Raised by the stubs: the input passed every check and the work would start now."""


class Hang(BaseException):
    """Raised by the SIGALRM handler: a case ran past its time limit."""


def _stub(*_args, **_kwargs):
    raise WouldRun


@pytest.fixture
def hostile(tmp_path: Path) -> dict[str, str]:
    """Hostile files and values by name."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:  # sparse: 300 MB on paper, nothing on disk
        f.truncate(300 * 2 ** 20)
    corrupt = tmp_path / "corrupt.h5"
    corrupt.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(500))
    strings = tmp_path / "strings.h5"
    with h5py.File(strings, "w") as f:
        f.create_dataset("time_s", data=np.array([b"0", b"1", b"2"]))
        for name in ("chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s"):
            f.create_dataset(name, data=np.zeros((3, 3)))
        for name in ("inputs/sprocket_speed_right_rad_per_s", "inputs/sprocket_speed_left_rad_per_s"):
            f.create_dataset(name, data=np.zeros(3))
    plain = tmp_path / "plain.txt"
    plain.write_text("x\n")
    (tmp_path / "folder").mkdir()
    return {
        "empty": "", "blank": " ", "nan": "nan", "-nan": "-nan", "inf": "inf", "-inf": "-inf", "neg": "-1",
        "zero": "0", "-zero": "-0", "tiny": "1e-9", "large": "1e9", "huge": "1e308", "subnormal": "1e-320", "digits": "9" * 5000, "bool": "true",
        "underscore": "1_0", "hex": "0x10", "fullwidth": "\uff11", "nul": "a\x00b", "fifo": str(fifo),
        "dev_zero": "/dev/zero", "folder": str(tmp_path / "folder"), "missing": str(tmp_path / "missing" / "x"),
        "file_as_folder": str(plain / "sub"), "deep": str(deep), "big": str(big), "corrupt_h5": str(corrupt),
        "string_times": str(strings), "plain": str(plain),
    }


def _bases(tmp_path: Path, hostile: dict[str, str]) -> dict[str, list[str]]:
    """A valid argv per subcommand (its required arguments), into fresh folders."""
    out = str(tmp_path / "out")
    result = hostile["string_times"]  # bad, but only where the case does not replace it
    return {
        "run": ["run", "rest", "--out", out], "validate": ["validate", "--out", out],
        "report": ["report", out, "--out", str(tmp_path / "r.html")], "plot": ["plot", result],
        "export": ["export", result, "--csv", out], "animate": ["animate", result, "--out", str(tmp_path / "a.gif")],
        "sweep": ["sweep", hostile["plain"], "--out", out, "--workers", "0"],
        "compaction": ["compaction", result, "--out", out],
        "identify": ["identify", "--terrain", "linoleum", "--runs", result, "--out", str(tmp_path / "p.toml")],
        "rig plate-sinkage": ["rig", "plate-sinkage", "--soil", "sandy_loam_paper", "--load-N", "500",
                              "--width-m", "0.1", "--length-m", "0.1"],
        "export-fmu": ["export-fmu", "--out", str(tmp_path / "x.fmu")],
    }


def _options(parser: argparse.ArgumentParser, command: str) -> list[tuple[str, bool]]:
    """(option or positional name, takes a value) of ``command`` (``rig plate-sinkage``: nested)."""
    sub = parser
    for word in command.split():
        action = next(a for a in sub._actions if isinstance(a, argparse._SubParsersAction))
        sub = action.choices[word]
    found = []
    for action in sub._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.option_strings:
            found.append((action.option_strings[0], action.nargs != 0))
        else:
            found.append((f"<{action.dest}>", True))
    return found


def _replace_positional(argv: list[str], command: str, index: int, value: str) -> list[str]:
    skip = len(command.split())
    positions = [i for i in range(skip, len(argv)) if not argv[i].startswith("--") and not argv[i - 1].startswith("--")]
    if index >= len(positions):
        return argv + [value]
    argv = list(argv)
    argv[positions[index]] = value
    return argv


def _run(argv: list[str], capsys) -> tuple[str, int | None, str]:
    def alarm(signum, frame):
        raise Hang
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(30)
    try:
        code = cli.main(argv)
        outcome = "exit"
    except WouldRun:
        code, outcome = None, "would run"
    except Hang:
        code, outcome = None, "hang"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return outcome, code, capsys.readouterr().err


def test_fuzz_every_option_of_every_command(tmp_path, hostile, capsys, monkeypatch):
    from bunker_exudyn.cli import results, validation
    from bunker_exudyn.simulation.stepping import Simulation
    from bunker_exudyn.simulation.study import Study
    from bunker_exudyn.studies.runs import sweep
    for target, name in ((Study, "run"), (Simulation, "__init__"), (sweep, "run_sweep"), (results, "animate"),
                         (validation, "run_validation")):
        monkeypatch.setattr(target, name, _stub)
    cwd = tmp_path / "cwd"  # a hostile value taken as a relative output folder lands here, not in the checkout
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    parser = cli.build_parser()
    bases = _bases(tmp_path, hostile)
    rng = random.Random(SEED)
    values = sorted(hostile)
    cases = []
    for command, base in bases.items():
        positional = 0
        for option, takes_value in _options(parser, command):
            picks = rng.sample(values, max(1, min(len(values), round(8 * SCALE)))) if takes_value else [None]
            for pick in picks:
                if option.startswith("<"):
                    argv = _replace_positional(base, command, positional, hostile[pick])
                elif pick is None:
                    argv = base + [option]
                else:
                    argv = base + [option, hostile[pick]]
                cases.append((command, option, pick, argv))
            positional += option.startswith("<")
    assert len(cases) > 300
    outcomes, failures = Counter(), []
    for command, option, pick, argv in cases:
        outcome, code, err = _run(argv, capsys)
        outcomes[outcome if outcome != "exit" else f"exit {code}"] += 1
        label = f"{command} {option}={pick!r}"
        if outcome == "hang":
            failures.append(f"{label}: no answer in 30 s")
        elif outcome == "exit" and code not in DOCUMENTED:
            failures.append(f"{label}: exit {code}: {err.strip()[:200]}")
        elif code == 2 and not (err.startswith("error: ") and err.count("\n") == 1):
            failures.append(f"{label}: exit 2 without exactly one error line: {err[:200]!r}")
        elif "Traceback" in err:
            failures.append(f"{label}: a traceback: {err[-300:]}")
    assert not failures, f"{len(failures)} of {len(cases)} cases failed ({dict(outcomes)}):\n" + "\n".join(failures[:30])
    # the tier reaches past the parser: most cases are refused, and some pass every check
    assert outcomes["exit 2"] > 0.5 * len(cases) and outcomes["would run"] > 0, dict(outcomes)

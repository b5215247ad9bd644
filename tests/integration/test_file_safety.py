"""Issue 34, classes 1 and 2: a command creates the files it writes itself.

For each command below, the files it writes are found by running it once (not from a hand
list). In a fresh folder every one of those names is then planted as a symlink to a file
outside the folder, and the command is run again. Independent truth: the files outside keep
their bytes, every written name is a regular file of the command's, no temporary is left; a
FIFO planted in a written name neither hangs the command nor is written through.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.io.safe_files import TEMP_MARK, UnsafeTarget, atomic_target, remove_stale_temporaries
from deadline import outcome_within  # tests/deadline.py
from tiny_sweep import tiny_rest_sweep  # tests/tiny_sweep.py
from figure_titles import recording_figure_titles, untitled  # tests/figure_titles.py

#: the run the other commands read: short, 40 elements (every command's files and figures are the
#: test, not the run's physics)
RUN = ["run", "step-steer", "--elements", "40", "--duration", "0.2", "--settle-s", "0.1", "--quiet"]


def _files(folder: Path) -> list[Path]:
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file() or p.is_symlink())


def _commands(folder: Path, result: Path) -> dict[str, list[str]]:
    """Every command that writes files, its output under ``folder / <name>`` (``result``: the
    run's result.h5, which the readers take; the sweep's specification lies beside its folder)."""
    r = str(result)
    return {"run": [*RUN, "--out", str(folder / "run")],
            "sweep": ["sweep", str(result.parent.parent / "spec.toml"), "--out", str(folder / "sweep"), "--workers", "0",
                      "--quiet"],
            "identify": ["identify", "--terrain", "linoleum", "--runs", r, "--validate", r, "--quiet",
                         "--out", str(folder / "identify" / "reduced.toml")],
            "fmu": ["export-fmu", "--out", str(folder / "fmu" / "bunker.fmu")],
            "csv": ["export", r, "--csv", str(folder / "csv")],
            "mat": ["export", r, "--mat", str(folder / "mat" / "result.mat")],
            "vtk": ["export", r, "--vtk", str(folder / "vtk"), "--every", "20"],
            "plots": ["plot", r, "--out", str(folder / "plots")],
            "compaction": ["compaction", r, "--out", str(folder / "compaction")],
            "report": ["report", str(result.parent), "--out", str(folder / "report" / "report.html")],
            "animate": ["animate", r, "--out", str(folder / "animate" / "run.gif"), "--max-frames", "4"]}


COMMANDS = ["run", "sweep", "identify", "fmu", "csv", "mat", "vtk", "plots", "compaction", "report",
            "animate"]


FIGURES: list[tuple[str, str]] = []  # (file, title) of every figure the first runs saved


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """Every command once (the run first; the others on its result): the files each writes, and
    the title of every figure they save (``FIGURES``)."""
    base = tmp_path_factory.mktemp("first")
    # the sweep command's specification: one point of 0.02 s (tests/tiny_sweep.py)
    (base / "spec.toml").write_text(tiny_rest_sweep("suspension.bogie_stop_angle_deg", [10.0]))
    with recording_figure_titles() as figures:
        for name, argv in _commands(base, base / "run" / "result.h5").items():
            assert main(argv) == 0, name
    FIGURES.extend(figures)
    return base


def test_every_figure_a_command_writes_has_a_title(first_run):
    """Issue 35: run, sweep, plot, compaction and animate save every figure with a title (a
    one-panel figure: its axes' title); the drive figure (power, slip, sinkage) is among them
    (validate's figures: tests/integration/test_validation_short.py)."""
    assert len(FIGURES) > 8
    assert not untitled(FIGURES), untitled(FIGURES)
    assert any("drive_slip_sinkage" in name for name, _ in FIGURES)


@pytest.mark.parametrize("command", COMMANDS)
def test_symlinks_planted_at_every_written_name_are_replaced_not_followed(first_run, tmp_path, command):
    written = _files(first_run / command)
    assert written and not [p for p in written if TEMP_MARK in p.name]
    outside = tmp_path / "outside"
    outside.mkdir()
    target = tmp_path / "target" / command
    for k, name in enumerate(written):
        victim = outside / f"victim_{k}"
        victim.write_bytes(b"outside the folder")
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        (target / name).symlink_to(victim)
    argv = _commands(tmp_path / "target", first_run / "run" / "result.h5")[command]
    assert main(argv) == 0
    for victim in outside.iterdir():
        assert victim.read_bytes() == b"outside the folder", victim
    for name in written:
        assert (target / name).is_file() and not (target / name).is_symlink(), name
    assert not [p for p in _files(target) if TEMP_MARK in p.name]


def test_a_fifo_at_a_written_name_is_refused_without_hanging(tmp_path):
    """A FIFO where a file is to be written: not opened (a writer would block until a reader
    comes), refused in one line; atomic_target never leaves its temporary."""
    fifo = tmp_path / "summary.json"
    os.mkfifo(fifo)

    def write():
        with atomic_target(fifo) as temporary:
            temporary.write_text("{}")

    outcome = [str(x) for x in outcome_within(write, catch=(UnsafeTarget,))]
    assert len(outcome) == 1 and "not a regular file" in outcome[0] and "\n" not in outcome[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_stale_temporaries_of_killed_writers_are_swept(tmp_path):
    """A temporary older than an hour (a killed writer's) is removed; a fresh one (a writer at
    work) and other files stay."""
    old = tmp_path / f".result.h5{TEMP_MARK}0123"
    fresh = tmp_path / f".plot.png{TEMP_MARK}4567"
    other = tmp_path / "result.h5"
    for p in (old, fresh, other):
        p.write_text("x")
    os.utime(old, (0, 0))
    assert remove_stale_temporaries(tmp_path) == [old]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([fresh.name, other.name])

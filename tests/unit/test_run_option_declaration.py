"""A run option is declared once (issue 32): a ``RunOptions`` field made with ``option(...)``.
Its command-line flag, the flag's range check and help, the sweep's check and, for a solver
option, the solver setting all derive from that declaration."""
from __future__ import annotations

import dataclasses

import pytest

from bunker_exudyn.cli import build_parser
from bunker_exudyn.cli.common import UsageError
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.studies.runs.sweep.spec import STUDY_OPTIONS


def _run_action(flag: str):
    run = next(a for a in build_parser()._subparsers._group_actions[0].choices.items() if a[0] == "run")[1]
    return next(a for a in run._actions if flag in a.option_strings)


@pytest.mark.parametrize("name", list(RUN_OPTION_FIELDS))
def test_every_declared_option_is_a_flag_a_sweep_option_and_checked_alike(name):
    spec = RUN_OPTION_FIELDS[name]
    flag = spec.flag or "--" + name.replace("_", "-")
    action = _run_action(flag)
    assert action.dest == name and action.default == {f.name: f.default for f in dataclasses.fields(RunOptions)}[name]
    assert STUDY_OPTIONS[name] is spec
    if spec.kind in ("float", "int") and spec.allowed.hi is not None:
        outside = spec.allowed.hi + 1
        with pytest.raises(UsageError, match=flag):
            build_parser().parse_args(["run", "rest", "--out", "x", flag, str(outside)])
        with pytest.raises(Exception, match=name):
            RunOptions(**{name: outside})
        assert spec.allowed.text() in action.help.replace("%%", "%")


def test_a_solver_option_reaches_the_solver_settings():
    solver_options = {name: spec.solver for name, spec in RUN_OPTION_FIELDS.items() if spec.solver}
    assert set(solver_options.values()) <= {f.name for f in dataclasses.fields(SolverSettings)}
    assert {"step_s", "newton_tolerance", "newton_acceleration"} <= set(solver_options)
    for name, field in solver_options.items():
        spec = RUN_OPTION_FIELDS[name]
        value = spec.allowed.lo if spec.kind == "int" else 0.5 * (spec.allowed.lo + spec.allowed.hi)
        assert getattr(RunOptions(**{name: value}).solver(), field) == value

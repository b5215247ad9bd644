"""Every default written once (issue 32): the element count of every front door is the model's
DEFAULT_ELEMENTS_PER_TRACK, the solver's step and Newton tolerance default to None everywhere (the
solver settings' own defaults then apply), and the CLI's help states the ranges the options are
checked against (read from RUN_OPTION_FIELDS, not retyped)."""
from __future__ import annotations

import argparse
import dataclasses
import inspect

import pytest

from bunker_exudyn import cli
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK, VehicleBuilder
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.runner import build_model
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.simulation.study import Study
from bunker_exudyn.studies.analysis.field_scale.footprints import FootprintSpec, OnDemand
from bunker_exudyn.studies.views.report import run_validation


def _default(function, name):
    return inspect.signature(function).parameters[name].default


def _field_default(cls, name):
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _cli_action(command: str, flag: str) -> argparse.Action:
    """The action of ``flag`` of ``command`` (``"field library"``: a subcommand's subcommand)."""
    parser = cli.build_parser()
    for word in command.split():
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[word]
    return next(a for a in parser._actions if flag in a.option_strings)


def test_every_front_door_takes_the_one_element_count():
    doors = {"VehicleBuilder": _default(VehicleBuilder.__init__, "elements_per_track"),
             "build_model": _default(build_model, "elements_per_track"),
             "Study": _field_default(Study, "elements_per_track"),
             "RunOptions": _field_default(RunOptions, "elements"),
             "Simulation.create": _default(Simulation.create, "elements"),
             "run_validation": _default(run_validation, "elements"),
             "FootprintSpec": _field_default(FootprintSpec, "elements"), "OnDemand": _field_default(OnDemand, "elements"),
             **{f"cli {c}": _cli_action(c, "--elements").default for c in ("run", "validate", "identify", "field library")}}
    gym = pytest.importorskip("bunker_exudyn.interfaces.gym_env", reason="gymnasium not installed")
    doors["BunkerEnv"] = _default(gym.BunkerEnv.__init__, "elements")
    wrong = {door: value for door, value in doors.items() if value != DEFAULT_ELEMENTS_PER_TRACK}
    assert not wrong, f"front doors with their own element count: {wrong}"


def test_solver_defaults_are_the_solver_settings_own():
    """A front door that exposes the step or the tolerance defaults to None: the study then uses
    SolverSettings' default (with the profile's), so no second number exists."""
    gym = pytest.importorskip("bunker_exudyn.interfaces.gym_env", reason="gymnasium not installed")
    for name in ("step_s", "newton_tolerance"):
        assert _default(Simulation.create, name) is None, name
        assert _default(gym.BunkerEnv.__init__, name) is None, name
        assert _cli_action("run", f"--{name.replace('_', '-')}").default is None, name
    assert RunOptions().solver() == SolverSettings()  # the authors' profile changes nothing


@pytest.mark.parametrize("flag, option", [("--elements", "elements"), ("--step-s", "step_s"),
                                          ("--newton-tolerance", "newton_tolerance"),
                                          ("--newton-acceleration", "newton_acceleration")])
def test_cli_help_states_the_declared_range(flag, option):
    assert RUN_OPTION_FIELDS[option].allowed.text() in _cli_action("run", flag).help

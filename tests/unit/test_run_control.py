"""The run-control group declared once (simulation/study.RunControl): Study.run takes it or its
fields as keywords, and refuses anything else before it builds a vehicle."""
from __future__ import annotations

import dataclasses

import pytest

import bunker_exudyn as bx
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.study import RunControl
from bunker_exudyn.studies.runs.registry import make_study


def test_run_control_is_one_declaration_on_the_face():
    assert bx.RunControl is RunControl
    assert [f.name for f in dataclasses.fields(RunControl)] == [
        "progress", "max_wall_s", "checkpoint_path", "checkpoint_every_s", "settle_cache", "stop"]
    assert RunControl().checkpoint_every_s == 30.0 and RunControl().settle_cache is None


def test_a_keyword_that_is_no_control_field_is_refused_before_the_build():
    study = make_study("rest", RunOptions(duration_s=0.1))
    with pytest.raises(TypeError, match="max_wall"):
        study.run(max_wall=10.0)


def test_any_run_option_reaches_the_stepping_api_and_sweeps(monkeypatch):
    """One declaration: every run option is a sweep's [base] option, and Simulation.create takes
    any of them through ``options`` (the study it builds carries it; the build itself is replaced
    by a stub here, the stepping API's runs are tested in tests/integration/test_stepping.py)."""
    from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS
    from bunker_exudyn.simulation.stepping import Simulation
    from bunker_exudyn.studies.runs.sweep.spec import STUDY_OPTIONS
    assert set(RUN_OPTION_FIELDS) <= set(STUDY_OPTIONS)
    built = {}
    monkeypatch.setattr(Simulation, "__init__", lambda self, study, *args, **kwargs: built.update(study=study))
    Simulation.create(options=RunOptions(newton_acceleration=3, elements=40, terrain="sandy_loam_paper",
                                         duration_s=5.0))
    study = built["study"]
    assert study.solver.newton_acceleration_memory == 3 and study.elements_per_track == 40
    assert study.terrain.soil.name == "sandy_loam_paper" and study.name == "closed-loop"

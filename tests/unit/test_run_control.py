"""The run-control group declared once (simulation/study.RunControl): Study.run takes it or its
fields as keywords, and refuses anything else before it builds a vehicle."""
from __future__ import annotations

import dataclasses

import pytest

import bunker_exudyn as bx
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.study import RunControl
from bunker_exudyn.studies.registry import make_study


def test_run_control_is_one_declaration_on_the_face():
    assert bx.RunControl is RunControl
    assert [f.name for f in dataclasses.fields(RunControl)] == [
        "progress", "max_wall_s", "checkpoint_path", "checkpoint_every_s", "settle_cache", "stop"]
    assert RunControl().checkpoint_every_s == 30.0 and RunControl().settle_cache is None


def test_a_keyword_that_is_no_control_field_is_refused_before_the_build():
    study = make_study("rest", RunOptions(duration=0.1))
    with pytest.raises(TypeError, match="max_wall"):
        study.run(max_wall=10.0)

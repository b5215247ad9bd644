"""Experiments as objects (simulation/experiments.py, studies/runs/registry.EXPERIMENTS): one table of
names, each experiment building its study from the run options as the if/elif chains did."""
from __future__ import annotations

import numpy as np
import pytest

import bunker_exudyn as bx
from bunker_exudyn.simulation.experiments import MANOEUVRES, Rest, StepSteer, Straight
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.study import StudyError, rest_inputs, step_steer_inputs, straight_inputs
from bunker_exudyn.studies.runs import identification, validation
from bunker_exudyn.studies.runs.registry import EXPERIMENTS, STUDY_NAMES, make_study


def _same_inputs(a, b) -> None:
    np.testing.assert_array_equal(a.time_s, b.time_s)
    np.testing.assert_array_equal(a.right_rad_per_s, b.right_rad_per_s)
    np.testing.assert_array_equal(a.left_rad_per_s, b.left_rad_per_s)


def test_one_table_names_every_study_and_each_builds_its_own():
    assert STUDY_NAMES == ("rest", "straight", "step-steer", "pivot-turn", "identification", *validation.CASE_NAMES)
    assert set(EXPERIMENTS) == set(STUDY_NAMES)
    for name in STUDY_NAMES:
        study = make_study(name, RunOptions(duration_s=0.5))
        assert study.name == name and study.duration_s == 0.5
    assert EXPERIMENTS["identification"] is identification.IDENTIFICATION
    assert EXPERIMENTS["fig20"] is validation.VALIDATION_CASES["fig20"]
    with pytest.raises(ValueError, match="unknown study 'drift' \\(one of rest, straight"):
        make_study("drift")


def test_manoeuvres_command_what_they_say():
    """Each manoeuvre's inputs are the input functions' at its defaults and at the options'
    values (the options win), with the defaults the CLI documents."""
    _same_inputs(make_study("rest").inputs, rest_inputs(1.0))
    _same_inputs(make_study("straight").inputs, straight_inputs(10.0, 5.0, start_s=0.2))
    _same_inputs(make_study("straight", RunOptions(sprocket_speed_rad_per_s=4.0, duration_s=2.0)).inputs,
                 straight_inputs(4.0, 2.0, start_s=0.2))
    _same_inputs(make_study("step-steer").inputs, step_steer_inputs(0.5, 1.0, 10.0, start_s=1.0))
    _same_inputs(make_study("pivot-turn").inputs, step_steer_inputs(0.0, 1.0, 10.0, start_s=1.0))
    _same_inputs(make_study("pivot-turn", RunOptions(omega_rad_per_s=-0.5)).inputs,
                 step_steer_inputs(0.0, -0.5, 10.0, start_s=1.0))
    assert make_study("pivot-turn").description == "pivot-turn, commanded V = 0 m/s and omega = 1 rad/s at t = 1 s"
    # an experiment object of one's own, without a name in the table
    mine = StepSteer(name="slow-turn", v_m_per_s=0.2, omega_rad_per_s=0.4, start_s=0.5)
    study = mine.study(RunOptions(duration_s=3.0))
    assert study.name == "slow-turn"
    _same_inputs(study.inputs, step_steer_inputs(0.2, 0.4, 3.0, start_s=0.5))
    assert set(MANOEUVRES) == {"rest", "straight", "step-steer", "pivot-turn"}


def test_recorded_inputs_replace_a_manoeuvres_timeline(tmp_path):
    speeds = tmp_path / "speeds.csv"
    speeds.write_text("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,2,3\n2,2,3\n")
    study = make_study("straight", RunOptions(inputs=str(speeds)))
    assert study.duration_s == 2.0 and study.description == f"recorded sprocket speeds from {speeds}"
    assert study.inputs.right_rad_per_s[-1] == 2.0 and study.inputs.left_rad_per_s[-1] == 3.0


def test_paper_timeline_options_are_refused_by_manoeuvres():
    for experiment in (Rest(), Straight(), identification.IDENTIFICATION):
        with pytest.raises(StudyError, match="lead_in_s \\(--lead-in-s\\) applies to the paper's studies only"):
            experiment.study(RunOptions(lead_in_s=1.0))


def test_the_experiments_are_on_the_packages_face():
    assert bx.EXPERIMENTS is EXPERIMENTS
    assert bx.StepSteer is StepSteer and bx.Straight is Straight and bx.Rest is Rest
    assert bx.StepSteer(v_m_per_s=0.3).study(bx.RunOptions(duration_s=1.0)).duration_s == 1.0

"""Issue 32: one Simulation(experiment, parameters, solver=..., elements_per_track=...,
control=...) that builds, settles and runs, or steps: its run is the study's run bit for bit
(the CLI, sweeps and the validation report run through it), and a simulation is run or stepped,
not both."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import bunker_exudyn as bx


def test_a_simulation_of_an_experiment_runs_as_its_study(tmp_path):
    experiment = bx.StepSteer(v_m_per_s=0.3, omega_rad_per_s=0.5, start_s=0.02)
    parameters = bx.ParameterSet.load().updated({"chassis.mass_kg": 120.0})
    options = bx.RunOptions(duration_s=0.06, settle_s=0.05)
    solver = bx.SolverSettings(step_s=1.5e-3)
    progress = []
    sim = bx.Simulation(experiment, parameters, options=options, solver=solver, elements_per_track=40,
                        control=bx.RunControl(progress=lambda t, wall: progress.append(t)))
    assert sim.time_s == 0.0  # nothing is built before it is needed
    result = sim.run()
    assert result.completed, result.status
    # what each keyword sets reaches the run
    assert result.attributes["elements_per_track"] == 40
    assert result.attributes["solver_settings"]["step_s"] == 1.5e-3
    # the vehicle is 180 kg (Table A.2) with its chassis' mass replaced by 120 kg
    assert result.attributes["total_mass_kg"] == pytest.approx(180.0 - bx.load_vehicle().chassis.mass_kg + 120.0, abs=1e-3)
    assert progress and progress[-1] == pytest.approx(0.06, abs=0.011)
    # the same study through Study.run: every channel bit for bit
    study = replace(experiment.study(options, parameters), solver=solver, elements_per_track=40)
    reference = study.run()
    assert sorted(result.channels) == sorted(reference.channels)
    for name, values in reference.channels.items():
        np.testing.assert_array_equal(result[name], values, err_msg=name)
    assert sim.result() is result and sim.settled_state == "computed"
    with pytest.raises(RuntimeError, match="create another"):
        sim.step(0.01, v_m_per_s=0.1)
    with pytest.raises(RuntimeError, match="run already"):
        sim.run()


def test_a_stepped_simulation_is_not_run_and_bad_experiments_are_refused(params):
    study = bx.Rest().study(bx.RunOptions(duration_s=0.05, settle_s=0.02, elements=40))
    sim = bx.Simulation(study)
    sim.step(0.01, v_m_per_s=0.0)
    assert sim.time_s == pytest.approx(0.01)
    with pytest.raises(RuntimeError, match="stepped or run already"):
        sim.run()
    sim.close()
    with pytest.raises(TypeError, match="neither an experiment"):
        bx.Simulation("step-steer")
    with pytest.raises(TypeError, match="has its parameters and options already"):
        bx.Simulation(study, bx.ParameterSet.load())
    assert bx.Simulation(bx.EXPERIMENTS["pivot-turn"], options=bx.RunOptions(elements=40)).study.elements_per_track == 40

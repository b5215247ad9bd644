"""The stepping API runs the same model as the studies (short horizons, N = 40).

Independent truths: (1) integrating in control-period chunks gives the trajectory of one solve
to the end (within the solver tolerance); (2) a controller holding a step command gives the
study result of the same input (tolerance: the study's 1 ns input ramp, see below); (3) a run
stopped by the solver keeps its data and reports the time.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from result_tree import loads_as_a_tree  # tests/result_tree.py

from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.runner import Runner, build_model
from bunker_exudyn.simulation.solver import SimulationDiverged
from bunker_exudyn.simulation.study import Study, straight_inputs
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain

N = 40
SETTLE_S = 0.1


@pytest.fixture(scope="module")
def terrain():
    return FlatTerrain(load_soil("linoleum"))


def _state(mbs) -> np.ndarray:
    return np.concatenate([mbs.systemData.GetODE2Coordinates(), mbs.systemData.GetODE2Coordinates_t()])


def _largest_differences(result: dict, reference: dict) -> tuple[float, float]:
    """Largest position [m] and velocity [m/s] differences, the reference interpolated to the
    result's sample times (after a step cut a run's samples leave the 1 ms grid)."""
    def on_result_times(name):
        return np.column_stack([np.interp(result["time_s"], reference["time_s"], c) for c in reference[name].T])
    return tuple(float(np.abs(on_result_times(name) - result[name]).max())
                 for name in ("chassis/position_m", "chassis/velocity_m_per_s"))


def test_chunked_advance_agrees_with_one_solve(params, terrain):
    """Chunks restart Exudyn's adaptive step control (a step cut before a chunk boundary does not
    carry over), so the step sequences differ; the trajectories agree to the solver's error level
    (tolerances 1 mm, 0.02 m/s, i.e. 0.5 % of the 0.2 m travelled and 3 % of the speed)."""
    drive = straight_inputs(8.0, 0.3, start_s=0.05).filtered(params.drive.speed_filter_cutoff_Hz)
    finals = []
    for chunks in ([0.3], list(np.arange(1, 16) * 0.02)):
        sc, mbs, model = build_model(params, terrain, drive, N)
        runner = Runner(mbs, model, drive, horizon_s=0.3, record_element_fields=False)
        for t in chunks:
            assert runner.advance(float(t))
        channels, stats, status, _ = runner.finish(0.3)
        assert status == "completed"
        assert mbs.systemData.GetTime() == pytest.approx(0.3, abs=1e-12)
        finals.append(channels)
    one, chunked = finals
    dq, dv = _largest_differences(chunked, one)
    print(f"chunked - one solve: position {dq:.2e} m, velocity {dv:.2e} m/s")
    # measured 0.24 mm (0.1 % of the 0.2 m travelled): the start-up drop is where steps are cut
    assert dq < 1e-3 and dv < 2e-2


def test_held_command_reproduces_the_study_with_the_same_input(params, terrain):
    """The study input steps to 6 rad/s over 1 ns at t = 0.1 s where the controller's zero-order
    hold steps instantly, and the chunks restart the step control: tolerances as for chunking."""
    eps = 1e-9
    profile = SprocketSpeedProfile(np.array([0.0, 0.1, 0.1 + eps, 0.3]), np.array([0, 0, 6.0, 6.0]),
                                   np.array([0, 0, 6.0, 6.0]), "step to 6 rad/s at 0.1 s")
    study = Study("straight", params, terrain, profile, duration_s=0.3, elements_per_track=N, settle_s=SETTLE_S,
                  record_element_fields=False)
    reference = study.run()
    sim = Simulation(replace(study, name="closed-loop"))
    assert sim.time_s == pytest.approx(0.0, abs=1e-12)
    for _ in range(5):
        sim.step(0.02, sprocket_rad_per_s=(0.0, 0.0))
    while sim.time_s < 0.3 - 1e-9:
        sim.step(0.02, sprocket_rad_per_s=(6.0, 6.0))
    result = sim.result()
    assert result.completed, result.status
    assert result["time_s"][0] == 0.0 and result["time_s"][-1] == pytest.approx(0.3)
    dq, dv = _largest_differences(result.channels, reference.channels)
    print(f"stepping - study: position {dq:.2e} m, velocity {dv:.2e} m/s")
    assert dq < 1e-3 and dv < 2e-2
    assert result["inputs/command_sprocket_speed_right_rad_per_s"][-1] == 6.0
    obs = sim.observe()
    assert obs.time_s == pytest.approx(0.3)
    assert obs.position_m == pytest.approx(reference["chassis/position_m"][-1], abs=1e-3)
    assert obs.sprocket_speed_rad_per_s[0] == pytest.approx(6.0, rel=0.02)
    assert obs.track_slip[0] == pytest.approx(obs.track_slip[1], abs=0.02)  # straight: equal slip
    sim.close()


def test_saved_run_reopens_in_the_study_format(params, terrain, tmp_path):
    sim = Simulation(Study("closed-loop", params, terrain, straight_inputs(0.0, 0.1), duration_s=0.1,
                           elements_per_track=N, settle_s=SETTLE_S, record_element_fields=False))
    sim.step(0.05, v_m_per_s=0.3, omega_rad_per_s=0.0)
    path = sim.save(tmp_path / "closed_loop.h5")
    back = Result.from_hdf5(path)
    assert back.completed
    assert back["time_s"][-1] == pytest.approx(0.05)
    for name in ("chassis/position_m", "imu/angular_rate_rad_per_s", "right/sprocket_torque_N_m",
                 "inputs/command_v_m_per_s", "ground/normal_force_N"):
        assert len(back[name]) == len(back["time_s"]), name
    assert back.attributes["inputs_source"].startswith("controller in the loop")
    assert "vehicle_parameters_sha256" in back.attributes
    loads_as_a_tree(path, back)



def test_a_stopped_run_raises_and_keeps_its_data(params, terrain, tmp_path):
    sim = Simulation(Study("closed-loop", params, terrain, straight_inputs(0.0, 0.1), duration_s=0.1,
                           elements_per_track=N, settle_s=SETTLE_S, record_element_fields=False))
    sim.step(0.02, v_m_per_s=0.2, omega_rad_per_s=0.0)
    sim.runner.max_wall_s = 0.0  # the next pre-step stops the solver
    with pytest.raises(SimulationDiverged, match="wall-time limit"):
        sim.step(0.02, v_m_per_s=0.2, omega_rad_per_s=0.0)
    with pytest.raises(SimulationDiverged, match="already stopped"):
        sim.step(0.02, v_m_per_s=0.2, omega_rad_per_s=0.0)
    result = sim.result()
    assert result.status.startswith("diverged at t = 0.02")
    assert result["time_s"][-1] >= 0.02 - 1e-9
    assert Result.from_hdf5(sim.save(tmp_path / "stopped.h5")).status == result.status


def test_a_run_that_diverges_at_its_first_step_saves_what_there_is(params, terrain, tmp_path):
    """Issue 34, class 5: a run that diverges at t = 0 (here a 1e18 N load on the chassis, no
    settling) still saves: a result file with its status and the samples there are."""
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition

    def blow_up(mbs, model):
        marker = mbs.AddMarker(MarkerNodePosition(nodeNumber=model.chassis_node))
        mbs.AddLoad(LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 1e18]))

    sim = Simulation(Study("closed-loop", params, terrain, straight_inputs(0.0, 0.1), duration_s=0.1,
                           elements_per_track=N, settle_s=0.0, record_element_fields=False), customise=blow_up)
    with pytest.raises(SimulationDiverged):
        sim.step(0.01, v_m_per_s=0.0)
    assert sim.time_s < 1e-3
    saved = Result.from_hdf5(sim.save(tmp_path / "diverged.h5"))
    assert saved.status.startswith("diverged at t = 0.0"), saved.status
    assert "time_s" in saved.channels


def test_bad_step_arguments_raise_value_errors(params, terrain):
    sim = Simulation(Study("closed-loop", params, terrain, straight_inputs(0.0, 0.1), duration_s=0.1,
                           elements_per_track=N, settle_s=0.0, record_element_fields=False))
    for duration in (0.0, -1.0, float("nan"), True):  # a boolean is not a duration (it ran 1 s, issue 18)
        with pytest.raises(ValueError, match="duration_s"):
            sim.step(duration, v_m_per_s=0.1)
    with pytest.raises(ValueError, match="v_m_per_s"):
        sim.step(0.01, v_m_per_s=9.0)
    sim.close()
    with pytest.raises(RuntimeError, match="closed"):
        sim.step(0.01, v_m_per_s=0.1)


def test_plot_makes_every_figure_from_a_saved_stepping_result(params, terrain, tmp_path):
    """``bunker-exudyn plot`` on the stepping API's save(): the manoeuvre, drive (power, slip,
    sinkage), ground-reaction and sprocket-speed figures, in the format asked for, with no figure of the run
    itself made before."""
    from bunker_exudyn.cli import main
    sim = Simulation(Study("closed-loop", params, terrain, straight_inputs(0.0, 0.1), duration_s=0.1,
                           elements_per_track=N, settle_s=SETTLE_S, record_element_fields=False))
    sim.step(0.05, v_m_per_s=0.3, omega_rad_per_s=0.0)
    path = sim.save(tmp_path / "run" / "result.h5")
    assert main(["plot", str(path), "--out", str(tmp_path / "figures"), "--format", "pdf", "--dpi", "72"]) == 0
    made = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert made == ["drive_slip_sinkage.pdf", "ground_reaction.pdf", "manoeuvre.pdf", "sprocket_speeds.pdf"]
    assert all((tmp_path / "figures" / name).read_bytes().startswith(b"%PDF") for name in made)
    # the report makes the figures of a folder that has none, with captions saying what they show
    report = tmp_path / "report.html"
    assert main(["report", str(path.parent), "--out", str(report)]) == 0
    page = report.read_text()
    assert page.count("<img") == 4 and "no-slip kinematic prediction" in page and "weight m g" in page
    assert "the slip of each track" in page
    assert not list(path.parent.glob("*.png"))  # nothing written into the run's folder

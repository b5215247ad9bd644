"""The exported FMUs simulated in fmpy (an FMI 2.0 master).

Independent truth: the reduced model's FMU through a 5 s step steer gives the trajectory of
ReducedSimulation stepped with the same held commands, to 1e-9; the full model's FMU runs a short
horizon and reads the weight on its IMU at rest.

Each simulation runs in its own process: a pythonfmu FMU cannot be instantiated again in a
process after its first instance was freed (pythonfmu issue #228, open in 0.7), and fmpy frees it
at the end of ``simulate_fmu``.
"""
from __future__ import annotations

import pickle
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest
from native_crash import run_once_more_after_a_signal  # tests/native_crash.py

from bunker_exudyn.interfaces.fmu import export_fmu
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation

STEP_S = 0.01


def simulate_fmu(fmu, **options) -> np.ndarray:
    """fmpy.simulate_fmu(fmu, **options) in a fresh Python process; its result array (a process
    killed by a signal is started once more, with a warning: tests/native_crash.py)."""
    script = textwrap.dedent('''\
        import pickle, sys
        from fmpy import simulate_fmu
        fmu, options, out = pickle.loads(sys.stdin.buffer.read())
        result = simulate_fmu(fmu, **options)
        print("simulated", flush=True)
        with open(out, "wb") as f:
            pickle.dump(result, f)
        print("written", flush=True)
        ''')
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "result.pickle"
        done = run_once_more_after_a_signal([sys.executable, "-c", script], "the fmpy process",
                                            input=pickle.dumps((str(fmu), options, str(out))), capture_output=True,
                                            timeout=300)
        assert done.returncode == 0, done.stderr.decode()[-2000:]
        return pickle.loads(out.read_bytes())


@pytest.fixture(scope="module")
def reduced_fmu(tmp_path_factory):
    return export_fmu("reduced", tmp_path_factory.mktemp("fmu") / "bunker_reduced.fmu")


def _reference(v: float, omega_after: float, step_at_s: float, end_s: float):
    sim = ReducedSimulation(load_reduced_parameters("linoleum"))
    rows = [sim.observe()]
    while sim.time_s < end_s - 1e-9:
        sim.step(STEP_S, v_m_per_s=v, omega_rad_per_s=omega_after if sim.time_s >= step_at_s - 1e-9 else 0.0)
        rows.append(sim.observe())
    return rows


def test_fmu_step_steer_matches_the_reduced_simulation(reduced_fmu):
    """5 s step steer: V = 0.5 m/s from 0, omega = 1 rad/s from t = 1 s (on a communication point,
    so fmpy's input event and the reference's held command switch at the same instant)."""
    inputs = np.array([(0.0, 0.5, 0.0), (1.0, 0.5, 0.0), (1.0, 0.5, 1.0), (5.0, 0.5, 1.0)],
                      dtype=[("time", float), ("v_cmd_m_per_s", float), ("omega_cmd_rad_per_s", float)])
    outputs = ["position_x_m", "position_y_m", "yaw_rad", "velocity_vehicle_x_m_per_s", "imu_angular_rate_z_rad_per_s",
               "sprocket_speed_right_rad_per_s", "sprocket_torque_left_N_m", "track_slip_right"]
    run = simulate_fmu(str(reduced_fmu), stop_time=5.0, step_size=STEP_S, output_interval=STEP_S, input=inputs,
                       output=outputs)
    reference = _reference(0.5, 1.0, 1.0, 5.0)
    t_ref = np.array([o.time_s for o in reference])
    k = np.searchsorted(t_ref, run["time"] - 1e-9)  # the FMU's output rows on the reference's times
    np.testing.assert_allclose(t_ref[k], run["time"], atol=1e-9)
    expected = {
        "position_x_m": [o.position_m[0] for o in reference], "position_y_m": [o.position_m[1] for o in reference],
        "yaw_rad": [o.yaw_rad for o in reference], "velocity_vehicle_x_m_per_s": [o.forward_speed_m_per_s for o in reference],
        "imu_angular_rate_z_rad_per_s": [o.imu_angular_rate_rad_per_s[2] for o in reference],
        "sprocket_speed_right_rad_per_s": [o.sprocket_speed_rad_per_s[0] for o in reference],
        "sprocket_torque_left_N_m": [o.sprocket_torque_N_m[1] for o in reference],
        "track_slip_right": [np.nan_to_num(o.track_slip[0]) for o in reference]}
    for name, values in expected.items():
        np.testing.assert_allclose(run[name], np.asarray(values)[k], rtol=0, atol=1e-9, err_msg=name)
    assert run["yaw_rad"][-1] > 2.0  # it did turn (left, positive yaw)


def test_fmu_parameters_and_sprocket_commands(reduced_fmu):
    inputs = np.array([(0.0, 4.0, 2.0), (1.0, 4.0, 2.0)],
                      dtype=[("time", float), ("sprocket_right_cmd_rad_per_s", float), ("sprocket_left_cmd_rad_per_s", float)])
    run = simulate_fmu(str(reduced_fmu), stop_time=1.0, step_size=0.05, output_interval=0.05, input=inputs,
                       start_values={"sprocket_command": True, "start_x_m": 2.0, "start_yaw_rad": 0.5,
                                     "terrain": "sandy_loam_paper"}, output=["position_x_m", "yaw_rad"])
    sim = ReducedSimulation(load_reduced_parameters("sandy_loam_paper"), (2.0, 0.0, 0.5))
    for _ in range(20):
        sim.step(0.05, sprocket_rad_per_s=(4.0, 2.0))
    assert run["position_x_m"][0] == 2.0
    assert run["position_x_m"][-1] == pytest.approx(sim.observe().position_m[0], abs=1e-9)
    assert run["yaw_rad"][-1] == pytest.approx(sim.observe().yaw_rad, abs=1e-9)
    assert run["yaw_rad"][-1] > 0.5  # right faster than left: a left turn




def test_full_model_fmu_runs_a_short_horizon(tmp_path):
    """0.1 s of driving at V = 0.5 m/s (N = 40, settled 0.4 s): the FMU starts at rest with +g on
    its IMU (1 %: the settling residual, as tests/integration/test_gym_full.py) and the sprockets
    follow the command through the robot's speed filter (both forward, equal: straight)."""
    fmu = export_fmu("full", tmp_path / "bunker_full.fmu")
    inputs = np.array([(0.0, 0.5), (0.1, 0.5)], dtype=[("time", float), ("v_cmd_m_per_s", float)])
    run = simulate_fmu(fmu, stop_time=0.1, step_size=0.02, output_interval=0.02, input=inputs,
                       start_values={"elements": 40, "settle_s": 0.4},
                       output=["imu_specific_force_z_m_per_s2", "sprocket_speed_right_rad_per_s",
                               "sprocket_speed_left_rad_per_s", "position_x_m", "yaw_rad"])
    assert len(run) == 6 and run["time"][-1] == pytest.approx(0.1)
    assert run["imu_specific_force_z_m_per_s2"][0] == pytest.approx(9.81, rel=0.01)
    right, left = run["sprocket_speed_right_rad_per_s"], run["sprocket_speed_left_rad_per_s"]
    assert right[-1] > 1.0 and right[-1] == pytest.approx(left[-1], rel=0.02)
    assert abs(run["yaw_rad"][-1]) < 1e-3

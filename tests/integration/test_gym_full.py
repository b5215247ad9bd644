"""The Gymnasium environment and the ROS mapping on the full multibody model (N = 40), and the
stepping API's access to the Exudyn system.

Independent truths: Gymnasium's checker; a reset after the first restores the settled state (not a
new settling); at rest the IMU's specific force is +g up within 1 % (the residual of the 0.4 s
settling's decaying bounce, measured 0.5 %), and a left-turn command gives a positive yaw rate
(REP 103); a payload added through ``customise`` raises the ground reaction by its weight.
"""
from __future__ import annotations

import warnings

import exudyn.itemInterface as eii
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from bunker_exudyn.interfaces import ros
from bunker_exudyn.interfaces.gym_env import FULL_ID
from bunker_exudyn.simulation.stepping import Simulation

N, SETTLE_S = 40, 0.4


@pytest.fixture(scope="module")
def env():
    environment = gymnasium.make(FULL_ID, elements=N, settle_s=SETTLE_S, control_period_s=0.02,
                                 render_mode="rgb_array").unwrapped
    yield environment
    environment.close()


def test_check_env_passes_for_the_full_model(env):
    with warnings.catch_warnings():
        # unbounded physical signals and actions in physical units (see tests/unit/test_gym_env.py)
        warnings.filterwarnings("ignore", message=".*infinity.*")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env, skip_render_check=False)


def test_reset_restores_the_settled_state_and_the_imu_reads_g(env):
    obs, _ = env.reset(seed=3)
    assert env.sim.settled_state.startswith("restored from")  # fast reset: no new settling
    imu = ros.imu(env.last_observation)
    g = 9.81
    assert imu["linear_acceleration"]["z"] == pytest.approx(g, rel=0.01)
    assert abs(imu["linear_acceleration"]["x"]) < 0.02 * g and abs(imu["linear_acceleration"]["y"]) < 0.02 * g
    # observed is the chassis node (its centre of mass), 38 mm ahead of the start pose's origin V
    x0, y0, _ = env.path.start_pose()
    assert 0.0 < obs["position_m"][0] - x0 < 0.05 and abs(obs["position_m"][1] - y0) < 1e-3


def test_a_left_turn_command_gives_a_positive_yaw_rate(env):
    env.reset(seed=0)
    for _ in range(10):  # 0.2 s of (V, omega) = (0, 1 rad/s): a pivot to the left
        obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    odom = ros.odometry(env.last_observation)
    assert odom["twist"]["twist"]["angular"]["z"] > 0.05
    assert obs["imu_angular_rate_rad_per_s"][2] > 0.05
    assert obs["sprocket_speed_rad_per_s"][0] > 0.0 > obs["sprocket_speed_rad_per_s"][1]  # right forward, left back


def test_customise_adds_a_payload_that_the_ground_carries():
    payload_N = 200.0
    markers = []

    def payload(mbs, model):
        marker = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=model.chassis_node))
        markers.append(mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, -payload_N])))

    sim = Simulation.create(elements=N, settle_s=SETTLE_S, customise=payload)
    sim.step(0.2, v_m_per_s=0.0, omega_rad_per_s=0.0)
    result = sim.result()
    assert sim.exudyn_system.GetLoad(markers[0])["loadVector"][2] == -payload_N
    assert result.attributes["customised_by"].endswith("payload")
    weight = result.attributes["total_mass_kg"] * 9.81
    fz = result["ground/normal_force_N"]
    # the payload is 11 % of the weight; 0.5 % as the rest test's settling residual (measured 0.02 %)
    assert fz.mean() == pytest.approx(weight + payload_N, rel=5e-3)
    sim.close()

"""ROS 2 message mapping (bunker_exudyn.interfaces.ros) against REP 103 / REP 105 conventions.

Independent truths: a quaternion built from roll/pitch/yaw rotates vectors as the matrix
Rz(yaw) Ry(pitch) Rx(roll) does (and the recorder's rpy_from_matrix gets the angles back);
a left turn of the reduced model (omega > 0) gives a positive yaw rate in the odometry twist and
the IMU; at rest the accelerometer reads +g on z (specific force, REP 145).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.interfaces import ros
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.simulation.recorder import rpy_from_matrix
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.stepping import ImuNoise


def _rotate(q: dict, v: np.ndarray) -> np.ndarray:
    """v rotated by the unit quaternion q (Hamilton, q v q*)."""
    w, u = q["w"], np.array([q["x"], q["y"], q["z"]])
    return 2.0 * (u @ v) * u + (w * w - u @ u) * v + 2.0 * w * np.cross(u, v)


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.1, -0.2, 0.3), (-0.4, 0.3, 2.9), (0.05, 1.2, -1.7)])
def test_quaternion_is_the_rpy_rotation(rpy):
    q = ros.quaternion_from_rpy(*rpy)
    assert math.isclose(sum(c * c for c in q.values()), 1.0, abs_tol=1e-14)
    rot = ros.rotation_from_rpy(np.array(rpy))
    for v in np.eye(3):
        np.testing.assert_allclose(_rotate(q, v), rot @ v, atol=1e-14)
    np.testing.assert_allclose(rpy_from_matrix(rot), rpy, atol=1e-12)


def _sim() -> ReducedSimulation:
    return ReducedSimulation(load_reduced_parameters("linoleum"))


def test_at_rest_the_imu_reads_plus_g_up():
    sim = _sim()
    sim.step(0.5, v_m_per_s=0.0, omega_rad_per_s=0.0)
    msg = ros.imu(sim.observe())
    assert msg["header"]["frame_id"] == ros.IMU_FRAME
    assert msg["linear_acceleration"]["z"] == pytest.approx(9.81, abs=0.01)
    assert msg["orientation_covariance"][0] == -1.0  # no orientation estimate


def test_a_left_turn_has_a_positive_yaw_rate_and_forward_driving_positive_x():
    sim = _sim()
    sim.step(2.0, v_m_per_s=0.4, omega_rad_per_s=0.5)
    obs = sim.observe()
    odom, imu = ros.odometry(obs), ros.imu(obs)
    assert odom["header"]["frame_id"] == "odom" and odom["child_frame_id"] == "base_link"
    assert odom["twist"]["twist"]["angular"]["z"] > 0.3
    assert imu["angular_velocity"]["z"] > 0.3
    assert odom["twist"]["twist"]["linear"]["x"] > 0.2
    # heading turned left: the quaternion's yaw is the observation's, and positive
    q = odom["pose"]["pose"]["orientation"]
    yaw = math.atan2(2 * (q["w"] * q["z"] + q["x"] * q["y"]), 1 - 2 * (q["y"] ** 2 + q["z"] ** 2))
    assert yaw == pytest.approx(obs.yaw_rad, abs=1e-12) and yaw > 0.0
    assert odom["pose"]["pose"]["position"]["y"] > 0.0  # a left turn from heading +x moves to +y


def test_twist_round_trip_and_refusals():
    assert ros.command_from_twist(ros.twist(0.5, -0.3)) == (0.5, -0.3)
    with pytest.raises(ValueError, match="linear.y"):
        ros.command_from_twist({"linear": {"x": 0.1, "y": 0.2, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}})
    with pytest.raises(ValueError, match="finite"):
        ros.command_from_twist({"linear": {"x": float("nan")}, "angular": {"z": 0.0}})
    with pytest.raises(ValueError, match="expected"):
        ros.command_from_twist({"linear": 3})


def test_stamp_sprocket_joints_and_covariances():
    assert ros.stamp(1.25, offset_s=100.0) == {"sec": 101, "nanosec": 250_000_000}
    sim = _sim()
    sim.step(0.2, sprocket_rad_per_s=(3.0, 2.0))
    obs = sim.observe()
    joints = ros.sprocket_joint_state(obs)
    assert joints["name"] == list(ros.SPROCKET_JOINTS)
    assert joints["velocity"] == list(obs.sprocket_speed_rad_per_s)
    msg = ros.imu(obs, ImuNoise(gyro_white_rad_per_s=0.01, accel_white_m_per_s2=0.1))
    assert msg["angular_velocity_covariance"][0] == pytest.approx(1e-4)
    assert msg["linear_acceleration_covariance"][8] == pytest.approx(1e-2)

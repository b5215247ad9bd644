"""The stepping API's observation and command as ROS 2 messages, as plain dictionaries.

No ROS install is needed: each function returns a nested ``dict`` whose keys are the field
names of the ROS 2 message, so a ROS node copies it into the message (for example with
``rosidl_runtime_py.set_message.set_message_fields``) and a test checks it without ROS.

Frames (REP 103 / REP 105): the world frame of the simulation is ``odom`` (x east/forward at
start, y left, z up; the robot's odometry frame, continuous, no jumps); the vehicle frame is
``base_link`` (x forward, y left, z up, at the chassis reference point); the IMU frame is
``imu_link`` (aligned with ``base_link``, at the IMU point). Mapping:

==========================  ==========================================================
message                     from
==========================  ==========================================================
``nav_msgs/Odometry``       pose = chassis position and roll/pitch/yaw in ``odom``;
                            twist = velocity and angular velocity in ``base_link``
                            (REP 105: the twist of an odometry message is in the child frame)
``sensor_msgs/Imu``         angular_velocity = gyroscope, linear_acceleration = specific force
                            (reads +g on z at rest, as a real accelerometer and REP 145);
                            no orientation estimate (``orientation_covariance[0] = -1``)
``sensor_msgs/JointState``  the sprockets: speed relative to the chassis and chain torque
``geometry_msgs/Twist``     command: ``linear.x`` = V [m/s], ``angular.z`` = omega [rad/s]
==========================  ==========================================================

Covariances are zero-filled (the simulated truth is exact; the IMU error model is in
:class:`~bunker_exudyn.simulation.stepping.ImuNoise`, whose white-noise variances fill the IMU
covariances when given).
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.physics.kinematics import rotation_from_rpy  # noqa: F401  (re-exported: ros.rotation_from_rpy)
from bunker_exudyn.simulation.stepping import ImuNoise, Observation

#: Frame ids (REP 105).
ODOM_FRAME, BASE_FRAME, IMU_FRAME = "odom", "base_link", "imu_link"
#: Joint names of the sprockets in ``sensor_msgs/JointState`` (right, left).
SPROCKET_JOINTS = ("right_sprocket_joint", "left_sprocket_joint")


def quaternion_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> dict[str, float]:
    """Unit quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll) (REP 103 roll/pitch/yaw)."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return {"x": sr * cp * cy - cr * sp * sy, "y": cr * sp * cy + sr * cp * sy,
            "z": cr * cp * sy - sr * sp * cy, "w": cr * cp * cy + sr * sp * sy}


def stamp(time_s: float, offset_s: float = 0.0) -> dict[str, int]:
    """``builtin_interfaces/Time`` of simulation time ``time_s`` plus ``offset_s`` [s]."""
    total_ns = round((time_s + offset_s) * 1e9)
    return {"sec": total_ns // 1_000_000_000, "nanosec": total_ns % 1_000_000_000}


def _vector(v) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _header(obs: Observation, frame_id: str, offset_s: float) -> dict:
    return {"stamp": stamp(obs.time_s, offset_s), "frame_id": frame_id}


def odometry(obs: Observation, stamp_offset_s: float = 0.0) -> dict:
    """``nav_msgs/Odometry`` of the ground truth: pose in ``odom``, twist in ``base_link``."""
    body_rates = rotation_from_rpy(obs.rpy_rad).T @ np.asarray(obs.angular_velocity_rad_per_s, dtype=float)
    return {
        "header": _header(obs, ODOM_FRAME, stamp_offset_s), "child_frame_id": BASE_FRAME,
        "pose": {"pose": {"position": _vector(obs.position_m), "orientation": quaternion_from_rpy(*obs.rpy_rad)},
                 "covariance": [0.0] * 36},
        "twist": {"twist": {"linear": _vector(obs.velocity_vehicle_m_per_s), "angular": _vector(body_rates)},
                  "covariance": [0.0] * 36},
    }


def imu(obs: Observation, noise: ImuNoise | None = None, stamp_offset_s: float = 0.0) -> dict:
    """``sensor_msgs/Imu`` of the IMU signals (specific force: +g on z at rest); covariances are
    the white-noise variances of ``noise`` on the diagonal (zero without)."""
    gyro_var = 0.0 if noise is None else noise.gyro_white_rad_per_s ** 2
    accel_var = 0.0 if noise is None else noise.accel_white_m_per_s2 ** 2
    return {
        "header": _header(obs, IMU_FRAME, stamp_offset_s),
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [-1.0] + [0.0] * 8,  # no orientation estimate (sensor_msgs/Imu)
        "angular_velocity": _vector(obs.imu_angular_rate_rad_per_s),
        "angular_velocity_covariance": list(np.diag([gyro_var] * 3).ravel()),
        "linear_acceleration": _vector(obs.imu_specific_force_m_per_s2),
        "linear_acceleration_covariance": list(np.diag([accel_var] * 3).ravel()),
    }


def sprocket_joint_state(obs: Observation, stamp_offset_s: float = 0.0) -> dict:
    """``sensor_msgs/JointState`` of the two sprockets (speed relative to the chassis [rad/s],
    chain torque [N m]; no angle is observed, so ``position`` is empty)."""
    return {"header": _header(obs, BASE_FRAME, stamp_offset_s), "name": list(SPROCKET_JOINTS), "position": [],
            "velocity": [float(w) for w in obs.sprocket_speed_rad_per_s],
            "effort": [float(t) for t in obs.sprocket_torque_N_m]}


def twist(v_m_per_s: float, omega_rad_per_s: float) -> dict:
    """``geometry_msgs/Twist`` of a (V, omega) command (base_link: x forward, yaw about z up)."""
    return {"linear": _vector((v_m_per_s, 0.0, 0.0)), "angular": _vector((0.0, 0.0, omega_rad_per_s))}


def command_from_twist(message: dict) -> tuple[float, float]:
    """(V [m/s], omega [rad/s]) of a ``geometry_msgs/Twist`` dictionary, for ``step(v_m_per_s=...,
    omega_rad_per_s=...)``. A skid-steer robot follows only ``linear.x`` and ``angular.z``;
    ValueError when another component is set (a holonomic command this robot cannot follow)."""
    try:
        linear, angular = message["linear"], message["angular"]
        values = {f"linear.{k}": float(linear.get(k, 0.0)) for k in "xyz"}
        values.update({f"angular.{k}": float(angular.get(k, 0.0)) for k in "xyz"})
    except (KeyError, TypeError, AttributeError, ValueError):
        raise ValueError(f"twist: expected {{'linear': {{x, y, z}}, 'angular': {{x, y, z}}}} numbers, "
                         f"got {message!r:.120}") from None
    others = [k for k in ("linear.y", "linear.z", "angular.x", "angular.y") if values[k] != 0.0]
    if others:
        raise ValueError(f"twist: a skid-steer robot follows linear.x and angular.z only; {others[0]} = "
                         f"{values[others[0]]:g} cannot be commanded")
    bad = [k for k in ("linear.x", "angular.z") if not math.isfinite(values[k])]
    if bad:
        raise ValueError(f"twist: {bad[0]} must be finite (got {values[bad[0]]})")
    return values["linear.x"], values["angular.z"]

"""What a run records: chassis kinematics, sprocket states, contact fields and the solver's statistics,
sampled at the output interval (Exudyn adapter).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import exudyn as exu
import numpy as np

from bunker_exudyn.model.contact_manager import RigidNodeReader
from bunker_exudyn.model.track_geometry import WHEEL_NAMES
from bunker_exudyn.model.vehicle import VehicleModel, sprocket_state
from bunker_exudyn.physics.element_contact import (
    OUTPUT_COLUMNS, OUT_PRESSURE, OUT_SHEAR, OUT_SOIL_SINKAGE, OUT_TOTAL_SINKAGE, belt_ground_law, contact_summary,
    track_terrain_fields)
from bunker_exudyn.simulation.drive_filter import FilteredSpeeds
from bunker_exudyn.simulation.energy import EnergyAccount


OVT = exu.OutputVariableType


def rpy_from_matrix(r: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw (z-y-x intrinsic, REP 103) of a rotation matrix. [rad]"""
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def chassis_kinematics(mbs, model: VehicleModel) -> dict[str, np.ndarray]:
    """Chassis pose and motion, and the IMU signals, at the current state.

    Keys (as the result channels): ``chassis/position_m``, ``chassis/rpy_rad`` (roll, pitch,
    yaw), ``chassis/velocity_m_per_s`` and ``chassis/angular_velocity_rad_per_s`` (world),
    ``chassis/velocity_vehicle_m_per_s`` (vehicle frame), ``imu/specific_force_m_per_s2`` and
    ``imu/angular_rate_rad_per_s`` (IMU = vehicle frame, at the IMU point), ``imu/position_m``;
    plus ``rotation`` (vehicle -> world matrix).
    """
    g = np.array([0.0, 0.0, -model.params.environment.gravity_m_per_s2])
    n = model.chassis_node
    pos = np.array(mbs.GetNodeOutput(n, OVT.Position))
    rot = np.array(mbs.GetNodeOutput(n, OVT.RotationMatrix)).reshape(3, 3)
    vel = np.array(mbs.GetNodeOutput(n, OVT.Velocity))
    omega = np.array(mbs.GetNodeOutput(n, OVT.AngularVelocity))
    acc = np.array(mbs.GetNodeOutput(n, OVT.Acceleration))
    alpha = np.array(mbs.GetNodeOutput(n, OVT.AngularAcceleration))
    # IMU at its point, vehicle frame: specific force and angular rate
    r_imu = rot @ model.imu_local_m
    a_imu = acc + np.cross(alpha, r_imu) + np.cross(omega, np.cross(omega, r_imu))
    return {"rotation": rot, "chassis/position_m": pos, "chassis/rpy_rad": np.array(rpy_from_matrix(rot)),
            "chassis/velocity_m_per_s": vel, "chassis/angular_velocity_rad_per_s": omega,
            "chassis/velocity_vehicle_m_per_s": rot.T @ vel,
            "imu/specific_force_m_per_s2": rot.T @ (a_imu - g), "imu/angular_rate_rad_per_s": rot.T @ omega,
            "imu/position_m": pos + r_imu}


@dataclass
class Recorder:
    """Samples the result channels of a running simulation into lists (then arrays)."""

    model: VehicleModel
    drive: FilteredSpeeds
    record_element_fields: bool = True
    channels: dict = field(default_factory=dict)
    energy: EnergyAccount | None = None

    def __post_init__(self) -> None:
        self.readers = {side: RigidNodeReader(self.model.mbs, tm.element_nodes) for side, tm in self.model.tracks.items()}

    def _add(self, name: str, value) -> None:
        self.channels.setdefault(name, []).append(value)

    def sample(self, mbs, t: float) -> None:
        m = self.model
        self._add("time_s", t)
        kin = chassis_kinematics(mbs, m)
        for name in ("chassis/position_m", "chassis/rpy_rad", "chassis/velocity_m_per_s",
                     "chassis/angular_velocity_rad_per_s", "chassis/velocity_vehicle_m_per_s",
                     "imu/specific_force_m_per_s2", "imu/angular_rate_rad_per_s", "imu/position_m"):
            self._add(name, kin[name])
        rot, omega = kin["rotation"], kin["chassis/angular_velocity_rad_per_s"]
        ref = self.drive.speed(t)
        self._add("inputs/sprocket_speed_right_rad_per_s", float(ref[0]))
        self._add("inputs/sprocket_speed_left_rad_per_s", float(ref[1]))
        total_force = np.zeros(3)
        for side, tm in m.tracks.items():
            speed, torque = sprocket_state(mbs, tm, rot, omega)
            self._add(f"{side}/sprocket_speed_rad_per_s", speed)
            self._add(f"{side}/sprocket_torque_N_m", torque)
            forces, fields_, element_pos = self._ground(mbs, side, tm)
            total_force += forces.sum(axis=0)
            self._add(f"track_{side}/wheel_position_m",
                      np.array([mbs.GetNodeOutput(tm.wheel_nodes[w], OVT.Position) for w in WHEEL_NAMES]))
            if self.record_element_fields:
                self._add(f"track_{side}/element_ground_force_N", forces)
                # the elements' poses (the 3-D scene, studies/views/scene.py)
                self._add(f"track_{side}/element_position_m", element_pos)
                self._add(f"track_{side}/element_quaternion_1", self.readers[side].euler_parameters(mbs))
                for name, values in fields_.items():
                    self._add(f"track_{side}/{name}", values)
        self._add("ground/force_N", total_force)
        self._add("ground/normal_force_N", float(total_force[2]))
        if self.energy is not None:
            for name, value in self.energy.channels().items():
                self._add(name, value)

    def _ground(self, mbs, side: str, tm) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
        """Ground force per element (n, 3) [N] and the per-point and per-element contact fields,
        from the compiled element-terrain law the solve uses (:func:`track_terrain_fields`).

        Per point (n, max points; NaN where an element has fewer points): total and soil
        sinkage [m], pressure and shear stress [Pa], world position (n, max points, 3) [m]
        (the areas are the result attribute ``contact_point_area_m2``). Per element (n,): deepest soil sinkage and
        rubber deflection [m], area-weighted mean pressure and shear stress over the element's
        ground face [Pa], and the mean soil sinkage of the element's grouser tips [m] (NaN without
        a grouser); see :func:`contact_summary`. The paper's Fig. 19 is column 12
        (element 13) of ``element_grouser_sinkage_m``.
        """
        points, tables, gc = tm.points, self.model.terrain_tables, self.model.params.ground_contact
        reader = self.readers[side]
        pos, rot = reader.read(mbs)
        vel, omega = reader.read_velocities(mbs, rot)
        out = np.zeros((len(points.element), OUTPUT_COLUMNS))
        wrench = np.zeros((len(pos), 6))
        track_terrain_fields(pos, rot, vel, omega, points.starts, points.counts, points.reals, points.ints,
                             points.state.anchor_m, points.state.in_contact, points.state.max_sinkage_m,
                             points.state.plastic_slip_m,
                             tables.surface, points.planes,
                             tables.soils, belt_ground_law(gc, self.model.params.belt), out, wrench)
        n, slot = len(pos), np.arange(len(points.element)) - points.starts[points.element]
        n_pts = int(points.counts.max())

        def per_point(values: np.ndarray) -> np.ndarray:
            grid = np.full((n, n_pts) + values.shape[1:], np.nan)
            grid[points.element, slot] = values
            return grid

        fields_ = {name: per_point(out[:, column]) for name, column in (
            ("point_total_sinkage_m", OUT_TOTAL_SINKAGE), ("point_soil_sinkage_m", OUT_SOIL_SINKAGE),
            ("point_pressure_Pa", OUT_PRESSURE), ("point_shear_stress_Pa", OUT_SHEAR))}
        fields_.update(zip(("element_soil_sinkage_m", "element_rubber_deflection_m", "element_pressure_Pa",
                            "element_shear_stress_Pa", "element_grouser_sinkage_m"), contact_summary(points, out)))
        fields_["point_position_m"] = per_point(points.world(pos, rot))
        return wrench[:, :3], fields_, pos

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.channels.items()}

    def bytes_per_sample(self) -> int:
        """Estimated memory of one recorded sample [bytes]: about 200 numbers of chassis, IMU,
        drive, wheel and energy channels and, with element fields, per element a force and five
        summaries, a position and a quaternion, and per contact point four scalars and a
        position; twice that, as the samples
        are held in lists and then copied into the final arrays."""
        numbers = 200
        if self.record_element_fields:
            for tm in self.model.tracks.values():
                numbers += len(tm.element_nodes) * (15 + 7 * int(tm.points.counts.max()))
        return 2 * 8 * numbers


@dataclass
class RunStatistics:
    """Solver effort of a run; ``step_log`` rows are (t [s], wall [s], step size [s], cumulative
    Newton iterations, cumulative Jacobians) at the start of every step; ``timer_s`` is Exudyn's
    CPU-time split [s] (Jacobian including the Python user functions it calls, factorization,
    right-hand side, Python pre-step work, total); ``cpu_s`` the process CPU time [s]."""

    wall_s: float = 0.0
    cpu_s: float = 0.0
    steps: int = 0
    newton_iterations: int = 0
    jacobians: int = 0
    simulated_s: float = 0.0
    step_log: list = field(default_factory=list)
    timer_s: dict = field(default_factory=dict)
    bogie_stop_misses: int = 0
    # shear anchors set (belt points touching down) and cleared (points leaving the ground) since
    # the start of the run, settling included (physics.shear_anchors.update_anchors)
    shear_touchdowns: int = 0
    shear_resets: int = 0
    # Newton steps whose Anderson history was dropped because the increment grew
    # (simulation.newton.AndersonAcceleration.restarts; 0 with the acceleration off)
    newton_acceleration_restarts: int = 0

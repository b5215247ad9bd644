"""The reduced model (:mod:`bunker_exudyn.model.reduced`) behind the stepping API of the full model.

:class:`ReducedSimulation` has the interface of :class:`~bunker_exudyn.simulation.stepping.Simulation`
(``observe()``, ``step()``, ``result()``, ``save()``) and records the chassis, IMU, input and
sprocket channels under the same names, so controllers, plots and metrics work on either.
:func:`simulate_profile` runs it open loop on a sprocket-speed profile (the identification and
validation path, and the fastest way to use it inside an optimiser).
"""
from __future__ import annotations

import math
import time

import numpy as np

from bunker_exudyn.io.results import Result, provenance
from bunker_exudyn.model.reduced import PlanarState, ReducedParameters, implicit_step
from bunker_exudyn.physics.skid_steer import track_slip
from bunker_exudyn.simulation.commands import ControllerMap, DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.drive_filter import LiveFilteredSpeeds
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.stepping import ImuNoise, Observation, SteppingSimulation

#: Largest internal step of the reduced model [s] (linearly implicit; the step-size convergence
#: is measured in tests/unit/test_reduced_model.py).
MAX_INTERNAL_STEP_S = 0.01

# one record row: t, x, y, yaw, u, v, r, a_x, a_y, dr/dt, F_x right, F_x left, sprocket right, left
_ROW = ("t", "x", "y", "yaw", "u", "v", "r", "ax", "ay", "dr", "f_right", "f_left", "w_right", "w_left")


class ReducedSimulation(SteppingSimulation):
    """Planar reduced model with the stepping API; starts at rest at ``pose`` (x, y [m], yaw [rad]).

    Parameters
    ----------
    params : ReducedParameters
    pose : tuple of 3 floats
        Initial x, y [m] and heading [rad].
    imu_noise : ImuNoise
    controller : ControllerMap
        Map of (V, omega) commands to sprocket speeds.
    record_interval_s : float
        Sampling interval of the result channels. [s]
    max_step_s : float
        Largest internal step. [s]
    """

    name = "reduced-model"

    def __init__(self, params: ReducedParameters, pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 imu_noise: ImuNoise = ImuNoise(), controller: ControllerMap = DEFAULT_CONTROLLER_MAP,
                 record_interval_s: float = 0.01, max_step_s: float = MAX_INTERNAL_STEP_S) -> None:
        super().__init__(imu_noise, controller)
        if not (math.isfinite(max_step_s) and max_step_s > 0.0 and math.isfinite(record_interval_s)
                and record_interval_s > 0.0):
            raise ValueError("ReducedSimulation: max_step_s and record_interval_s must be finite and > 0")
        self.params = params
        self.state = PlanarState(x_m=pose[0], y_m=pose[1], yaw_rad=pose[2])
        self.drive = LiveFilteredSpeeds(params.speed_filter_cutoff_Hz, "controller in the loop")
        self.record_interval_s = record_interval_s
        self.max_step_s = max_step_s
        self._t = 0.0
        self._acc = (0.0, 0.0, 0.0, 0.0, 0.0)  # accelerations, track forces
        self._rows: list[tuple] = []
        self._next_record = 0.0
        self._wall_s = 0.0
        self._initial_pose = tuple(pose)
        self._record(0.0, 0.0)

    @property
    def time_s(self) -> float:
        return self._t

    # -- integration ------------------------------------------------------------------------
    def _integrate(self, times: list[float], angles: list[tuple[float, float]],
                   speeds: list[tuple[float, float]]) -> None:
        """Implicit steps over the grid ``times`` (times[0] = now) with the sprocket angles and
        speeds there; the belt speed of a step is the exact mean r_e (angle change) / h, the
        recorded sprocket speed the filtered speed at the sample (as the full model records it)."""
        p, state, r_e = self.params, self.state, self.params.rolling_radius_m
        for i in range(1, len(times)):
            h = times[i] - times[i - 1]
            (a0r, a0l), (a1r, a1l) = angles[i - 1], angles[i]
            self._acc = implicit_step(state, h, r_e * (a1r - a0r) / h, r_e * (a1l - a0l) / h, p)
            self._t = times[i]
            if self._t >= self._next_record - 1e-9:
                self._record(*speeds[i])

    def _grid(self, end_s: float) -> list[float]:
        n = max(1, math.ceil((end_s - self._t) / self.max_step_s - 1e-9))
        h = (end_s - self._t) / n
        return [self._t + i * h for i in range(n)] + [end_s]

    def _advance(self, end_s: float, right: float, left: float) -> None:
        wall0 = time.perf_counter()
        self.drive.set_reference(self._t, right, left)
        times = self._grid(end_s)
        states = [self.drive.state(t) for t in times]
        self._integrate(times, [a for _, a in states], [w for w, _ in states])
        self._wall_s += time.perf_counter() - wall0

    def run_open_loop(self, profile: SprocketSpeedProfile, end_s: float) -> None:
        """Integrate to ``end_s`` [s] driven by ``profile`` (through the robot's speed filter,
        the same closed form as the full model's input; angles evaluated in one vectorised call)."""
        wall0 = time.perf_counter()
        if self._t != 0.0:
            raise ValueError("run_open_loop: only from t = 0")
        filtered = profile.filtered(self.params.speed_filter_cutoff_Hz)
        times = self._grid(end_s)
        grid = np.asarray(times)
        right, left = filtered.angle(grid)
        w_right, w_left = filtered.speed(grid)
        self._integrate(times, list(zip(right.tolist(), left.tolist())), list(zip(w_right.tolist(), w_left.tolist())))
        self._wall_s += time.perf_counter() - wall0

    # -- observation and result -------------------------------------------------------------
    def _record(self, w_right: float, w_left: float) -> None:
        s = self.state
        self._rows.append((self._t, s.x_m, s.y_m, s.yaw_rad, s.u_m_per_s, s.v_m_per_s, s.r_rad_per_s, *self._acc,
                           w_right, w_left))
        while self._next_record <= self._t + 1e-9:
            self._next_record += self.record_interval_s

    def _truth(self) -> Observation:
        p, s = self.params, self.state
        w_right, w_left = self.drive.speed(self._t)
        r_e, half = p.rolling_radius_m, 0.5 * p.track_gauge_m
        u, v, r = s.u_m_per_s, s.v_m_per_s, s.r_rad_per_s
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        ax, ay, _, f_right, f_left = self._acc
        slip = (track_slip(u, r, -half, r_e, w_right), track_slip(u, r, half, r_e, w_left))
        rates = np.array([0.0, 0.0, r])
        return Observation(
            time_s=self._t, imu_specific_force_m_per_s2=np.array([ax, ay, p.gravity_m_per_s2]),
            imu_angular_rate_rad_per_s=rates, sprocket_speed_rad_per_s=(w_right, w_left),
            sprocket_torque_N_m=(f_right * r_e, f_left * r_e), position_m=np.array([s.x_m, s.y_m, 0.0]),
            rpy_rad=np.array([0.0, 0.0, s.yaw_rad]), velocity_m_per_s=np.array([u * c - v * sn, u * sn + v * c, 0.0]),
            velocity_vehicle_m_per_s=np.array([u, v, 0.0]), angular_velocity_rad_per_s=rates.copy(),
            track_slip=slip)

    def result(self) -> Result:
        """The recorded channels (names as the full model's) and the reduced model's provenance."""
        channels = _channels(np.array(self._rows, dtype=float), self.params)
        channels.update(self.commands.channels(channels["time_s"]))
        attributes = {
            "study": self.name, "model": "reduced", "status": self.diverged or "completed",
            "description": f"reduced planar skid-steer model (identified on {self.params.terrain or 'unknown'})",
            "wall_time_s": self._wall_s, "duration_s": self._t, "settle_s": 0.0,
            "reduced_parameters": self.params.as_dict(), "initial_pose": list(self._initial_pose),
            "inputs_source": "controller in the loop (stepping API)", "total_mass_kg": self.params.mass_kg,
            "internal_step_s": self.max_step_s, **provenance(),
        }
        return Result(channels, attributes)


def _channels(rows: np.ndarray, p: ReducedParameters) -> dict[str, np.ndarray]:
    """Result channels (full-model names) from record rows (see ``_ROW``), vectorised."""
    col = {name: rows[:, i] for i, name in enumerate(_ROW)}
    zeros = np.zeros(len(rows))
    c, s = np.cos(col["yaw"]), np.sin(col["yaw"])
    u, v, r = col["u"], col["v"], col["r"]
    half = 0.5 * p.track_gauge_m
    r_e = p.rolling_radius_m
    out = {
        "time_s": col["t"],
        "chassis/position_m": np.column_stack([col["x"], col["y"], zeros]),
        "chassis/rpy_rad": np.column_stack([zeros, zeros, col["yaw"]]),
        "chassis/velocity_m_per_s": np.column_stack([u * c - v * s, u * s + v * c, zeros]),
        "chassis/angular_velocity_rad_per_s": np.column_stack([zeros, zeros, r]),
        "chassis/velocity_vehicle_m_per_s": np.column_stack([u, v, zeros]),
        "imu/specific_force_m_per_s2": np.column_stack([col["ax"], col["ay"], np.full(len(rows), p.gravity_m_per_s2)]),
        "imu/angular_rate_rad_per_s": np.column_stack([zeros, zeros, r]),
        "imu/position_m": np.column_stack([col["x"], col["y"], zeros]),
        "inputs/sprocket_speed_right_rad_per_s": col["w_right"],
        "inputs/sprocket_speed_left_rad_per_s": col["w_left"],
        "right/sprocket_speed_rad_per_s": col["w_right"],
        "left/sprocket_speed_rad_per_s": col["w_left"],
        # the belt force of each track times the rolling radius (no drivetrain losses)
        "right/sprocket_torque_N_m": col["f_right"] * r_e,
        "left/sprocket_torque_N_m": col["f_left"] * r_e,
    }
    for side, y, w in (("right", -half, col["w_right"]), ("left", half, col["w_left"])):
        out[f"{side}/track_slip"] = np.atleast_1d(track_slip(u, r, y, r_e, w))
    return out


def simulate_profile(params: ReducedParameters, profile: SprocketSpeedProfile, end_s: float,
                     pose: tuple[float, float, float] = (0.0, 0.0, 0.0), record_interval_s: float = 0.01,
                     max_step_s: float = MAX_INTERNAL_STEP_S) -> Result:
    """Run the reduced model open loop on ``profile`` (result time) to ``end_s`` [s]."""
    sim = ReducedSimulation(params, pose, record_interval_s=record_interval_s, max_step_s=max_step_s)
    sim.run_open_loop(profile, end_s)
    return sim.result()

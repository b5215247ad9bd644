"""Sprocket-speed inputs: the :class:`SprocketSpeedProfile` that drives a run (read from a recorded
file, built from commands, filtered like the authors' speed source) and its no-slip trajectory.

The validation runs of the paper are driven by recorded sprocket speeds (``Fig_NN_speeds.mat``,
fields ``t``, ``speed0`` = right, ``speed1`` = left, rad/s of the sprocket, positive = the track
drives the robot forward; :mod:`bunker_exudyn.io.recorded_inputs` reads and checks them).

Frames: vehicle x forward, y left, z up; positive yaw rate = left turn (right track faster).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike

from bunker_exudyn.io.recorded_inputs import (
    CSV_FIELDS, PathLike, RecordedInputError, read_csv, read_mat, source_label, validated_arrays)
from bunker_exudyn.physics.skid_steer import no_slip_kinematics
from bunker_exudyn.simulation.commands import (
    Command, ControllerMap, DEFAULT_CONTROLLER_MAP, TIME_TOLERANCE_S, commanded_velocity, uniform_grid)
from bunker_exudyn.simulation.drive_filter import DEFAULT_FILTER_CUTOFF_HZ, FilteredSpeeds


@dataclass(frozen=True, eq=False)
class SprocketSpeedProfile:
    """Right and left sprocket speed reference as a table, linearly interpolated in time.

    Positive speed = the track drives the robot forward. Values are held constant before the
    first sample and after the last one. (The authors' CombiTimeTable extrapolates linearly
    from the last two points; holding is safer because a ramp in the last samples would
    otherwise run away, and it is the same for all recorded files, whose last samples are
    steady or zero.)

    Parameters
    ----------
    time_s : np.ndarray
        Sample times, strictly increasing, first >= 0 [s].
    right_rad_per_s : np.ndarray
        Right sprocket speed [rad/s].
    left_rad_per_s : np.ndarray
        Left sprocket speed [rad/s].
    source : str
        File path or description of the origin [-].
    """

    time_s: np.ndarray
    right_rad_per_s: np.ndarray
    left_rad_per_s: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        arrays = validated_arrays(
            source_label(self.source) or "SprocketSpeedProfile",
            CSV_FIELDS,
            self.time_s,
            self.right_rad_per_s,
            self.left_rad_per_s,
        )
        for name, array in zip(CSV_FIELDS, arrays):
            object.__setattr__(self, name, array)

    # -- properties and evaluation -----------------------------------------------------------
    @property
    def start_s(self) -> float:
        """Time of the first sample [s]."""
        return float(self.time_s[0])

    @property
    def end_s(self) -> float:
        """Time of the last sample [s]."""
        return float(self.time_s[-1])

    @property
    def duration_s(self) -> float:
        """Time between the first and the last sample [s]."""
        return self.end_s - self.start_s

    def at(self, t_s: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """Linearly interpolated (right, left) speed; first/last value held outside the table.

        Parameters
        ----------
        t_s : ArrayLike
            Query time(s) [s].

        Returns
        -------
        tuple
            Right and left sprocket speed [rad/s]; floats for a scalar ``t_s``.
        """
        t = np.asarray(t_s, dtype=float)
        right = np.interp(t, self.time_s, self.right_rad_per_s)
        left = np.interp(t, self.time_s, self.left_rad_per_s)
        scalar = t.ndim == 0
        return (float(right) if scalar else right), (float(left) if scalar else left)

    def filtered(self, cutoff_hz: float = DEFAULT_FILTER_CUTOFF_HZ) -> "FilteredSpeeds":
        """First-order filtered speeds and rotor angles as the MSL ``Speed`` source gives them.

        Parameters
        ----------
        cutoff_hz : float
            Filter cut-off frequency f_crit [Hz].

        Returns
        -------
        FilteredSpeeds
            Exact filtered response of this profile [-].
        """
        return FilteredSpeeds.from_profile(self, cutoff_hz)

    def truncated(self, end_s: float) -> "SprocketSpeedProfile":
        """Profile cut at ``end_s``; a sample interpolated at ``end_s`` closes it.

        Parameters
        ----------
        end_s : float
            New last sample time, > first sample time [s].

        Returns
        -------
        SprocketSpeedProfile
            The cut profile (``self`` if ``end_s`` >= last sample) [-].
        """
        if end_s >= self.end_s:
            return self
        if not end_s > self.start_s:
            raise ValueError(f"truncated: end_s must be > {self.start_s} s (got {end_s!r})")
        keep = self.time_s < end_s - TIME_TOLERANCE_S
        right, left = self.at(end_s)
        return SprocketSpeedProfile(
            np.append(self.time_s[keep], end_s),
            np.append(self.right_rad_per_s[keep], right),
            np.append(self.left_rad_per_s[keep], left),
            f"{self.source} (truncated at {end_s:g} s)",
        )

    # -- constructors ------------------------------------------------------------------------
    @classmethod
    def from_mat(cls, path: PathLike) -> "SprocketSpeedProfile":
        """Read a recorded ``Fig_NN_speeds.mat`` file (1 x N rows ``t`` [s], ``speed0`` (right)
        and ``speed1`` (left) [rad/s], :func:`~bunker_exudyn.io.recorded_inputs.read_mat`)."""
        return cls(*read_mat(path), source=str(Path(path)))

    @classmethod
    def from_csv(cls, path: PathLike) -> "SprocketSpeedProfile":
        """Read a CSV file ``time_s,right_rad_per_s,left_rad_per_s`` (``t_s`` accepted for time;
        :func:`~bunker_exudyn.io.recorded_inputs.read_csv`)."""
        return cls(*read_csv(path), source=str(Path(path)))

    @classmethod
    def load(cls, path: PathLike) -> "SprocketSpeedProfile":
        """Read a profile from a ``.mat`` or ``.csv`` file, chosen by the suffix.

        Parameters
        ----------
        path : str or Path
            Input file [-].

        Returns
        -------
        SprocketSpeedProfile
            The validated profile [-].
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".mat":
            return cls.from_mat(path)
        if suffix == ".csv":
            return cls.from_csv(path)
        raise RecordedInputError(
            f"{path.name}: unsupported file suffix '{path.suffix}' (allowed: '.mat', '.csv')"
        )

    @classmethod
    def commanded(
        cls,
        segments: Sequence[Command],
        controller: ControllerMap = DEFAULT_CONTROLLER_MAP,
        dt_s: float = 0.01,
        end_s: float | None = None,
    ) -> "SprocketSpeedProfile":
        """Profile from a piecewise-linear command of forward speed and yaw rate.

        V(t) and omega(t) (zero before the first command, see :func:`commanded_velocity`) are
        sampled on the grid 0, dt_s, 2 dt_s, ... end_s and mapped through ``controller`` at
        each sample. Between samples the profile interpolates linearly, so a step becomes a
        ramp over the grid interval that ends at the first sample at/after the step time.

        Parameters
        ----------
        segments : Sequence[CommandStep | CommandRamp]
            Commands in time order, not overlapping [-].
        controller : ControllerMap
            Map from (V, omega) to sprocket speeds [-].
        dt_s : float
            Sample interval [s].
        end_s : float, optional
            Last sample time; default: 5 s after the last command has become constant [s].

        Returns
        -------
        SprocketSpeedProfile
            The commanded profile [-].
        """
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"commanded: dt_s must be finite and > 0 (got {dt_s!r})")
        if end_s is None:
            if not segments:
                raise ValueError("commanded: end_s is required when there are no segments")
            end_s = max(segment.end_s for segment in segments) + 5.0
        if not (math.isfinite(end_s) and end_s >= dt_s):
            raise ValueError(f"commanded: end_s must be finite and >= dt_s (got {end_s!r})")
        time_s = uniform_grid(end_s, dt_s)
        v, omega = commanded_velocity(segments, time_s)
        right, left = controller.wheel_speeds(v, omega)
        source = (
            f"commanded ({len(segments)} segment(s); controller r = "
            f"{controller.rolling_radius_m:.6g} m, B = {controller.track_width_m:.6g} m)"
        )
        return cls(time_s, right, left, source)

    # -- output ------------------------------------------------------------------------------
    def to_csv(self, path: PathLike) -> None:
        """Write the profile as CSV with the header ``time_s,right_rad_per_s,left_rad_per_s``.

        Values are written with 17 significant digits, so :meth:`from_csv` reads them back
        bit-identically.

        Parameters
        ----------
        path : str or Path
            Output file [-].
        """
        table = np.column_stack([self.time_s, self.right_rad_per_s, self.left_rad_per_s])
        np.savetxt(Path(path), table, fmt="%.17g", delimiter=",", header=",".join(CSV_FIELDS), comments="")


@dataclass(frozen=True, eq=False)
class KinematicTrajectory:
    """Planar no-slip trajectory of the vehicle reference point in the world frame.

    Parameters
    ----------
    time_s : np.ndarray
        Sample times [s].
    x_m, y_m : np.ndarray
        Position, world x and y (y to the left of the initial heading) [m].
    yaw_rad : np.ndarray
        Heading about world z, positive = counter-clockwise seen from above [rad].
    v_m_per_s : np.ndarray
        Forward speed [m/s].
    omega_rad_per_s : np.ndarray
        Yaw rate [rad/s].
    """

    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    v_m_per_s: np.ndarray
    omega_rad_per_s: np.ndarray


def _cumulative_trapezoid(values: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """Cumulative trapezoidal integral starting at 0 [unit of values x s]."""
    increments = np.diff(time_s) * (values[1:] + values[:-1]) / 2.0
    return np.concatenate([[0.0], np.cumsum(increments)])


def integrate_kinematic_trajectory(
    profile: SprocketSpeedProfile,
    rolling_radius_m: float,
    track_width_m: float,
    dt_s: float = 1e-3,
    end_s: float | None = None,
    initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> KinematicTrajectory:
    """Integrate the no-slip trajectory (x, y, yaw) driven by a speed profile.

    The grid is 0, dt_s, ... end_s plus all profile knots, so v and omega are linear between
    grid points and yaw (trapezoidal rule) is exact; x and y use the trapezoidal rule on
    v cos(yaw), v sin(yaw) (error O(dt_s^2)). The unfiltered profile is used: the 3.2 ms lag
    of the 50 Hz filter shifts the path by about v * tau, a few millimetres.

    Parameters
    ----------
    profile : SprocketSpeedProfile
        Sprocket speeds [-].
    rolling_radius_m : float
        Rolling radius r [m].
    track_width_m : float
        Track width B [m].
    dt_s : float
        Largest grid interval [s].
    end_s : float, optional
        End time; default: the last sample of the profile [s].
    initial_pose : tuple of float
        x [m], y [m] and yaw [rad] at t = 0.

    Returns
    -------
    KinematicTrajectory
        The trajectory on the grid [-].
    """
    end_s = profile.end_s if end_s is None else end_s
    if not (math.isfinite(dt_s) and dt_s > 0.0 and math.isfinite(end_s) and end_s > 0.0):
        raise ValueError("integrate_kinematic_trajectory: dt_s and end_s must be finite and > 0")
    knots = profile.time_s[profile.time_s < end_s]
    time_s = np.union1d(uniform_grid(end_s, dt_s), knots)
    right, left = profile.at(time_s)
    v, omega = no_slip_kinematics(right, left, rolling_radius_m, track_width_m)
    x0_m, y0_m, yaw0_rad = initial_pose
    yaw = yaw0_rad + _cumulative_trapezoid(omega, time_s)
    x = x0_m + _cumulative_trapezoid(v * np.cos(yaw), time_s)
    y = y0_m + _cumulative_trapezoid(v * np.sin(yaw), time_s)
    return KinematicTrajectory(time_s, x, y, yaw, v, omega)

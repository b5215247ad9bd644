"""Commanded motion: forward speed and yaw rate as steps and ramps, and the robot controller's map
from (V, omega) to sprocket speeds (:class:`ControllerMap`, derived from the recorded files by
:func:`derive_controller_map`).
"""
from __future__ import annotations

import math
from dataclasses import astuple, dataclass
from typing import TYPE_CHECKING, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike

from bunker_exudyn.io.recorded_inputs import source_label

if TYPE_CHECKING:  # annotations only (the profile module imports this one)
    from bunker_exudyn.simulation.inputs import SprocketSpeedProfile


#: Largest |commanded forward speed| [m/s] (CLI, sweeps, stepping API): the controller map turns
#: it into about 58 rad/s of sprocket speed, just inside MAX_ABS_SPROCKET_SPEED_RAD_PER_S.
MAX_ABS_V_M_PER_S: float = 5.0

#: Largest |commanded yaw rate| [rad/s] (about 41 rad/s of sprocket speed with V = 0).
MAX_ABS_OMEGA_RAD_PER_S: float = 10.0

#: Tolerance used to decide whether a grid sample lies at (or after) a command time [s].
TIME_TOLERANCE_S: float = 1e-9


@dataclass(frozen=True)
class ControllerMap:
    """Map of the robot's own controller from commanded (V, omega) to sprocket speeds.

    ``right = (V + omega B / 2) / r`` and ``left = (V - omega B / 2) / r`` with the effective
    rolling radius ``r`` and track width ``B`` that the controller uses (not the geometric ones).

    Parameters
    ----------
    rolling_radius_m : float
        Effective rolling radius r [m].
    track_width_m : float
        Effective track width B [m].
    source : str
        Where the numbers come from [-].
    """

    rolling_radius_m: float
    track_width_m: float
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("rolling_radius_m", "track_width_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"ControllerMap: {name} must be finite and > 0 (got {value!r})")

    def wheel_speeds(
        self, v_m_per_s: ArrayLike, omega_rad_per_s: ArrayLike
    ) -> tuple[float | np.ndarray, float | np.ndarray]:
        """Sprocket speeds the controller sets for a commanded forward speed and yaw rate.

        Parameters
        ----------
        v_m_per_s : ArrayLike
            Commanded forward speed V [m/s].
        omega_rad_per_s : ArrayLike
            Commanded yaw rate omega, positive = left turn [rad/s].

        Returns
        -------
        tuple
            Right and left sprocket speed [rad/s]; floats for scalar input.
        """
        v = np.asarray(v_m_per_s, dtype=float)
        omega = np.asarray(omega_rad_per_s, dtype=float)
        half_difference = omega * self.track_width_m / 2.0
        right = (v + half_difference) / self.rolling_radius_m
        left = (v - half_difference) / self.rolling_radius_m
        scalar = right.ndim == 0
        return (float(right) if scalar else right), (float(left) if scalar else left)

    def command(self, right_rad_per_s: ArrayLike, left_rad_per_s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The commanded (V [m/s], omega [rad/s]) that :meth:`wheel_speeds` maps to these sprocket
        speeds [rad/s]: V = r (right + left) / 2, omega = r (right - left) / B."""
        right = np.asarray(right_rad_per_s, dtype=float)
        left = np.asarray(left_rad_per_s, dtype=float)
        return (0.5 * self.rolling_radius_m * (right + left),
                self.rolling_radius_m * (right - left) / self.track_width_m)


DEFAULT_CONTROLLER_MAP: ControllerMap = ControllerMap(
    rolling_radius_m=0.0863657,
    track_width_m=0.699920,
    source=(
        "derived from Fig_15_speeds.mat (r, B; 8-38.9 s) and Fig_18_speeds.mat "
        "(B; 8-38.4 s), B = mean of both"
    ),
)


@dataclass(frozen=True)
class CommandStep:
    """Step of the command: from ``t_s`` on, V and omega are held at the given values.

    Parameters
    ----------
    t_s : float
        Time of the step [s].
    v_m_per_s : float
        Forward speed after the step [m/s].
    omega_rad_per_s : float
        Yaw rate after the step [rad/s].
    """

    t_s: float
    v_m_per_s: float
    omega_rad_per_s: float

    @property
    def start_s(self) -> float:
        """Time at which the command takes effect [s]."""
        return self.t_s

    @property
    def end_s(self) -> float:
        """Time after which the command is constant [s]."""
        return self.t_s


@dataclass(frozen=True)
class CommandRamp:
    """Linear ramp of the command from (v0, omega0) at ``t0_s`` to (v1, omega1) at ``t1_s``.

    After ``t1_s`` the end values are held. The start values take effect at ``t0_s`` (a jump
    if they differ from the preceding command).

    Parameters
    ----------
    t0_s, t1_s : float
        Start and end of the ramp, t1_s > t0_s [s].
    v0_m_per_s, v1_m_per_s : float
        Forward speed at the start and at the end [m/s].
    omega0_rad_per_s, omega1_rad_per_s : float
        Yaw rate at the start and at the end [rad/s].
    """

    t0_s: float
    t1_s: float
    v0_m_per_s: float
    v1_m_per_s: float
    omega0_rad_per_s: float
    omega1_rad_per_s: float

    @property
    def start_s(self) -> float:
        """Time at which the command takes effect [s]."""
        return self.t0_s

    @property
    def end_s(self) -> float:
        """Time after which the command is constant [s]."""
        return self.t1_s


Command = Union[CommandStep, CommandRamp]


def _check_commands(segments: Sequence[Command]) -> None:
    """Raise ValueError unless commands are finite, start >= 0, are ordered, do not overlap."""
    previous_start_s = -math.inf
    previous_end_s = -math.inf
    for index, segment in enumerate(segments):
        if not all(math.isfinite(float(value)) for value in astuple(segment)):
            raise ValueError(f"commanded: segment {index} has a non-finite value ({segment})")
        if segment.start_s < 0.0:
            raise ValueError(f"commanded: segment {index} starts before 0 s ({segment})")
        if isinstance(segment, CommandRamp) and not segment.t1_s > segment.t0_s:
            raise ValueError(f"commanded: segment {index} needs t1_s > t0_s ({segment})")
        if segment.start_s < previous_end_s or segment.start_s <= previous_start_s:
            raise ValueError(
                f"commanded: segment {index} starts before the previous one has ended; "
                f"segments must be in time order and must not overlap ({segment})"
            )
        previous_start_s, previous_end_s = segment.start_s, segment.end_s


def commanded_velocity(
    segments: Sequence[Command], t_s: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-linear commanded forward speed and yaw rate at the times ``t_s``.

    Before the first command both are zero. Each command overrides the previous one from its
    start time on (a sample at ``t >= start - 1e-9 s`` counts as at/after the start).

    Parameters
    ----------
    segments : Sequence[CommandStep | CommandRamp]
        Commands in time order, not overlapping [-].
    t_s : ArrayLike
        Query times [s].

    Returns
    -------
    tuple of np.ndarray
        Forward speed V [m/s] and yaw rate omega [rad/s] at ``t_s``.
    """
    _check_commands(segments)
    t = np.asarray(t_s, dtype=float)
    v = np.zeros_like(t)
    omega = np.zeros_like(t)
    for segment in segments:
        active = t >= segment.start_s - TIME_TOLERANCE_S
        if isinstance(segment, CommandStep):
            v[active] = segment.v_m_per_s
            omega[active] = segment.omega_rad_per_s
            continue
        fraction = np.clip((t - segment.t0_s) / (segment.t1_s - segment.t0_s), 0.0, 1.0)
        ramp_v = segment.v0_m_per_s + fraction * (segment.v1_m_per_s - segment.v0_m_per_s)
        ramp_omega = segment.omega0_rad_per_s + fraction * (
            segment.omega1_rad_per_s - segment.omega0_rad_per_s
        )
        v[active] = ramp_v[active]
        omega[active] = ramp_omega[active]
    return v, omega


def uniform_grid(end_s: float, dt_s: float) -> np.ndarray:
    """Grid 0, dt, 2 dt, ... up to ``end_s``; ``end_s`` is appended if it is not on the grid."""
    n_steps = int(math.floor(end_s / dt_s + 1e-9))
    grid = np.arange(n_steps + 1, dtype=float) * dt_s
    if end_s - grid[-1] > TIME_TOLERANCE_S:
        grid = np.append(grid, end_s)
    return grid


def derive_controller_map(
    profile: SprocketSpeedProfile,
    v_cmd_m_per_s: float,
    omega_cmd_rad_per_s: float,
    window_s: tuple[float, float],
    rolling_radius_m: float | None = None,
) -> ControllerMap:
    """Effective rolling radius and track width of the robot's controller from a record.

    Over the steady window (samples with window_s[0] <= t <= window_s[1]):
    ``r_eff = V_cmd / mean((right + left) / 2)`` and
    ``B_eff = r_eff * mean(right - left) / omega_cmd``.

    Parameters
    ----------
    profile : SprocketSpeedProfile
        Recorded sprocket speeds [-].
    v_cmd_m_per_s : float
        Forward speed the operator commanded [m/s].
    omega_cmd_rad_per_s : float
        Yaw rate the operator commanded, non-zero [rad/s].
    window_s : tuple of float
        Start and end of the steady window, inclusive [s].
    rolling_radius_m : float, optional
        Use this radius instead of deriving it; required if ``v_cmd_m_per_s`` is 0 (pivot
        turn) [m].

    Returns
    -------
    ControllerMap
        Effective radius and track width [-].
    """
    t0_s, t1_s = window_s
    mask = (profile.time_s >= t0_s) & (profile.time_s <= t1_s)
    if np.count_nonzero(mask) < 2:
        raise ValueError(f"derive_controller_map: fewer than 2 samples in window {window_s} s")
    mean_speed = float(np.mean((profile.right_rad_per_s[mask] + profile.left_rad_per_s[mask]) / 2.0))
    mean_difference = float(np.mean(profile.right_rad_per_s[mask] - profile.left_rad_per_s[mask]))
    if rolling_radius_m is None:
        if v_cmd_m_per_s == 0.0 or mean_speed == 0.0:
            raise ValueError(
                "derive_controller_map: the radius needs V_cmd != 0 and a non-zero mean speed; "
                "pass rolling_radius_m instead"
            )
        rolling_radius_m = v_cmd_m_per_s / mean_speed
    if omega_cmd_rad_per_s == 0.0:
        raise ValueError("derive_controller_map: the track width needs omega_cmd != 0")
    track_width_m = rolling_radius_m * mean_difference / omega_cmd_rad_per_s
    source = (
        f"derived from {source_label(profile.source)} over {t0_s:g}-{t1_s:g} s "
        f"(V_cmd = {v_cmd_m_per_s:g} m/s, omega_cmd = {omega_cmd_rad_per_s:g} rad/s)"
    )
    return ControllerMap(rolling_radius_m, track_width_m, source)

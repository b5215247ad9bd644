"""Sprocket-speed inputs of the BUNKER PRO simulation.

The validation runs of the paper are driven by recorded sprocket speeds (``Fig_NN_speeds.mat``,
fields ``t``, ``speed0`` = right, ``speed1`` = left, rad/s of the sprocket, positive = the track
drives the robot forward). This module

* reads and validates such records (``.mat`` and ``.csv``) into a :class:`SprocketSpeedProfile`,
* builds profiles from commanded forward speed and yaw rate through the robot controller's
  effective map (:class:`ControllerMap`, :data:`DEFAULT_CONTROLLER_MAP`, derived from the records
  by :func:`derive_controller_map`),
* applies the first-order 50 Hz speed filter of the authors' MSL ``Speed`` source exactly,
  including the rotor angle (:class:`FilteredSpeeds`),
* gives the no-slip (kinematic) prediction that figures compare against
  (:func:`no_slip_kinematics`, :func:`integrate_kinematic_trajectory`).

Frames: vehicle x forward, y left, z up; positive yaw rate = left turn (right track faster).
"""
from __future__ import annotations

import bisect
import csv
import io
import math
import struct
import zlib
from dataclasses import astuple, dataclass
from pathlib import Path
from typing import Sequence, Union

import numpy as np
import scipy.io
from numpy.typing import ArrayLike

from bunker_exudyn.schema import InputError, one_line


def csv_number(cell: str) -> float:
    """A number of a CSV cell as written in a table: Python's float() without its underscore
    digit separators (``1_0`` is not 10). Raises ValueError otherwise."""
    if "_" in cell:
        raise ValueError(f"not a number: {cell!r}")
    return float(cell)


#: Largest accepted magnitude of a sprocket speed [rad/s]. At the belt pitch radius of 0.0856 m
#: this is about 5.1 m/s of track speed, several times anything the robot is driven at (the
#: recorded files peak at 10.9 rad/s). A larger value almost surely is a unit error (rpm,
#: motor-shaft speed or deg/s), so it is rejected rather than simulated.
MAX_ABS_SPROCKET_SPEED_RAD_PER_S: float = 60.0
#: Largest |commanded forward speed| [m/s] (CLI, sweeps, stepping API): the controller map turns
#: it into about 58 rad/s of sprocket speed, just inside MAX_ABS_SPROCKET_SPEED_RAD_PER_S.
MAX_ABS_V_M_PER_S: float = 5.0
#: Largest |commanded yaw rate| [rad/s] (about 41 rad/s of sprocket speed with V = 0).
MAX_ABS_OMEGA_RAD_PER_S: float = 10.0

#: Latest accepted sample time of a recorded input file [s] (the CLI's --duration limit; a
#: larger one is most likely a time column in milliseconds). The run lasts as long as the file.
MAX_FILE_TIME_S: float = 3600.0

#: Shortest accepted sample interval of a recorded input file [s] (recorders sample at 10-20 ms;
#: a shorter interval is a unit error, and the filter divides by it).
MIN_FILE_SAMPLE_INTERVAL_S: float = 1e-6

#: Cut-off frequency of the MSL ``Rotational.Sources.Speed`` first-order filter (f_crit) [Hz].
DEFAULT_FILTER_CUTOFF_HZ: float = 50.0

#: Tolerance used to decide whether a grid sample lies at (or after) a command time [s].
_TIME_TOLERANCE_S: float = 1e-9

_MAT_FIELDS: tuple[str, str, str] = ("t", "speed0", "speed1")
_CSV_FIELDS: tuple[str, str, str] = ("time_s", "right_rad_per_s", "left_rad_per_s")
_CSV_TIME_ALIASES: tuple[str, str] = ("time_s", "t_s")

PathLike = Union[str, Path]


class RecordedInputError(InputError):
    """Invalid input file or input data; the message is one line naming file, field and rule."""


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def _label(source: str) -> str:
    """Short name of a source for error messages: the file name for paths, else the text.

    Only a source that ends in ``.mat`` / ``.csv`` is a path: a description such as
    "both sprockets at 10 rad/s" contains a slash but is no file.
    """
    if source.lower().endswith((".mat", ".csv")):
        return Path(source).name
    return source


def _as_vector(label: str, name: str, value: object) -> np.ndarray:
    """Return ``value`` as a 1-D float array, accepting 1 x N, N x 1 and 1-D input.

    Parameters
    ----------
    label : str
        File name or description used in error messages [-].
    name : str
        Field name used in error messages [-].
    value : object
        Array-like data [unit of the field].

    Returns
    -------
    np.ndarray
        1-D float64 copy [unit of the field].
    """
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise RecordedInputError(
            f"{label}: field '{name}' must contain real numbers (got dtype {array.dtype})"
        )
    if array.ndim == 2 and 1 in array.shape:
        array = array.reshape(-1)
    if array.ndim != 1:
        raise RecordedInputError(
            f"{label}: field '{name}' must be a 1 x N row of numbers (got shape {array.shape})"
        )
    return np.array(array, dtype=np.float64)


def _check_finite(label: str, name: str, values: np.ndarray) -> None:
    """Raise :class:`InputError` if ``values`` contains NaN or inf."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise RecordedInputError(
            f"{label}: field '{name}' must be finite (sample {bad[0]} is {values[bad[0]]})"
        )


def _check_time(label: str, name: str, time_s: np.ndarray) -> None:
    """Raise :class:`InputError` unless ``time_s`` has >= 2 samples, starts >= 0, increases."""
    if time_s.size < 2:
        raise RecordedInputError(f"{label}: field '{name}' must have at least 2 samples (got {time_s.size})")
    _check_finite(label, name, time_s)
    if time_s[0] < 0.0:
        raise RecordedInputError(f"{label}: field '{name}' must start at >= 0 s (got {float(time_s[0])!r})")
    bad = np.flatnonzero(np.diff(time_s) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise RecordedInputError(
            f"{label}: field '{name}' must be strictly increasing "
            f"(sample {k} = {float(time_s[k])!r} <= sample {k - 1} = {float(time_s[k - 1])!r})"
        )


def _check_file_time(label: str, name: str, time_s: np.ndarray) -> None:
    """Raise :class:`InputError` unless a file's (valid) time ends <= MAX_FILE_TIME_S and its
    samples are at least MIN_FILE_SAMPLE_INTERVAL_S apart."""
    if time_s[-1] > MAX_FILE_TIME_S:
        raise RecordedInputError(
            f"{label}: field '{name}' must end at <= {MAX_FILE_TIME_S:g} s "
            f"(got {float(time_s[-1])!r} s; a time column in ms?)"
        )
    short = np.flatnonzero(np.diff(time_s) < MIN_FILE_SAMPLE_INTERVAL_S)
    if short.size:
        k = int(short[0]) + 1
        raise RecordedInputError(
            f"{label}: field '{name}' samples must be >= {MIN_FILE_SAMPLE_INTERVAL_S:g} s apart "
            f"(sample {k} = {float(time_s[k])!r}, sample {k - 1} = {float(time_s[k - 1])!r})"
        )


def _check_speed(label: str, name: str, speed: np.ndarray, n_time: int, time_name: str) -> None:
    """Raise :class:`InputError` on a length mismatch, NaN/inf or an absurd magnitude."""
    if speed.size != n_time:
        raise RecordedInputError(
            f"{label}: field '{name}' must have as many samples as '{time_name}' "
            f"({n_time}), got {speed.size}"
        )
    _check_finite(label, name, speed)
    bad = np.flatnonzero(np.abs(speed) > MAX_ABS_SPROCKET_SPEED_RAD_PER_S)
    if bad.size:
        raise RecordedInputError(
            f"{label}: field '{name}' must satisfy |speed| <= "
            f"{MAX_ABS_SPROCKET_SPEED_RAD_PER_S:g} rad/s (sample {bad[0]} is {float(speed[bad[0]])!r})"
        )


def _validated(
    label: str, names: Sequence[str], time_s: object, right: object, left: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate a (time, right, left) triple and return read-only float arrays.

    Parameters
    ----------
    label : str
        File name or description used in error messages [-].
    names : Sequence[str]
        Names of the time, right and left fields as the user knows them [-].
    time_s, right, left : object
        Array-like time [s] and sprocket speeds [rad/s].

    Returns
    -------
    tuple of np.ndarray
        Time [s], right speed [rad/s], left speed [rad/s].
    """
    t = _as_vector(label, names[0], time_s)
    r = _as_vector(label, names[1], right)
    w = _as_vector(label, names[2], left)
    _check_time(label, names[0], t)
    _check_speed(label, names[1], r, t.size, names[0])
    _check_speed(label, names[2], w, t.size, names[0])
    for array in (t, r, w):
        array.setflags(write=False)
    return t, r, w


def _scalar_or_array(value: np.ndarray, scalar: bool) -> float | np.ndarray:
    """Return a Python float for scalar queries, the array otherwise."""
    return float(value) if scalar else value


# --------------------------------------------------------------------------------------------
# commands and controller map
# --------------------------------------------------------------------------------------------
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
        return _scalar_or_array(right, scalar), _scalar_or_array(left, scalar)


# Derivation (derive_controller_map on the recorded files, windows inclusive, see
# tests/unit/test_inputs.py which recomputes these numbers):
#   Fig_15 (V_cmd = 0.5 m/s, omega_cmd = 1 rad/s), window 8-38.9 s (1546 samples):
#       mean((right + left)/2) = 5.789338 rad/s -> r_eff = 0.5 / 5.789338 = 0.0863657 m
#       mean(right - left)     = 8.176889 rad/s -> B_eff = r_eff * 8.176889 / 1 = 0.706202 m
#   Fig_18 (V_cmd = 0, omega_cmd = 1 rad/s), window 8-38.4 s (1521 samples), r_eff of Fig_15:
#       mean(right - left)     = 8.031412 rad/s -> B_eff = 0.0863657 * 8.031412 = 0.693638 m
#   B_eff = mean of both = 0.699920 m (i.e. 8.10 rad/s of right-left difference per rad/s).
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
        active = t >= segment.start_s - _TIME_TOLERANCE_S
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


def _uniform_grid(end_s: float, dt_s: float) -> np.ndarray:
    """Grid 0, dt, 2 dt, ... up to ``end_s``; ``end_s`` is appended if it is not on the grid."""
    n_steps = int(math.floor(end_s / dt_s + 1e-9))
    grid = np.arange(n_steps + 1, dtype=float) * dt_s
    if end_s - grid[-1] > _TIME_TOLERANCE_S:
        grid = np.append(grid, end_s)
    return grid


# --------------------------------------------------------------------------------------------
# speed profile
# --------------------------------------------------------------------------------------------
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
        arrays = _validated(
            _label(self.source) or "SprocketSpeedProfile",
            _CSV_FIELDS,
            self.time_s,
            self.right_rad_per_s,
            self.left_rad_per_s,
        )
        for name, array in zip(_CSV_FIELDS, arrays):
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
        return _scalar_or_array(right, scalar), _scalar_or_array(left, scalar)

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
        keep = self.time_s < end_s - _TIME_TOLERANCE_S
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
        """Read a recorded ``Fig_NN_speeds.mat`` file.

        Parameters
        ----------
        path : str or Path
            MATLAB 5 file with 1 x N rows ``t`` [s], ``speed0`` (right) and ``speed1`` (left)
            [rad/s of the sprocket, positive = forward].

        Returns
        -------
        SprocketSpeedProfile
            The validated profile [-].
        """
        path = Path(path)
        label = path.name
        expected = "expected fields 't', 'speed0', 'speed1' as 1 x N rows"
        if not path.is_file():
            raise RecordedInputError(f"{label}: file not found ({path}); {expected}")
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise RecordedInputError(f"{label}: cannot read the file ({exc.strerror or exc}); {expected}") from None
        # scipy's reader indexes C tables with type and class codes taken from the file, so a
        # corrupt file can crash the process (segmentation fault, scipy 1.17): check the layout
        # first, then let loadmat read only the three fields
        try:
            present, classes = _mat5_layout(raw, _MAT_FIELDS)
        except _Mat5Error as exc:
            raise RecordedInputError(f"{label}: file is not a readable MATLAB 5 file ({exc}); {expected}") from None
        if classes:
            name, kind = next(iter(classes.items()))
            raise RecordedInputError(f"{label}: field '{name}' must contain real numbers (got a MATLAB {kind} array)")
        try:
            content = scipy.io.loadmat(io.BytesIO(raw), variable_names=list(_MAT_FIELDS))
        except Exception as exc:  # noqa: BLE001 - a corrupt file makes the parser fail in many ways
            # (zlib.error, IndexError, struct errors, ...): any of them means "not readable"
            reason = one_line(exc) or type(exc).__name__
            raise RecordedInputError(
                f"{label}: file is not a readable MATLAB 5 file ({reason[:200]}); {expected}"
            ) from None
        for name in _MAT_FIELDS:
            if name not in content:
                raise RecordedInputError(
                    f"{label}: field '{name}' missing (file has {present}); {expected}"
                )
        arrays = _validated(label, _MAT_FIELDS, *(content[name] for name in _MAT_FIELDS))
        _check_file_time(label, _MAT_FIELDS[0], arrays[0])
        return cls(*arrays, source=str(path))

    @classmethod
    def from_csv(cls, path: PathLike) -> "SprocketSpeedProfile":
        """Read a CSV file with the header ``time_s,right_rad_per_s,left_rad_per_s``.

        ``t_s`` is accepted instead of ``time_s``. Blank lines are ignored.

        Parameters
        ----------
        path : str or Path
            CSV file: time [s], right and left sprocket speed [rad/s].

        Returns
        -------
        SprocketSpeedProfile
            The validated profile [-].
        """
        path = Path(path)
        label = path.name
        header_text = ",".join(_CSV_FIELDS)
        if not path.is_file():
            raise RecordedInputError(f"{label}: file not found ({path}); expected header '{header_text}'")
        try:
            with path.open(newline="", encoding="utf-8") as stream:
                reader = csv.reader(stream)
                numbered = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
            rows = [row for _, row in numbered]
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            raise RecordedInputError(
                f"{label}: file is not a readable CSV file ({one_line(exc)}); "
                f"expected header '{header_text}'"
            ) from exc
        if not rows:
            raise RecordedInputError(f"{label}: header row missing (file is empty); expected '{header_text}'")
        header = [cell.strip() for cell in rows[0]]
        if len(header) != 3 or header[0] not in _CSV_TIME_ALIASES or header[1:] != list(_CSV_FIELDS[1:]):
            raise RecordedInputError(
                f"{label}: header must be '{header_text}' ('t_s' accepted for time), "
                f"got '{','.join(header)}'"
            )
        columns = _parse_csv_rows(label, header, rows[1:], [line for line, _ in numbered[1:]])
        arrays = _validated(label, header, *columns)
        _check_file_time(label, header[0], arrays[0])
        return cls(*arrays, source=str(path))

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
        time_s = _uniform_grid(end_s, dt_s)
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
        np.savetxt(Path(path), table, fmt="%.17g", delimiter=",", header=",".join(_CSV_FIELDS), comments="")


def _parse_csv_rows(
    label: str, header: Sequence[str], rows: Sequence[Sequence[str]], lines: Sequence[int] | None = None
) -> list[np.ndarray]:
    """Convert CSV data rows to three float columns; line numbers are those of the file.

    Parameters
    ----------
    label : str
        File name for error messages [-].
    header : Sequence[str]
        Column names [-].
    rows : Sequence[Sequence[str]]
        Data rows as read by :mod:`csv` [-].
    lines : Sequence[int], optional
        File line of each row (default: the header is line 1, rows follow without gaps) [-].

    Returns
    -------
    list of np.ndarray
        Time [s], right and left speed [rad/s].
    """
    columns: list[list[float]] = [[], [], []]
    for line, row in zip(range(2, len(rows) + 2) if lines is None else lines, rows):
        if len(row) != len(header):
            raise RecordedInputError(
                f"{label}: row {line} must have {len(header)} values "
                f"({','.join(header)}), got {len(row)}"
            )
        for column, (name, cell) in enumerate(zip(header, row)):
            try:
                columns[column].append(csv_number(cell))
            except ValueError:
                raise RecordedInputError(
                    f"{label}: field '{name}' row {line} is not a number ({cell.strip()!r})"
                ) from None
    return [np.array(column, dtype=float) for column in columns]


# --------------------------------------------------------------------------------------------
# MAT 5 layout check (before scipy.io.loadmat sees the bytes)
# --------------------------------------------------------------------------------------------
class _Mat5Error(ValueError):
    """The bytes are not a well-formed MATLAB 5 file (the message says where)."""


#: Bytes per value of the MAT 5 numeric data types (miINT8 ... miUINT64; 8, 10, 11 are reserved).
_MI_ITEMSIZE: dict[int, int] = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8}
_MI_TYPES = frozenset(_MI_ITEMSIZE) | {14, 15, 16, 17, 18}  # + miMATRIX, miCOMPRESSED, miUTF8/16/32
_MX_NUMERIC = range(6, 16)  # mxDOUBLE_CLASS ... mxUINT64_CLASS
_MX_KINDS = {1: "cell", 2: "struct", 3: "object", 4: "char", 5: "sparse", 16: "function handle", 17: "opaque"}
#: Largest decompressed variable accepted [bytes] (a recorded input is a few hundred kB).
_MAX_MAT_ELEMENT_BYTES = 256 * 2 ** 20


def _mat5_tag(buf: bytes, pos: int, end: int, order: str) -> tuple[int, int, int, int]:
    """(data type, byte count, data start, next element) of the element tag at ``pos``."""
    if pos + 8 > end:
        raise _Mat5Error(f"element at byte {pos} runs past the end")
    first, second = struct.unpack_from(order + "II", buf, pos)
    if first >> 16:  # small data element: type and count in 4 bytes, data in the next 4
        mdtype, nbytes, start, following = first & 0xFFFF, first >> 16, pos + 4, pos + 8
        if nbytes > 4:
            raise _Mat5Error(f"small element at byte {pos} claims {nbytes} bytes")
    else:
        mdtype, nbytes, start = first, second, pos + 8
        if nbytes > end - start:
            raise _Mat5Error(f"element at byte {pos} claims {nbytes} bytes, {end - start} left")
        following = min(start + nbytes + (-nbytes % 8), end)
    if mdtype not in _MI_TYPES:
        raise _Mat5Error(f"unknown data type {mdtype} at byte {pos}")
    return mdtype, nbytes, start, following


def _mat5_matrix(buf: bytes, start: int, end: int, order: str, body: bool) -> tuple[str, int, bool]:
    """Check an miMATRIX element's flags, dimensions and name (and, with ``body``, its numeric
    data); return (name, MATLAB class, complex)."""
    mdtype, nbytes, data, pos = _mat5_tag(buf, start, end, order)
    if mdtype != 6 or nbytes != 8:
        raise _Mat5Error(f"array flags at byte {start} are not 2 x uint32")
    flags = struct.unpack_from(order + "I", buf, data)[0]
    mclass, is_complex = flags & 0xFF, bool(flags & 0x800)
    if not 1 <= mclass <= 17:
        raise _Mat5Error(f"unknown MATLAB class {mclass} at byte {data}")
    at = pos
    mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
    if mdtype != 5 or nbytes % 4 or nbytes < 8:
        raise _Mat5Error(f"dimensions at byte {at} are not >= 2 int32")
    dims = struct.unpack_from(f"{order}{nbytes // 4}i", buf, data)
    if min(dims) < 0:
        raise _Mat5Error(f"negative dimension {min(dims)} at byte {data}")
    at = pos
    mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
    if mdtype != 1:
        raise _Mat5Error(f"array name at byte {at} is not int8 text")
    name = buf[data:data + nbytes].decode("latin-1")
    if body and mclass in _MX_NUMERIC:
        count = math.prod(dims)
        for part in ("real", "imaginary")[: 1 + is_complex]:
            at = pos
            mdtype, nbytes, data, pos = _mat5_tag(buf, at, end, order)
            if mdtype not in _MI_ITEMSIZE or nbytes != count * _MI_ITEMSIZE[mdtype]:
                raise _Mat5Error(f"{part} part of '{name}' at byte {at} does not hold {count} numbers")
    return name, mclass, is_complex


def _mat5_layout(raw: bytes, fields: Sequence[str]) -> tuple[list[str], dict[str, str]]:
    """Check the layout of a MATLAB 5 file (header, every variable's tag, flags, dimensions and
    name, the numeric data of ``fields``); return the variable names and, for those of
    ``fields`` that are not real numeric arrays, their kind (cell, char, complex, ...)."""
    if len(raw) < 128:
        raise _Mat5Error("shorter than the 128-byte MATLAB 5 header")
    order = {b"IM": "<", b"MI": ">"}.get(raw[126:128])
    if order is None:
        raise _Mat5Error("no MATLAB 5 header (a MATLAB 4 file, or no MAT file)")
    if struct.unpack_from(order + "H", raw, 124)[0] != 0x0100:
        raise _Mat5Error("not version 5 (a MATLAB 7.3 file is HDF5: save with -v7)")
    names: list[str] = []
    kinds: dict[str, str] = {}
    pos = 128
    while pos < len(raw):
        mdtype, nbytes, data, _ = _mat5_tag(raw, pos, len(raw), order)
        buf, start, end = raw, data, data + nbytes
        if mdtype == 15:  # miCOMPRESSED: one zlib-compressed element
            inflate = zlib.decompressobj()
            try:
                buf = inflate.decompress(raw[data:data + nbytes], _MAX_MAT_ELEMENT_BYTES)
            except zlib.error as exc:
                raise _Mat5Error(f"compressed element at byte {pos}: {exc}") from None
            if inflate.unconsumed_tail:
                raise _Mat5Error(f"compressed element at byte {pos} inflates beyond "
                                 f"{_MAX_MAT_ELEMENT_BYTES // 2 ** 20} MiB")
            mdtype, inner, start, _ = _mat5_tag(buf, 0, len(buf), order)
            end = start + inner
        if mdtype != 14:
            raise _Mat5Error(f"element at byte {pos} is not a variable (type {mdtype})")
        name, mclass, is_complex = _mat5_matrix(buf, start, end, order, body=False)
        names.append(name)
        if name in fields:  # loadmat will read its data: check that too
            _mat5_matrix(buf, start, end, order, body=True)
            if mclass not in _MX_NUMERIC or is_complex:
                kinds[name] = "complex" if mclass in _MX_NUMERIC else _MX_KINDS.get(mclass, "non-numeric")
        pos = data + nbytes
    return sorted(names), kinds


# --------------------------------------------------------------------------------------------
# controller-map derivation
# --------------------------------------------------------------------------------------------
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
        f"derived from {_label(profile.source)} over {t0_s:g}-{t1_s:g} s "
        f"(V_cmd = {v_cmd_m_per_s:g} m/s, omega_cmd = {omega_cmd_rad_per_s:g} rad/s)"
    )
    return ControllerMap(rolling_radius_m, track_width_m, source)


# --------------------------------------------------------------------------------------------
# first-order speed filter (MSL Rotational.Sources.Speed, exact = false)
# --------------------------------------------------------------------------------------------
def _ramp_lag_integral(x: np.ndarray | float) -> np.ndarray | float:
    """phi(x) = x - (1 - exp(-x)) = x + expm1(-x), accurate also for small x >= 0 [-].

    For x < 0.05 a Taylor series (relative error < 1e-18) avoids the cancellation.
    """
    x = np.asarray(x, dtype=float)
    series = x * x * (1 / 2 - x * (1 / 6 - x * (1 / 24 - x * (1 / 120 - x * (
        1 / 720 - x * (1 / 5040 - x * (1 / 40320 - x * (1 / 362880 - x / 3628800))))))))
    direct = x + np.expm1(-np.maximum(x, 0.05))
    return np.where(x < 0.05, series, direct)


@dataclass(frozen=True, eq=False)
class _FirstOrderResponse:
    """Exact response of dw/dt = (w_ref - w) / tau to a piecewise-linear w_ref, and its integral.

    On a segment starting at knot t_k with reference u_k + s_k (t - t_k) and error
    e = w - w_ref, de/dt = -e / tau - s_k. With h = t - t_k, x = h / tau, E = exp(-x):

    * e(h) = e_k E - s_k tau (1 - E)
    * w(h) = u_k + s_k h + e(h)
    * theta(h) = theta_k + u_k h + s_k h^2 / 2 + e_k tau (1 - E) - s_k tau^2 (x - (1 - E))

    (the last two terms are the integral of e). Knots start at t = 0 with w(0) = w_ref(0) and
    theta(0) = 0; after the last knot s = 0 (the reference is held).
    """

    knot_time_s: np.ndarray
    reference: np.ndarray
    slope: np.ndarray
    error: np.ndarray
    angle_rad: np.ndarray
    time_constant_s: float

    @classmethod
    def build(
        cls, time_s: np.ndarray, reference: np.ndarray, time_constant_s: float
    ) -> "_FirstOrderResponse":
        """Precompute error and angle at the knots.

        Parameters
        ----------
        time_s : np.ndarray
            Knot times, strictly increasing, first >= 0 [s].
        reference : np.ndarray
            Reference speed at the knots [rad/s].
        time_constant_s : float
            Filter time constant tau [s].

        Returns
        -------
        _FirstOrderResponse
            Response ready for evaluation [-].
        """
        if time_s[0] > 0.0:  # reference held at its first value on [0, t_0]
            time_s = np.concatenate([[0.0], time_s])
            reference = np.concatenate([[reference[0]], reference])
        slope = np.zeros_like(reference)
        slope[:-1] = np.diff(reference) / np.diff(time_s)
        tau = time_constant_s
        h = np.diff(time_s)
        # e_{k+1} = e_k exp(-h_k/tau) + (response to the slope from e = 0): a linear recurrence,
        # run on floats; the segment terms themselves are evaluated vectorised (dense recorded
        # profiles have thousands of knots)
        decay = np.exp(-h / tau).tolist()
        forced, _ = _segment_terms(h, tau, 0.0, slope[:-1])
        errors = [0.0]
        for d, f in zip(decay, forced.tolist()):
            errors.append(errors[-1] * d + f)
        error = np.array(errors)
        _, integral = _segment_terms(h, tau, error[:-1], slope[:-1])
        angle = np.concatenate([[0.0], np.cumsum(reference[:-1] * h + slope[:-1] * h * h / 2.0 + integral)])
        for array in (time_s, reference, slope, error, angle):
            array.setflags(write=False)
        return cls(time_s, reference, slope, error, angle, tau)

    def _segment(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and time since its knot for each query time."""
        if np.any(t_s < 0.0) or not np.all(np.isfinite(t_s)):
            raise ValueError("FilteredSpeeds: query times must be finite and >= 0 s")
        index = np.clip(np.searchsorted(self.knot_time_s, t_s, side="right") - 1, 0, None)
        return index, t_s - self.knot_time_s[index]

    def speed(self, t_s: np.ndarray) -> np.ndarray:
        """Filtered speed w(t) [rad/s] at times ``t_s`` [s]."""
        return self.state(t_s)[0]

    def state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Filtered speed w(t) [rad/s] and angle theta(t) [rad] at times ``t_s`` [s] (one segment
        lookup for both)."""
        k, h = self._segment(t_s)
        lag, integral = _segment_terms(h, self.time_constant_s, self.error[k], self.slope[k])
        return (self.reference[k] + self.slope[k] * h + lag,
                self.angle_rad[k] + self.reference[k] * h + self.slope[k] * h * h / 2.0 + integral)

    def angle(self, t_s: np.ndarray) -> np.ndarray:
        """Angle theta(t) = integral of w from 0 [rad] at times ``t_s`` [s]."""
        return self.state(t_s)[1]


def _segment_terms(
    h_s: np.ndarray | float, tau_s: float, error_rad_per_s: np.ndarray | float, slope: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """Filter error e(h) and its integral over [0, h] on one ramp segment.

    Parameters
    ----------
    h_s : array or float
        Time since the segment start [s].
    tau_s : float
        Filter time constant [s].
    error_rad_per_s : array or float
        Error w - w_ref at the segment start [rad/s].
    slope : array or float
        Slope of the reference on the segment [rad/s^2].

    Returns
    -------
    tuple of np.ndarray
        e(h) [rad/s] and the integral of e from 0 to h [rad].
    """
    x = np.asarray(h_s, dtype=float) / tau_s
    one_minus_decay = -np.expm1(-x)
    lag = error_rad_per_s * np.exp(-x) - slope * tau_s * one_minus_decay
    integral = error_rad_per_s * tau_s * one_minus_decay - slope * tau_s * tau_s * _ramp_lag_integral(x)
    return lag, integral


@dataclass(frozen=True, eq=False)
class FilteredSpeeds:
    """Sprocket speeds after the first-order filter of the MSL ``Speed`` source, and angles.

    dw/dt = (w_ref - w) 2 pi f_c with w(0) = w_ref(0) and angle(0) = 0, solved in closed form
    for the piecewise-linear reference of a :class:`SprocketSpeedProfile` (exact up to
    rounding; no time stepping). Build it with :meth:`from_profile` or
    :meth:`SprocketSpeedProfile.filtered`.

    Parameters
    ----------
    cutoff_hz : float
        Filter cut-off frequency f_c [Hz].
    source : str
        Description of the reference [-].
    right : _FirstOrderResponse
        Response of the right sprocket [-].
    left : _FirstOrderResponse
        Response of the left sprocket [-].
    """

    cutoff_hz: float
    source: str
    right: _FirstOrderResponse
    left: _FirstOrderResponse

    @classmethod
    def from_profile(
        cls, profile: SprocketSpeedProfile, cutoff_hz: float = DEFAULT_FILTER_CUTOFF_HZ
    ) -> "FilteredSpeeds":
        """Filter a profile.

        Parameters
        ----------
        profile : SprocketSpeedProfile
            Reference speeds (linear interpolation, held outside the table) [-].
        cutoff_hz : float
            Filter cut-off frequency f_c [Hz].

        Returns
        -------
        FilteredSpeeds
            The filtered speeds [-].
        """
        if not (math.isfinite(cutoff_hz) and cutoff_hz > 0.0):
            raise ValueError(f"FilteredSpeeds: cutoff_hz must be finite and > 0 (got {cutoff_hz!r})")
        tau = 1.0 / (2.0 * math.pi * cutoff_hz)
        return cls(
            cutoff_hz,
            f"{profile.source} (first-order filter {cutoff_hz:g} Hz)",
            _FirstOrderResponse.build(profile.time_s, profile.right_rad_per_s, tau),
            _FirstOrderResponse.build(profile.time_s, profile.left_rad_per_s, tau),
        )

    @property
    def time_constant_s(self) -> float:
        """Filter time constant tau = 1 / (2 pi f_c) [s]."""
        return self.right.time_constant_s

    def speed(self, t_s: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """Filtered (right, left) sprocket speed.

        Parameters
        ----------
        t_s : ArrayLike
            Query time(s), >= 0 [s].

        Returns
        -------
        tuple
            Right and left speed [rad/s]; floats for a scalar ``t_s``.
        """
        t = np.asarray(t_s, dtype=float)
        scalar = t.ndim == 0
        return (
            _scalar_or_array(self.right.speed(t), scalar),
            _scalar_or_array(self.left.speed(t), scalar),
        )

    def state(self, t_s: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """((right, left) speed [rad/s], (right, left) angle [rad]) at the time ``t_s`` [s] (the
        interface of :class:`LiveFilteredSpeeds`)."""
        t = np.asarray(float(t_s))
        (w_r, a_r), (w_l, a_l) = self.right.state(t), self.left.state(t)
        return (float(w_r), float(w_l)), (float(a_r), float(a_l))

    def angle(self, t_s: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(right, left) rotor angle = integral of the filtered speed from 0.

        Parameters
        ----------
        t_s : ArrayLike
            Query time(s), >= 0 [s].

        Returns
        -------
        tuple
            Right and left angle [rad]; floats for a scalar ``t_s``.
        """
        t = np.asarray(t_s, dtype=float)
        scalar = t.ndim == 0
        return (
            _scalar_or_array(self.right.angle(t), scalar),
            _scalar_or_array(self.left.angle(t), scalar),
        )


class LiveFilteredSpeeds:
    """Sprocket speeds for a controller in the loop: a zero-order-hold reference set at run time,
    through the same first-order filter as :class:`FilteredSpeeds` (exact, closed form).

    The reference starts at zero at t = 0; :meth:`set_reference` holds new values from time
    ``t_s`` on. The filter state at each knot is kept, so :meth:`speed` and :meth:`angle` can be
    queried at any t >= 0 (the solver asks for times inside the current step, the recorder for
    the start of a step).

    Parameters
    ----------
    cutoff_hz : float
        Filter cut-off frequency f_c [Hz].
    source : str
        Description [-].
    """

    def __init__(self, cutoff_hz: float = DEFAULT_FILTER_CUTOFF_HZ, source: str = "controller in the loop") -> None:
        if not (math.isfinite(cutoff_hz) and cutoff_hz > 0.0):
            raise ValueError(f"LiveFilteredSpeeds: cutoff_hz must be finite and > 0 (got {cutoff_hz!r})")
        self.cutoff_hz = cutoff_hz
        self.source = source
        self.time_constant_s = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.knot_time_s: list[float] = [0.0]
        # per knot: (reference, speed, angle) of (right, left)
        self._knots: list[tuple[tuple[float, float], tuple[float, float], tuple[float, float]]] = [
            ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))]

    def state(self, t_s: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """(speeds, angles) at ``t_s``: e(h) = e_k exp(-h/tau), angle = a_k + u h + e_k tau (1 - exp(-h/tau))
        on the segment of knot k (scalar math: this is the reduced model's hot path)."""
        if not (math.isfinite(t_s) and t_s >= 0.0):
            raise ValueError("LiveFilteredSpeeds: query times must be finite and >= 0 s")
        k = max(bisect.bisect_right(self.knot_time_s, t_s) - 1, 0)
        (u_r, u_l), (w_r, w_l), (a_r, a_l) = self._knots[k]
        h = t_s - self.knot_time_s[k]
        decay_minus_one = math.expm1(-h / self.time_constant_s)  # exact for small h
        decay = 1.0 + decay_minus_one
        gain = -self.time_constant_s * decay_minus_one
        return ((u_r + (w_r - u_r) * decay, u_l + (w_l - u_l) * decay),
                (a_r + u_r * h + (w_r - u_r) * gain, a_l + u_l * h + (w_l - u_l) * gain))

    def set_reference(self, t_s: float, right_rad_per_s: float, left_rad_per_s: float) -> None:
        """Hold the reference (right, left) [rad/s] from ``t_s`` [s] on (t_s >= the last knot)."""
        if t_s < self.knot_time_s[-1] - 1e-12:
            raise ValueError(f"LiveFilteredSpeeds: reference time {t_s} s is before the last one "
                             f"({self.knot_time_s[-1]} s)")
        speed, angle = self.state(t_s)
        knot = ((float(right_rad_per_s), float(left_rad_per_s)), speed, angle)
        if t_s <= self.knot_time_s[-1] + 1e-12:
            self._knots[-1] = knot  # same instant: the newer reference wins
        else:
            self.knot_time_s.append(float(t_s))
            self._knots.append(knot)

    def reference(self, t_s: float) -> tuple[float, float]:
        """Held (unfiltered) reference (right, left) at ``t_s`` [rad/s]."""
        k = max(bisect.bisect_right(self.knot_time_s, t_s) - 1, 0)
        return self._knots[k][0]

    def speed(self, t_s: float) -> tuple[float, float]:
        """Filtered (right, left) sprocket speed at ``t_s`` [rad/s]."""
        return self.state(float(t_s))[0]

    def angle(self, t_s: float) -> tuple[float, float]:
        """(right, left) angle = integral of the filtered speed from 0 at ``t_s`` [rad]."""
        return self.state(float(t_s))[1]


def track_slip(
    v_x_m_per_s: ArrayLike, yaw_rate_rad_per_s: ArrayLike, track_y_m: float, rolling_radius_m: float,
    sprocket_rad_per_s: ArrayLike, min_speed_m_per_s: float = 1e-3,
) -> float | np.ndarray:
    """Longitudinal slip i = 1 - v_track / (r omega_s) of one track.

    ``v_track = v_x - omega_z y`` is the ground speed of the track's centre line at lateral
    position ``y`` (vehicle frame, left positive). Positive: driving slip; negative: skid. NaN
    where |r omega_s| < ``min_speed_m_per_s``.

    Parameters
    ----------
    v_x_m_per_s : ArrayLike
        Forward speed of the vehicle, vehicle frame [m/s].
    yaw_rate_rad_per_s : ArrayLike
        Yaw rate omega_z [rad/s].
    track_y_m : float
        Lateral position of the track centre line (+gauge/2 left, -gauge/2 right) [m].
    rolling_radius_m : float
        No-slip rolling radius r [m].
    sprocket_rad_per_s : ArrayLike
        Sprocket speed relative to the chassis [rad/s].
    min_speed_m_per_s : float
        Smallest |r omega_s| with a defined slip [m/s].

    Returns
    -------
    float or ndarray
        Slip [-].
    """
    theoretical = rolling_radius_m * np.asarray(sprocket_rad_per_s, dtype=float)
    v_track = np.asarray(v_x_m_per_s, dtype=float) - np.asarray(yaw_rate_rad_per_s, dtype=float) * track_y_m
    with np.errstate(divide="ignore", invalid="ignore"):
        slip = np.where(np.abs(theoretical) >= min_speed_m_per_s, 1.0 - v_track / theoretical, np.nan)
    return float(slip) if slip.ndim == 0 else slip


# --------------------------------------------------------------------------------------------
# kinematic (no-slip) prediction
# --------------------------------------------------------------------------------------------
def no_slip_kinematics(
    right_rad_per_s: ArrayLike,
    left_rad_per_s: ArrayLike,
    rolling_radius_m: float,
    track_width_m: float,
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Forward speed and yaw rate of a skid-steered vehicle whose tracks do not slip.

    ``v = r (wR + wL) / 2``, ``omega = r (wR - wL) / B``.

    Parameters
    ----------
    right_rad_per_s, left_rad_per_s : ArrayLike
        Right and left sprocket speed [rad/s].
    rolling_radius_m : float
        Rolling radius r [m].
    track_width_m : float
        Track width (gauge) B [m].

    Returns
    -------
    tuple
        Forward speed v [m/s] and yaw rate omega, positive = left turn [rad/s]; floats for
        scalar input.
    """
    right = np.asarray(right_rad_per_s, dtype=float)
    left = np.asarray(left_rad_per_s, dtype=float)
    v = rolling_radius_m * (right + left) / 2.0
    omega = rolling_radius_m * (right - left) / track_width_m
    scalar = v.ndim == 0
    return _scalar_or_array(v, scalar), _scalar_or_array(omega, scalar)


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
    time_s = np.union1d(_uniform_grid(end_s, dt_s), knots)
    right, left = profile.at(time_s)
    v, omega = no_slip_kinematics(right, left, rolling_radius_m, track_width_m)
    x0_m, y0_m, yaw0_rad = initial_pose
    yaw = yaw0_rad + _cumulative_trapezoid(omega, time_s)
    x = x0_m + _cumulative_trapezoid(v * np.cos(yaw), time_s)
    y = y0_m + _cumulative_trapezoid(v * np.sin(yaw), time_s)
    return KinematicTrajectory(time_s, x, y, yaw, v, omega)

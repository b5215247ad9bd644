"""Comparison metrics between simulated and reference (measured or digitised) signals.

* :func:`theil_inequality_coefficient` - the paper's eq. (6), TIC in [0, 1].
* :func:`compare_signals` - resample onto the reference time base and compute TIC, RMSE,
  largest error and Pearson correlation.
* :func:`lowpass` - zero-phase Butterworth low-pass of a uniformly resampled signal, for
  comparisons restricted to the slow dynamics.
* :func:`load_reference_csv` - read a reference CSV whose column names carry their unit.
"""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Union

import numpy as np
from numpy.typing import ArrayLike

from bunker_exudyn.io.recorded_inputs import csv_number
from bunker_exudyn.schema import InputError, check_input_file

#: Unit suffixes a reference column name may end with (longest match wins, so
#: ``yaw_rate_rad_per_s`` has the unit ``rad_per_s``, not ``s``).
ALLOWED_UNIT_SUFFIXES: tuple[str, ...] = (
    "_s", "_m", "_rad", "_deg", "_m_per_s", "_rad_per_s", "_deg_per_s", "_m_per_s2", "_g",
    "_N", "_Pa",
)

#: Name of the time column of a reference CSV (must be the first column).
TIME_COLUMN: str = "time_s"

PathLike = Union[str, Path]


class ReferenceFileError(InputError):
    """Invalid reference CSV; the message is one line naming file, column and what is allowed."""


# --------------------------------------------------------------------------------------------
# metrics
# --------------------------------------------------------------------------------------------
def _finite_pair(simulated: ArrayLike, measured: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Return both signals as 1-D float arrays; ValueError on empty, NaN/inf or length mismatch."""
    y = np.asarray(simulated, dtype=float).reshape(-1)
    y_m = np.asarray(measured, dtype=float).reshape(-1)
    if y.size != y_m.size:
        raise ValueError(f"signals must have the same length (got {y.size} and {y_m.size})")
    if y.size == 0:
        raise ValueError("signals must not be empty")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(y_m))):
        raise ValueError("signals must not contain NaN or inf")
    return y, y_m


def theil_inequality_coefficient(simulated: ArrayLike, measured: ArrayLike) -> float:
    """Theil inequality coefficient, eq. (6) of the paper.

    ``TIC = sqrt(sum (y - y_m)^2) / (sqrt(sum y^2) + sqrt(sum y_m^2))``; 0 = identical,
    1 = worst (e.g. opposite signals, or one signal identically zero). Two all-zero signals
    are identical and give 0.

    Parameters
    ----------
    simulated : ArrayLike
        Simulated samples y [any unit].
    measured : ArrayLike
        Measured samples y_m at the same instants [same unit].

    Returns
    -------
    float
        TIC [-].

    Raises
    ------
    ValueError
        On a length mismatch, empty input or NaN/inf anywhere.
    """
    y, y_m = _finite_pair(simulated, measured)
    denominator = math.sqrt(float(np.sum(y * y))) + math.sqrt(float(np.sum(y_m * y_m)))
    if denominator == 0.0:
        return 0.0
    return math.sqrt(float(np.sum((y - y_m) ** 2))) / denominator


def pearson_correlation(simulated: ArrayLike, measured: ArrayLike) -> float:
    """Pearson correlation coefficient; NaN if either signal is constant (zero variance).

    Parameters
    ----------
    simulated : ArrayLike
        Simulated samples [any unit].
    measured : ArrayLike
        Measured samples at the same instants [same unit].

    Returns
    -------
    float
        Correlation in [-1, 1], or NaN for a constant signal [-].
    """
    y, y_m = _finite_pair(simulated, measured)
    dy = y - y.mean()
    dy_m = y_m - y_m.mean()
    norm = math.sqrt(float(np.sum(dy * dy)) * float(np.sum(dy_m * dy_m)))
    if norm == 0.0:
        return math.nan
    return float(np.clip(np.sum(dy * dy_m) / norm, -1.0, 1.0))


@dataclass(frozen=True)
class SignalComparison:
    """Metrics of a simulated signal against a reference on the reference time base.

    Parameters
    ----------
    name : str
        Signal name [-].
    tic : float
        Theil inequality coefficient [-].
    rmse : float
        Root-mean-square error [unit of the signal].
    max_abs_error : float
        Largest absolute error [unit of the signal].
    correlation : float
        Pearson correlation, NaN if either signal is constant on the common base [-].
    n_samples : int
        Number of common samples [-].
    t_start_s, t_end_s : float
        First and last common sample time [s].
    """

    name: str
    tic: float
    rmse: float
    max_abs_error: float
    correlation: float
    n_samples: int
    t_start_s: float
    t_end_s: float


def _time_series(name: str, time_s: ArrayLike, values: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """1-D float time and values; ValueError unless same length, finite, time increasing."""
    t = np.asarray(time_s, dtype=float).reshape(-1)
    y = np.asarray(values, dtype=float).reshape(-1)
    if t.size != y.size or t.size < 2:
        raise ValueError(f"{name}: time and values need the same length >= 2 (got {t.size}, {y.size})")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name}: time and values must not contain NaN or inf")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name}: time must be strictly increasing")
    return t, y


def compare_signals(
    t_sim_s: ArrayLike,
    y_sim: ArrayLike,
    t_ref_s: ArrayLike,
    y_ref: ArrayLike,
    name: str = "",
) -> SignalComparison:
    """Compare a simulated signal with a reference signal sampled at other instants.

    The common time base is the set of reference samples inside the overlap of both time
    ranges; the simulation is linearly interpolated onto it. Then TIC, RMSE, largest absolute
    error and Pearson correlation (NaN if either signal is constant there) are computed.

    Parameters
    ----------
    t_sim_s : ArrayLike
        Simulation sample times, strictly increasing [s].
    y_sim : ArrayLike
        Simulated values [unit of the signal].
    t_ref_s : ArrayLike
        Reference sample times, strictly increasing [s].
    y_ref : ArrayLike
        Reference values [same unit].
    name : str
        Signal name carried into the result [-].

    Returns
    -------
    SignalComparison
        The metrics [-].

    Raises
    ------
    ValueError
        On invalid series or fewer than 2 reference samples in the overlap.
    """
    t_sim, y_s = _time_series(f"{name or 'signal'} (simulation)", t_sim_s, y_sim)
    t_ref, y_r = _time_series(f"{name or 'signal'} (reference)", t_ref_s, y_ref)
    inside = (t_ref >= max(t_sim[0], t_ref[0])) & (t_ref <= min(t_sim[-1], t_ref[-1]))
    if np.count_nonzero(inside) < 2:
        raise ValueError(f"{name or 'signal'}: fewer than 2 reference samples in the time overlap")
    t_common = t_ref[inside]
    measured = y_r[inside]
    simulated = np.interp(t_common, t_sim, y_s)
    error = simulated - measured
    return SignalComparison(
        name=name,
        tic=theil_inequality_coefficient(simulated, measured),
        rmse=float(np.sqrt(np.mean(error * error))),
        max_abs_error=float(np.max(np.abs(error))),
        correlation=pearson_correlation(simulated, measured),
        n_samples=int(t_common.size),
        t_start_s=float(t_common[0]),
        t_end_s=float(t_common[-1]),
    )


def lowpass_min_samples(order: int = 2) -> int:
    """The fewest samples :func:`lowpass` of ``order`` filters (filtfilt's edge padding takes 9 x
    ``order``)."""
    return 9 * order + 1


def lowpass(t_s: ArrayLike, y: ArrayLike, cutoff_Hz: float, order: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Zero-phase (forward-backward) Butterworth low-pass of ``y`` sampled at ``t_s`` [s].

    The series is first resampled linearly onto a uniform grid with its median sample interval;
    returns that grid [s] and the filtered values [unit of ``y``]. The forward-backward pass
    doubles the order and has no phase lag, so filtered signals stay comparable sample by sample.

    Raises
    ------
    ValueError
        On invalid series, a cutoff outside (0, Nyquist) or at most 9 x ``order`` samples
        (filtfilt's edge padding needs more).
    """
    from scipy.signal import butter, filtfilt
    t, values = _time_series("low-pass input", t_s, y)
    dt = float(np.median(np.diff(t)))
    nyquist_Hz = 0.5 / dt
    if not (0.0 < cutoff_Hz < nyquist_Hz):
        raise ValueError(f"lowpass: cutoff {cutoff_Hz} Hz outside (0, {nyquist_Hz:g}) Hz")
    grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    if grid.size < lowpass_min_samples(order):
        raise ValueError(f"lowpass: {grid.size} samples, need at least {lowpass_min_samples(order)}")
    b, a = butter(order, cutoff_Hz / nyquist_Hz)
    return grid, filtfilt(b, a, np.interp(grid, t, values))


# --------------------------------------------------------------------------------------------
# reference files
# --------------------------------------------------------------------------------------------
class ReferenceData(NamedTuple):
    """Content of a reference CSV.

    Parameters
    ----------
    time_s : np.ndarray
        Sample times [s].
    signals : dict[str, tuple[str, np.ndarray]]
        Signal name (column name without the unit suffix) -> (unit, values) [unit].
    """

    time_s: np.ndarray
    signals: dict[str, tuple[str, np.ndarray]]


def split_unit(column: str) -> tuple[str, str] | None:
    """Split ``yaw_rate_rad_per_s`` into (``yaw_rate``, ``rad_per_s``); None if no known unit.

    Parameters
    ----------
    column : str
        Column name [-].

    Returns
    -------
    tuple of str or None
        Signal name and unit, or None if the name has no allowed unit suffix or no name [-].
    """
    for suffix in sorted(ALLOWED_UNIT_SUFFIXES, key=len, reverse=True):
        if column.endswith(suffix) and len(column) > len(suffix):
            return column[: -len(suffix)], suffix[1:]
    return None


def _read_rows(path: Path) -> list[list[str]]:
    """Non-blank CSV rows of ``path`` (cells stripped); ReferenceFileError if unreadable."""
    if not path.exists():
        raise ReferenceFileError(f"{path.name}: file not found ({path})")
    try:
        check_input_file(path)
        with path.open(newline="", encoding="utf-8") as stream:
            rows = [[cell.strip() for cell in row] for row in csv.reader(stream)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReferenceFileError(f"{path.name}: not a readable CSV file ({' '.join(str(exc).split())})") from exc
    return [row for row in rows if any(row)]


def _parse_header(label: str, header: list[str]) -> list[tuple[str, str]]:
    """(name, unit) of each signal column; checks the time column and the unit suffixes."""
    allowed = ", ".join(ALLOWED_UNIT_SUFFIXES)
    if not header or header[0] != TIME_COLUMN:
        first = header[0] if header else ""
        raise ReferenceFileError(
            f"{label}: column '{TIME_COLUMN}' missing (first column is '{first}'; "
            f"the first column must be '{TIME_COLUMN}')"
        )
    if len(header) < 2:
        raise ReferenceFileError(f"{label}: no signal column after '{TIME_COLUMN}'")
    parsed: list[tuple[str, str]] = []
    for column in header[1:]:
        if not re.fullmatch(r"[A-Za-z0-9_]+", column):
            raise ReferenceFileError(
                f"{label}: column {column[:60]!r} must be a name of letters, digits and '_' ending in a unit "
                f"(<name>_<unit>, allowed units: {allowed})"
            )
        split = split_unit(column)
        if split is None:
            raise ReferenceFileError(
                f"{label}: column '{column}' has no known unit suffix (allowed: {allowed})"
            )
        if split[0] in (name for name, _ in parsed) or column == TIME_COLUMN:
            raise ReferenceFileError(f"{label}: column '{column}' duplicates a signal name")
        parsed.append(split)
    return parsed


def _parse_table(label: str, header: list[str], rows: list[list[str]]) -> np.ndarray:
    """Float table (rows x columns); line numbers count the header as line 1."""
    table = np.empty((len(rows), len(header)))
    for i, row in enumerate(rows):
        line = i + 2
        if len(row) != len(header):
            raise ReferenceFileError(
                f"{label}: row {line} must have {len(header)} values, got {len(row)}"
            )
        for j, cell in enumerate(row):
            try:
                value = csv_number(cell)
            except ValueError:
                raise ReferenceFileError(
                    f"{label}: column '{header[j]}' row {line} is not a number ({cell!r})"
                ) from None
            if not math.isfinite(value):
                raise ReferenceFileError(
                    f"{label}: column '{header[j]}' row {line} must be finite (got {cell!r})"
                )
            table[i, j] = value
    return table


def load_reference_csv(path: PathLike) -> ReferenceData:
    """Read a reference CSV ``time_s,<name>_<unit>,...`` (e.g. ``time_s,yaw_rate_rad_per_s``).

    Every column after ``time_s`` must end with a suffix of :data:`ALLOWED_UNIT_SUFFIXES`.
    Time must be strictly increasing; NaN/inf are rejected; blank lines are ignored.

    Parameters
    ----------
    path : str or Path
        CSV file [-].

    Returns
    -------
    ReferenceData
        Time [s] and signals: name -> (unit, values) [unit].

    Raises
    ------
    ReferenceFileError
        One-line message naming file, column and what is allowed.
    """
    path = Path(path)
    label = path.name
    rows = _read_rows(path)
    if not rows:
        raise ReferenceFileError(f"{label}: file is empty (header '{TIME_COLUMN},<name>_<unit>,...' expected)")
    header = rows[0]
    units = _parse_header(label, header)
    table = _parse_table(label, header, rows[1:])
    if table.shape[0] < 2:
        raise ReferenceFileError(f"{label}: column '{TIME_COLUMN}' needs at least 2 rows (got {table.shape[0]})")
    time_s = table[:, 0]
    bad = np.flatnonzero(np.diff(time_s) <= 0.0)
    if bad.size:
        line = int(bad[0]) + 3  # header is line 1, first data row line 2
        raise ReferenceFileError(
            f"{label}: column '{TIME_COLUMN}' must be strictly increasing (row {line} = "
            f"{float(time_s[bad[0] + 1])!r} <= row {line - 1} = {float(time_s[bad[0]])!r})"
        )
    signals = {name: (unit, table[:, j + 1].copy()) for j, (name, unit) in enumerate(units)}
    return ReferenceData(time_s.copy(), signals)

"""The first-order speed filter of the authors' drive source (MSL ``Rotational.Sources.Speed``,
50 Hz), applied exactly to a piecewise-linear reference, rotor angle included
(:class:`FilteredSpeeds`), and its live form for the stepping API (:class:`LiveFilteredSpeeds`).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # annotations only (the profile module imports this one)
    from bunker_exudyn.simulation.inputs import SprocketSpeedProfile


#: Cut-off frequency of the MSL ``Rotational.Sources.Speed`` first-order filter (f_crit) [Hz].
DEFAULT_FILTER_CUTOFF_HZ: float = 50.0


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
    for the piecewise-linear reference of a :class:`~bunker_exudyn.simulation.inputs.SprocketSpeedProfile` (exact up to
    rounding; no time stepping). Build it with :meth:`from_profile` or
    :meth:`~bunker_exudyn.simulation.inputs.SprocketSpeedProfile.filtered`.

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
        """Filtered (right, left) sprocket speed at the time(s) ``t_s`` >= 0 [s]: [rad/s], floats
        for a scalar ``t_s``."""
        return self._both("speed", t_s)

    def state(self, t_s: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """((right, left) speed [rad/s], (right, left) angle [rad]) at the time ``t_s`` [s] (the
        interface of :class:`LiveFilteredSpeeds`)."""
        t = np.asarray(float(t_s))
        (w_r, a_r), (w_l, a_l) = self.right.state(t), self.left.state(t)
        return (float(w_r), float(w_l)), (float(a_r), float(a_l))

    def angle(self, t_s: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(right, left) rotor angle = integral of the filtered speed from 0, at the time(s)
        ``t_s`` >= 0 [s]: [rad], floats for a scalar ``t_s``."""
        return self._both("angle", t_s)

    def _both(self, quantity: str, t_s: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        t = np.asarray(t_s, dtype=float)
        right, left = getattr(self.right, quantity)(t), getattr(self.left, quantity)(t)
        return (float(right), float(left)) if t.ndim == 0 else (right, left)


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

"""Skid-steer kinematics of a tracked vehicle: track slip and the no-slip (kinematic) motion.

Frames: vehicle x forward, y left, z up; positive yaw rate = left turn (right track faster).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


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
    return (float(v) if scalar else v), (float(omega) if scalar else omega)

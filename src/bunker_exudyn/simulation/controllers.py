"""Controllers that drive a simulation through the stepping API as a robot's software would: they
see the pose (ground truth here, as from a localisation system) and command (V, omega) through
the robot's own controller map, once per control period.

Pure pursuit (Coulter 1992, :class:`PurePursuit`): the goal point is the path point one
look-ahead distance L_d ahead of the point closest to the vehicle; the commanded curvature
kappa = 2 sin(alpha) / L_d with alpha the bearing of the goal point in the vehicle frame;
omega = V kappa, limited to ``max_omega_rad_per_s``. The path is a :class:`Path2D`. The tracking
study (``studies.tracking.track_path``), the Gym environment's reference policy and the field
engine's reduced-model drive use it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Path2D:
    """A planar path as a dense polyline with arc length.

    Attributes
    ----------
    name : str
    xy_m : ndarray (n, 2)
        Points, world frame. [m]
    s_m : ndarray (n,)
        Arc length at the points, from 0. [m]
    closed : bool
        The path ends where it starts (a lap).
    """

    name: str
    xy_m: np.ndarray
    s_m: np.ndarray
    closed: bool = False

    @classmethod
    def from_points(cls, name: str, xy_m: np.ndarray, closed: bool = False) -> "Path2D":
        seg = np.linalg.norm(np.diff(xy_m, axis=0), axis=1)
        return cls(name, np.asarray(xy_m, dtype=float), np.concatenate([[0.0], np.cumsum(seg)]), closed)

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    def start_pose(self) -> tuple[float, float, float]:
        """x [m], y [m] and heading [rad] at the start of the path."""
        d = self.xy_m[1] - self.xy_m[0]
        return float(self.xy_m[0, 0]), float(self.xy_m[0, 1]), math.atan2(d[1], d[0])

    def point_at(self, s_m: float) -> np.ndarray:
        """Point at arc length ``s_m`` (clamped to the path). [m]"""
        s = min(max(s_m, 0.0), self.length_m)
        return np.array([np.interp(s, self.s_m, self.xy_m[:, 0]), np.interp(s, self.s_m, self.xy_m[:, 1])])

    def closest(self, xy_m: np.ndarray, s_hint_m: float, window_m: float = 1.0) -> tuple[float, float, np.ndarray]:
        """(arc length, distance, point) of the path point closest to ``xy_m``, searched within
        ``window_m`` of ``s_hint_m`` (so a figure-eight's crossing is not mistaken for progress)."""
        lo = np.searchsorted(self.s_m, s_hint_m - window_m)
        hi = np.searchsorted(self.s_m, s_hint_m + window_m, side="right")
        lo, hi = max(lo - 1, 0), min(max(hi, lo + 2), len(self.s_m))
        a, b = self.xy_m[lo:hi - 1], self.xy_m[lo + 1:hi]
        d = b - a
        length2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
        f = np.clip(np.einsum("ij,ij->i", xy_m - a, d) / length2, 0.0, 1.0)
        proj = a + f[:, None] * d
        dist = np.linalg.norm(proj - xy_m, axis=1)
        k = int(np.argmin(dist))
        return float(self.s_m[lo + k] + f[k] * math.sqrt(length2[k])), float(dist[k]), proj[k]


@dataclass(frozen=True)
class PurePursuit:
    """Pure-pursuit controller (module docstring).

    Attributes
    ----------
    speed_m_per_s : float
        Commanded forward speed V. [m/s]
    lookahead_m : float
        Look-ahead distance L_d. [m]
    max_omega_rad_per_s : float
        Limit of the commanded yaw rate. [rad/s]
    """

    speed_m_per_s: float = 0.5
    lookahead_m: float = 0.6
    max_omega_rad_per_s: float = 1.5

    def command(self, path: Path2D, xy_m: np.ndarray, yaw_rad: float, s_closest_m: float) -> tuple[float, float]:
        """(V [m/s], omega [rad/s]) towards the goal point L_d ahead of ``s_closest_m``."""
        goal = path.point_at(s_closest_m + self.lookahead_m)
        d = goal - xy_m
        alpha = math.atan2(d[1], d[0]) - yaw_rad
        distance = max(math.hypot(d[0], d[1]), 1e-6)
        kappa = 2.0 * math.sin(alpha) / max(distance, 0.5 * self.lookahead_m)
        omega = max(-self.max_omega_rad_per_s, min(self.max_omega_rad_per_s, self.speed_m_per_s * kappa))
        return self.speed_m_per_s, omega

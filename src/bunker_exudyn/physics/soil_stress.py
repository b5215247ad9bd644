"""Vertical stress in the soil under surface point loads: the Boussinesq / Froehlich / Soehne
solution with concentration factor xi, superposed over loads.

References: Boussinesq (1885); Froehlich, *Druckverteilung im Baugrunde* (1934); Soehne,
Grundlagen der Landtechnik 5 (1953) 49-63; Keller et al., SoilFlex, Soil Till. Res. 93 (2007)
391-411.
"""
from __future__ import annotations

import math

import numpy as np


DEFAULT_XI = 5.0


def vertical_stress_kernel_Pa(r2_m2: np.ndarray, depth_m: float, load_N: np.ndarray, xi: float) -> np.ndarray:
    """sigma_z = xi P / (2 pi z^2) (z^2 / R^2)^(xi/2 + 1), the form used for speed."""
    z2 = depth_m * depth_m
    return xi / (2.0 * math.pi * z2) * load_N * (z2 / (r2_m2 + z2)) ** (0.5 * xi + 1.0)


def point_load_vertical_stress_Pa(radial_m, depth_m: float, load_N, xi: float = DEFAULT_XI) -> np.ndarray:
    """Vertical stress under a vertical point load on the surface (Froehlich / Soehne).

    Parameters
    ----------
    radial_m : array_like
        Horizontal distance from the load. [m]
    depth_m : float
        Depth below the loaded surface, > 0. [m]
    load_N : array_like
        Vertical point load P (broadcast with ``radial_m``). [N]
    xi : float
        Concentration factor, > 0: 3 = Boussinesq's elastic half-space; Soehne: about 4 for
        hard/dry, 5 for normal, 6 for wet/soft soil. [-]

    Returns
    -------
    ndarray
        sigma_z = xi P / (2 pi R^2) cos^xi(theta), R^2 = r^2 + z^2, cos(theta) = z / R. [Pa]
        Its integral over any horizontal plane is P for every xi (equilibrium).

    References
    ----------
    Boussinesq (1885) for xi = 3; Froehlich (1934); Soehne (1953); docs/terramechanics.md §8.
    """
    r = np.asarray(radial_m, dtype=float)
    return vertical_stress_kernel_Pa(r * r, float(depth_m), np.asarray(load_N, dtype=float), float(xi))


def vertical_stress_Pa(x_m, y_m, depth_m: float, load_x_m, load_y_m, load_N, xi: float = DEFAULT_XI,
                       max_pairs: int = 2_000_000) -> np.ndarray:
    """Vertical stress at points (x, y, depth) under a set of vertical surface point loads.

    Parameters
    ----------
    x_m, y_m : array_like
        Horizontal positions of the evaluation points (same shape). [m]
    depth_m : float
        Depth below the loaded surface, > 0. [m]
    load_x_m, load_y_m, load_N : array_like
        Positions [m] and magnitudes [N] of the point loads (same length).
    xi : float
        Concentration factor. [-]
    max_pairs : int
        Evaluation points x loads handled per vectorised chunk (memory bound).

    Returns
    -------
    ndarray
        sigma_z at each evaluation point, shape of ``x_m``: the superposition of
        :func:`point_load_vertical_stress_Pa` over the loads. [Pa]
    """
    x = np.asarray(x_m, dtype=float)
    shape = x.shape
    x = x.ravel()
    y = np.asarray(y_m, dtype=float).ravel()
    lx, ly, p = (np.asarray(a, dtype=float).ravel() for a in (load_x_m, load_y_m, load_N))
    out = np.zeros(x.size)
    if lx.size == 0:
        return out.reshape(shape)
    step = max(1, max_pairs // lx.size)
    for s in range(0, x.size, step):
        dx = x[s:s + step, None] - lx[None, :]
        dy = y[s:s + step, None] - ly[None, :]
        out[s:s + step] = vertical_stress_kernel_Pa(dx * dx + dy * dy, float(depth_m), p[None, :], float(xi)).sum(axis=1)
    return out.reshape(shape)

"""Compiled twin of the element-terrain law for flat, uniform terrains (numba; issue 5).

Exudyn's object-wise finite-difference Jacobian calls each element's terrain user function about
15 times per active element and Jacobian, 1.3-1.5 million times per simulated second; in Python
(:func:`bunker_exudyn.terramechanics.contact.element_ground_wrench`) that took 13 s (linoleum)
to 23 s (sandy loam) of the 61-65 s per simulated second (measured, N = 80). This module holds
the same law, per point in the same order with the same floating-point operations, compiled by
numba: 2.8 us per call instead of 32 us on the sandy loam (measured on random contact states).

The Python law stays the reference. ``tests/unit/test_ground_contact_compiled.py`` holds both
equal to 1e-12 (relative to max(1, |wrench|)) on random contact states of every element kind
(with and without grouser sections, all edge kinds) on the rigid floor and on the sandy loam.
The compiled path is used only where it is exact: a :class:`FlatTerrain` with one soil, finite
Bekker and rubber stiffness; everything else (inclined planes, steps, grids, several soils, a
missing numba) falls back to the Python law. ``SolverSettings(compiled_contact=False)`` forces
the Python law (the bench compares both).
"""
from __future__ import annotations

import math
import types
from typing import Callable

import numpy as np

from bunker_exudyn.params import GroundContact
from bunker_exudyn.terramechanics import laws
from bunker_exudyn.terramechanics.contact import ContactPoint, PointState, soil_constants_lookup

try:  # numba is a declared dependency; without it (or on a platform it does not support) the
    from numba import njit  # Python law runs, only slower
except ImportError:  # pragma: no cover - exercised only where numba is missing
    njit = None

#: Per-point real columns of the compiled law's point table.
_X, _Y, _Z, _AREA, _K_RUBBER, _HEIGHT_CAP, _EDGE_LENGTH, _STRIP_WIDTH = range(8)
#: Per-point integer columns.
_IS_GROUSER, _PART, _EDGE, _FACE_FRONT, _FACE_BACK = range(5)
#: Most transversal parts an element can have (GroundContact.transversal_parts <= 16).
_MAX_PARTS = 16


def available() -> bool:
    """True where numba is importable (the compiled law can be used)."""
    return njit is not None


def point_tables(points: list[ContactPoint]) -> tuple[np.ndarray, np.ndarray]:
    """The contact points as a float table (n, 8) and an integer table (n, 5) (columns above)."""
    reals = np.array([[*pt.position_m, pt.area_m2, pt.rubber_stiffness_Pa_per_m, pt.height_cap_m, pt.edge_length_m,
                       pt.strip_width_m] for pt in points], dtype=float).reshape(-1, 8)
    ints = np.array([[int(pt.is_grouser), pt.part, pt.edge, int(pt.face_front), int(pt.face_back)] for pt in points],
                    dtype=np.int64).reshape(-1, 5)
    return reals, ints


def _series_damping(k_vt: float, k_vr: float, cos_t: float, dz: float, k: float, n: float, k_rubber: float) -> float:
    """:func:`laws.series_damping` (effective damping of the soil-rubber series) [Pa s/m]."""
    c_rubber = cos_t / k_rubber
    if dz > 0.0:
        c_soil = dz ** (1.0 - n) / (k * n)
    elif n < 1.0:
        c_soil = 0.0
    elif n == 1.0:
        c_soil = 1.0 / k
    else:
        c_soil = math.inf
    if c_soil == math.inf:
        w_soil = 1.0
    else:
        total = c_soil + c_rubber
        w_soil = 0.5 if total <= 0.0 else c_soil / total
    w_rubber = 1.0 - w_soil
    return k_vt * w_soil * w_soil + k_vr / cos_t * w_rubber * w_rubber


def _switch(value: float) -> float:
    """:func:`laws.tanh_switch`."""
    return 0.5 * (math.tanh(_SWITCH_GAIN * value) + 1.0)


def _flat_uniform_wrench(cx, cy, cz, rot_a, rot_b, rot_c, vx0, vy0, vz0, wx, wy, wz, ground_z, reals, ints, anchors,
                         in_contact, k, n, k_vt, mu_s, cohesion, tan_phi, K, gamma_s, n_phi, k_vr, v_reg):
    """:func:`contact.element_ground_wrench` on the plane z = ``ground_z`` with one soil.

    Arguments: element centre [m], Tait-Bryan x-y-z angles [rad] (Exudyn's ``rotation``),
    centre velocity [m/s] and angular velocity [rad/s] (world), the point tables of
    :func:`point_tables`, the anchors and contact flags of the :class:`PointState`, the
    :class:`SoilConstants` fields, the rubber damping [Pa s/m] and the slip-speed
    regularisation [m/s]. Returns (F_x, F_y, F_z, M_x, M_y, M_z) on the element (world, about
    its centre) [N, N m].
    """
    ca, sa = math.cos(rot_a), math.sin(rot_a)
    cb, sb = math.cos(rot_b), math.sin(rot_b)
    cc, sc = math.cos(rot_c), math.sin(rot_c)
    ex0, ex1, ex2 = cb * cc, ca * sc + sa * sb * cc, sa * sc - ca * sb * cc
    ey0, ey1, ey2 = -cb * sc, ca * cc - sa * sb * sc, sa * cc + ca * sb * sc
    ez0, ez1, ez2 = sb, -sa * cb, ca * cb
    cos_t = ez2 if ez2 > _COS_THETA_MIN else _COS_THETA_MIN
    fx = fy = fz = mx = my = mz = 0.0
    flat_pressure = np.zeros(_MAX_PARTS)
    for i in range(reals.shape[0]):
        lx, ly, lz = reals[i, _X], reals[i, _Y], reals[i, _Z]
        r0 = ex0 * lx + ey0 * ly + ez0 * lz
        r1 = ex1 * lx + ey1 * ly + ez1 * lz
        r2 = ex2 * lx + ey2 * ly + ez2 * lz
        px, py, pz = cx + r0, cy + r1, cz + r2
        s = ground_z - pz
        if s <= 0.0:
            continue
        vpx = vx0 + (wy * r2 - wz * r1)
        vpy = vy0 + (wz * r0 - wx * r2)
        vpz = vz0 + (wx * r1 - wy * r0)
        s_rate = -vpz  # flat ground: no gradient term
        k_rubber = reals[i, _K_RUBBER]
        dz, dl, p = _series_split(s, k, n, k_rubber, k * cos_t / k_rubber)
        if s_rate != 0.0:
            p += _series_damping(k_vt, k_vr, cos_t, dz, k, n, k_rubber) * s_rate
            if p < 0.0:
                p = 0.0
        is_grouser, part = ints[i, _IS_GROUSER], ints[i, _PART]
        if is_grouser == 0:
            flat_pressure[part] = p
        vx = vpx * ex0 + vpy * ex1 + vpz * ex2
        vy = vpx * ey0 + vpy * ey1 + vpz * ey2
        if in_contact[i]:
            jw0, jw1, jw2 = px - anchors[i, 0], py - anchors[i, 1], pz - anchors[i, 2]
            jx = jw0 * ex0 + jw1 * ex1 + jw2 * ex2
            jy = jw0 * ey0 + jw1 * ey1 + jw2 * ey2
            j = math.hypot(jx, jy)
        else:
            jx = j = 0.0
        if p <= 0.0:
            tau_max = 0.0
        else:
            friction, soil = mu_s * p, cohesion + p * tan_phi
            tau_max = friction if friction < soil else soil
        tau = -tau_max * math.expm1(-abs(j) / K)
        speed = math.sqrt(vx * vx + vy * vy)
        denominator = speed if speed > v_reg else v_reg
        cd, sd = vx / denominator, vy / denominator
        area = reals[i, _AREA]
        f_n, f_x, f_y = p * area, -tau * cd * area, -tau * sd * area
        fpx = f_n * ez0 + f_x * ex0 + f_y * ey0
        fpy = f_n * ez1 + f_x * ex1 + f_y * ey1
        fpz = f_n * ez2 + f_x * ex2 + f_y * ey2
        h_face = dz / cos_t
        if h_face > _RIGID_SINKAGE_THRESHOLD_M:
            extra_x = extra_y = 0.0
            cap = reals[i, _HEIGHT_CAP]
            h = h_face if h_face < cap else cap
            edge = ints[i, _EDGE]
            if edge != 0:
                fb = 0.0 if h <= 0.0 else (0.5 * gamma_s * h * h * n_phi + 2.0 * cohesion * h * math.sqrt(n_phi))
                fb *= reals[i, _EDGE_LENGTH]
                ramp = 1.0
                if is_grouser == 0:
                    ratio = abs(vy) / _SLIP_SPEED_MIN
                    ramp = ratio if ratio < 1.0 else 1.0
                if edge == 1 or edge == 2:
                    extra_y -= fb * _switch(vy) * ramp
                if edge == -1 or edge == 2:
                    extra_y += fb * _switch(-vy) * ramp
            front, back = ints[i, _FACE_FRONT], ints[i, _FACE_BACK]
            if is_grouser == 1 and (front or back):
                if h <= 0.0:
                    ft = 0.0
                else:
                    per_width = (0.5 * gamma_s * h * h * n_phi + abs(flat_pressure[part]) * h * n_phi
                                 + 2.0 * cohesion * h * math.sqrt(n_phi))
                    ft = -per_width * reals[i, _STRIP_WIDTH] * math.expm1(-abs(jx) / K)
                if front:
                    extra_x -= ft * _switch(vx)
                if back:
                    extra_x += ft * _switch(-vx)
            fpx += extra_x * ex0 + extra_y * ey0
            fpy += extra_x * ex1 + extra_y * ey1
            fpz += extra_x * ex2 + extra_y * ey2
        fx += fpx
        fy += fpy
        fz += fpz
        l0, l1, l2 = r0 + 0.5 * h_face * ez0, r1 + 0.5 * h_face * ez1, r2 + 0.5 * h_face * ez2
        mx += l1 * fpz - l2 * fpy
        my += l2 * fpx - l0 * fpz
        mz += l0 * fpy - l1 * fpx
    return fx, fy, fz, mx, my, mz


# the functions and constants the compiled functions read (numba freezes module globals at
# compile time)
_solve_convex = laws._solve_convex  # x + b x^q = c (safeguarded Newton); compiled below
_series_split = laws._series_split_soft  # soil and rubber in series, s > 0; compiled below
_COS_THETA_MIN = laws.COS_THETA_MIN
_SLIP_SPEED_MIN = laws.SLIP_SPEED_MIN_M_PER_S
_SWITCH_GAIN = laws.SWITCH_GAIN_S_PER_M
_RIGID_SINKAGE_THRESHOLD_M = laws.RIGID_SINKAGE_THRESHOLD_M

def _with_globals(fn: Callable, **names) -> Callable:
    """``fn`` (same code, no copy) seeing ``names`` in place of its module globals of those names:
    numba resolves a function's globals when it compiles it, so a reference function of
    :mod:`laws` compiles against the compiled helpers given here."""
    return types.FunctionType(fn.__code__, {**fn.__globals__, **names}, fn.__name__, fn.__defaults__, fn.__closure__)


if njit is not None:
    # the series split and its solve are the reference functions themselves, compiled (they use
    # only math on floats); the split is compiled against the compiled solve
    _solve_convex = njit(cache=True)(laws._solve_convex)
    _series_split = njit(cache=True)(_with_globals(laws._series_split_soft, _solve_convex=_solve_convex))
    _series_damping = njit(cache=True)(_series_damping)
    _switch = njit(cache=True)(_switch)
    _flat_uniform_wrench = njit(cache=True)(_flat_uniform_wrench)


def applies(terrain, points: list[ContactPoint], bekker_width_m: float) -> bool:
    """True where the compiled law equals the Python one: numba present, a flat terrain with one
    soil of positive, finite Bekker modulus, finite rubber stiffness at every point, at most
    16 transversal parts."""
    from bunker_exudyn.terramechanics.terrain import FlatTerrain
    if njit is None or type(terrain) is not FlatTerrain or not getattr(terrain, "is_uniform", False):
        return False
    constants = soil_constants_lookup(terrain, bekker_width_m)(0.0, 0.0)
    return (0.0 < constants.k_soil < math.inf and constants.K_m > 0.0
            and all(0.0 < pt.rubber_stiffness_Pa_per_m < math.inf and 0 <= pt.part < _MAX_PARTS for pt in points))


def flat_uniform_wrench_function(points: list[ContactPoint], terrain, gc: GroundContact, state: PointState,
                                 bekker_width_m: float) -> Callable:
    """``(centre, angles, velocity, angular_velocity) -> wrench`` of the compiled law (same
    arguments and result as :func:`contact.element_ground_wrench` with the rotation given as
    Exudyn's Tait-Bryan angles); for tests and the user function. Requires :func:`applies`."""
    reals, ints = point_tables(points)
    c = soil_constants_lookup(terrain, bekker_width_m)(0.0, 0.0)
    soil = (c.k_soil, c.n, c.k_vt, c.mu_s, c.cohesion_Pa, c.tan_phi, c.K_m, c.gamma_s, c.n_phi)
    tail = soil + (gc.rubber_damping_Pa_s_per_m, gc.slip_velocity_regularisation_m_per_s)
    ground_z = float(terrain.height_m)
    anchors, in_contact = state.anchor_m, state.in_contact  # mutated in place by the contact manager

    def wrench(d, r, v, w):
        return _flat_uniform_wrench(d[0], d[1], d[2], r[0], r[1], r[2], v[0], v[1], v[2], w[0], w[1], w[2], ground_z,
                                    reals, ints, anchors, in_contact, *tail)
    return wrench


def make_compiled_ground_user_function(points: list[ContactPoint], terrain, gc: GroundContact, state: PointState,
                                       bekker_width_m: float) -> Callable | None:
    """Exudyn ``springForceTorqueUserFunction`` like :func:`contact.make_ground_user_function`,
    running the compiled law; None where :func:`applies` is False (use the Python one)."""
    if not applies(terrain, points, bekker_width_m):
        return None
    wrench = flat_uniform_wrench_function(points, terrain, gc, state, bekker_width_m)

    def user_function(mbs, t, item_index, displacement, rotation, velocity, angular_velocity,
                      stiffness, damping, rot_j0, rot_j1, offset):
        f = wrench(displacement, rotation, velocity, angular_velocity)
        return [-f[0], -f[1], -f[2], -f[3], -f[4], -f[5]]

    return user_function

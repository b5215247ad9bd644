"""Small rotation helpers shared by the contact user functions (plain math, hot path)."""
from __future__ import annotations

import math


def rotation_xyz(angles) -> tuple[tuple[float, float, float], ...]:
    """Rotation matrix R = Rx(a) Ry(b) Rz(c) from Tait-Bryan angles (a, b, c), as row tuples.

    This is the convention of the ``rotation`` argument of Exudyn's RigidBodySpringDamper user
    function (relative rotation of marker 1 with respect to marker 0; checked in
    tests/unit/test_kinematics.py against exudyn.rigidBodyUtilities.RotXYZ2RotationMatrix).
    """
    ca, sa = math.cos(angles[0]), math.sin(angles[0])
    cb, sb = math.cos(angles[1]), math.sin(angles[1])
    cc, sc = math.cos(angles[2]), math.sin(angles[2])
    return ((cb * cc, -cb * sc, sb),
            (ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb),
            (sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb))


def rotation_xyz_column_y(angles) -> tuple[float, float, float]:
    """Second column of :func:`rotation_xyz` (the rotated local y axis) without the full matrix."""
    ca, sa = math.cos(angles[0]), math.sin(angles[0])
    cb, sb = math.cos(angles[1]), math.sin(angles[1])
    cc, sc = math.cos(angles[2]), math.sin(angles[2])
    return (-cb * sc, ca * cc - sa * sb * sc, sa * cc + ca * sb * sc)


def rotation_xyz_column_z(angles) -> tuple[float, float, float]:
    """Third column of :func:`rotation_xyz` (the rotated local z axis) without the full matrix."""
    ca, sa = math.cos(angles[0]), math.sin(angles[0])
    cb, sb = math.cos(angles[1]), math.sin(angles[1])
    return (sb, -sa * cb, ca * cb)


# --------------------------------------------------------------------------------------------
# Rigid-body kinematics of Exudyn's Euler-parameter nodes, compiled (used inside the implicit
# solve by bunker_exudyn.model.compiled_forces; each formula is Exudyn's, checked against its node
# outputs and connector residuals in tests/model/test_compiled_forces.py)
# --------------------------------------------------------------------------------------------
from bunker_exudyn.jit import compiled
import numpy as np  # noqa: E402


@compiled
def ep_rotation(e: np.ndarray, out: np.ndarray) -> None:
    """Rotation matrix (body -> world) of Euler parameters e = (e0, e1, e2, e3) into ``out`` (3, 3).

    Exudyn's form R = I + 2 e0 [e~] + 2 [e~]^2 with e~ the skew matrix of (e1, e2, e3); it is a
    rotation only for |e| = 1, which the solver keeps to its tolerance (the same matrix Exudyn
    uses, not a renormalised one). [-]
    """
    e0, e1, e2, e3 = e[0], e[1], e[2], e[3]
    out[0, 0] = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    out[0, 1] = 2.0 * (e1 * e2 - e0 * e3)
    out[0, 2] = 2.0 * (e1 * e3 + e0 * e2)
    out[1, 0] = 2.0 * (e1 * e2 + e0 * e3)
    out[1, 1] = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    out[1, 2] = 2.0 * (e2 * e3 - e0 * e1)
    out[2, 0] = 2.0 * (e1 * e3 - e0 * e2)
    out[2, 1] = 2.0 * (e2 * e3 + e0 * e1)
    out[2, 2] = 1.0 - 2.0 * (e1 * e1 + e2 * e2)


@compiled
def ep_generalized_moment(e: np.ndarray, moment_local: np.ndarray, out: np.ndarray) -> None:
    """Generalized forces on the Euler parameters of a body-frame moment: out (4,) += G_loc^T m.

    The virtual work of a moment m (body frame, about the node) is m . G_loc de. [N m]
    """
    e0, e1, e2, e3 = e[0], e[1], e[2], e[3]
    mx, my, mz = moment_local[0], moment_local[1], moment_local[2]
    out[0] += 2.0 * (-e1 * mx - e2 * my - e3 * mz)
    out[1] += 2.0 * (e0 * mx - e3 * my + e2 * mz)
    out[2] += 2.0 * (e3 * mx + e0 * my - e1 * mz)
    out[3] += 2.0 * (-e2 * mx + e1 * my + e0 * mz)


@compiled
def xyz_angles(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
               r22: float) -> tuple[float, float, float]:
    """Tait-Bryan angles (a, b, c) with r = Rx(a) Ry(b) Rz(c), from the entries of r they need
    (Exudyn's RotationMatrix2RotXYZ, including its choice a = 0 at b = +-pi/2). [rad]"""
    abs_c1 = math.sqrt(r12 * r12 + r22 * r22)
    b = math.atan2(r02, abs_c1)
    if abs_c1 > 1e-14:
        return math.atan2(-r12, r22), b, math.atan2(-r01, r00)
    return 0.0, b, math.atan2(r10, r11)


@compiled(inline=True)
def xyz_angle_torque(a: float, b: float, ta: float, tb: float, tc: float) -> tuple[float, float, float]:
    """The torque t (first frame's axes) conjugate to a generalized force (ta, tb, tc) on the
    Tait-Bryan angles (a, b, c) of r = Rx(a) Ry(b) Rz(c): the relative angular velocity (first
    frame's axes) is w = G (a', b', c') with G = [[1, 0, sin b], [0, cos a, -sin a cos b],
    [0, sin a, cos a cos b]], so t . w = (ta, tb, tc) . (a', b', c') for t = G^-T (ta, tb, tc);
    for an angle potential E(a, b, c), t = G^-T grad E is the torque that derives from it.
    Singular at b = +-pi/2 (the angles' own singularity). [N m]"""
    ca, sa = math.cos(a), math.sin(a)
    w = (tc - math.sin(b) * ta) / math.cos(b)
    return ta, ca * tb - sa * w, sa * tb + ca * w


@compiled
def xyz_rotation(a: float, b: float, c: float) -> np.ndarray:
    """Rotation matrix Rx(a) Ry(b) Rz(c) (3, 3) of Tait-Bryan angles [rad] (the ``rotation`` of
    Exudyn's RigidBodySpringDamper user functions; :func:`rotation_xyz` as an array)."""
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cc, sc = math.cos(c), math.sin(c)
    r = np.empty((3, 3))
    r[0, 0], r[0, 1], r[0, 2] = cb * cc, -cb * sc, sb
    r[1, 0], r[1, 1], r[1, 2] = ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb
    r[2, 0], r[2, 1], r[2, 2] = sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb
    return r


@compiled(inline=True)
def ep_local_angular_velocity(e0: float, e1: float, e2: float, e3: float, t0: float, t1: float, t2: float,
                              t3: float) -> tuple[float, float, float]:
    """Body-frame angular velocity omega_loc = G_loc(e) e_t of Euler parameters e and their rates
    e_t (Exudyn's EP2Glocal: G_loc = 2 [-e1 e0 e3 -e2; -e2 -e3 e0 e1; -e3 e2 -e1 e0]). [rad/s]"""
    return (2.0 * (-e1 * t0 + e0 * t1 + e3 * t2 - e2 * t3),
            2.0 * (-e2 * t0 - e3 * t1 + e0 * t2 + e1 * t3),
            2.0 * (-e3 * t0 + e2 * t1 - e1 * t2 + e0 * t3))


def rotation_from_rpy(rpy_rad: np.ndarray) -> np.ndarray:
    """Vehicle -> world rotation matrix R = Rz(yaw) Ry(pitch) Rx(roll) of (roll, pitch, yaw) (REP 103). [-]"""
    r, p, y = (float(a) for a in rpy_rad)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])

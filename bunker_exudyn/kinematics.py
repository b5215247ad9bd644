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

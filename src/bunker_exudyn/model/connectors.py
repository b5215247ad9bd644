"""The connector force path (``SolverSettings(force_path="connectors")``, the reference the compiled
path is tested against): Exudyn user functions of the roller-belt pair connectors and the
element-terrain connectors, each evaluating the same compiled law as the compiled force object
(:func:`~bunker_exudyn.physics.roller_contact.roller_wrench`,
:func:`~bunker_exudyn.physics.element_contact.element_terrain_wrench`) from what Exudyn hands a
``springForceTorqueUserFunction``.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.element_contact import (
    OUTPUT_COLUMNS, TerrainTables, TrackPoints, element_terrain_wrench)
from bunker_exudyn.physics.kinematics import xyz_rotation
from bunker_exudyn.physics.roller_contact import RollerContactLaw, law_vector, roller_wrench


@compiled
def connector_roller_wrench(ox, oy, oz, ux, uy, uz, ra, rb, vx, vy, vz, wx, wy, wz, law):
    """:func:`roller_wrench` from what Exudyn hands a pair connector's user function, in
    pair-marker components (x', y', z') = (x, z, -y) of the element frame: the offset of marker
    0 from N [m], the displacement of marker 1 [m], the first two relative Tait-Bryan angles
    [rad], the relative velocity [m/s] and angular velocity [rad/s]; returns minus the wheel
    wrench in pair-marker components (the force Exudyn applies to marker 0)."""
    # element frame (x, y, z) = pair frame (x', -z', y')
    # wheel spin axis -z'' of marker 1 (third column of Rx Ry Rz, negated), element frame
    ca, sa = math.cos(ra), math.sin(ra)
    cb, sb = math.cos(rb), math.sin(rb)
    f_t, f_l, f_n, m_x, m_y, m_z = roller_wrench(ox + ux, -(oz + uz), oy + uy, vx, -vz, vy, wx, -wz, wy,
                                                 -sb, ca * cb, sa * cb, law)
    return -f_t, -f_n, f_l, -m_x, -m_z, m_y


def make_roller_user_function(law: RollerContactLaw) -> Callable:
    """Exudyn ``springForceTorqueUserFunction`` for a pair (marker 0 on the element, 1 on the
    wheel) on the slow reference path.

    Both markers carry :data:`~bunker_exudyn.physics.roller_contact.PAIR_MARKER_ROTATION`, so every vector the connector hands over is
    in pair-marker components (x', y', z') = (x, z, -y) of the element frame. The connector's
    ``offset[0:3]`` holds the position of marker 0 relative to the element's inner-face centre N
    (pair-marker components), updated each step by the contact manager; the wheel centre
    relative to N is ``offset[0:3] + displacement``. Exudyn applies the returned (f, m) to marker
    0 and (-f, -m) to marker 1, so we return minus the wheel wrench.
    """
    vector = law_vector(law)

    def user_function(mbs, t, item_index, displacement, rotation, velocity, angular_velocity,
                      stiffness, damping, rot_j0, rot_j1, offset):
        return list(connector_roller_wrench(offset[0], offset[1], offset[2], displacement[0], displacement[1],
                                             displacement[2], rotation[0], rotation[1], velocity[0], velocity[1],
                                             velocity[2], angular_velocity[0], angular_velocity[1],
                                             angular_velocity[2], vector))

    return user_function


@compiled
def connector_terrain_wrench(cx, cy, cz, a, b, c, vx, vy, vz, wx, wy, wz, reals, ints, anchors, in_contact,
                              point_memory, plastic_slip, surface, planes, soils, law):
    """:func:`element_terrain_wrench` from the scalars Exudyn hands a connector user function:
    centre [m], Tait-Bryan x-y-z angles of the element [rad], velocity [m/s], angular velocity
    [rad/s] (world)."""
    rot = xyz_rotation(a, b, c)
    return element_terrain_wrench(np.array((cx, cy, cz)), rot, np.array((vx, vy, vz)), np.array((wx, wy, wz)),
                                  reals, ints, anchors, in_contact, point_memory, plastic_slip, surface, planes, soils,
                                  law, np.zeros((0, OUTPUT_COLUMNS)))


def make_ground_user_function(points: "TrackPoints", element: int, tables: TerrainTables,
                              law: np.ndarray) -> Callable:
    """Exudyn ``springForceTorqueUserFunction`` of element ``element``'s terrain connector
    (marker 0 = ground, world frame; marker 1 = element centre), on the slow reference path;
    ``law`` the belt's ground-law vector (:func:`~bunker_exudyn.physics.element_contact.belt_ground_law`).

    Exudyn applies (-f, -m) of the returned vector to marker 1, so we return minus the wrench on
    the element. ``displacement`` is the element centre in world coordinates and ``rotation``
    the element's Tait-Bryan angles because marker 0 is the world origin with identity
    orientation. The arrays are views into ``points``, which the contact manager updates in
    place between steps.
    """
    reals, ints, anchors, in_contact, point_memory, plastic_slip, planes = points.element_views(element)
    surface, soils = tables.surface, tables.soils

    def user_function(mbs, t, item_index, displacement, rotation, velocity, angular_velocity,
                      stiffness, damping, rot_j0, rot_j1, offset):
        w = connector_terrain_wrench(displacement[0], displacement[1], displacement[2], rotation[0], rotation[1],
                                      rotation[2], velocity[0], velocity[1], velocity[2], angular_velocity[0],
                                      angular_velocity[1], angular_velocity[2], reals, ints, anchors, in_contact,
                                      point_memory, plastic_slip, surface, planes, soils, law)
        return [-w[0], -w[1], -w[2], -w[3], -w[4], -w[5]]

    return user_function

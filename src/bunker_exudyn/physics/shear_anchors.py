"""The shear anchors of the belt's ground contact points between steps: set where a point
touches down, cleared where it leaves the ground, and (the elastic-plastic shear) moved by the
return map where the shear flowed. The contact manager (model/contact_manager.py) calls them
once per step; the law that reads the anchors is :func:`~bunker_exudyn.physics.element_contact.element_terrain_wrench`.
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.params.surface import surface_point
from bunker_exudyn.physics import laws
from bunker_exudyn.physics.contact_points import PointState
from bunker_exudyn.physics.element_contact import SOIL_K_SHEAR


def update_anchors(state: PointState, world_points_m: np.ndarray, sinkage_m: np.ndarray,
                   reset_height_m: float = 0.0) -> tuple[int, int]:
    """Set the shear anchor of points that touched down, clear those that lost contact.

    Called once per time step: a point in contact (sinkage > 0) that was not keeps its current
    world position as anchor (j = 0 there, and no plastic slip yet); a point out of contact is
    cleared, which resets its shear displacement to zero (the paper's fast reset with kappa_j).
    With ``reset_height_m`` > 0 a point keeps its anchor (and plastic slip) while it is less than
    that above the ground, so that j accumulates along the whole contact under a track through the
    belt's lift between road wheels (``GroundContact.shear_reset_height_m``; the law exerts no force
    while the point is above the ground). With the elastic-plastic shear the contact manager calls
    :func:`plastic_shear_return` first.

    Returns
    -------
    tuple of int
        (touchdowns: anchors set, resets: anchors cleared) in this call. [-]
    """
    touching = sinkage_m > 0.0
    new = touching & ~state.in_contact
    state.anchor_m[new] = world_points_m[new]
    if state.plastic_slip_m is not None:
        state.plastic_slip_m[new] = 0.0
    held = touching | (state.in_contact & (sinkage_m > -reset_height_m)) if reset_height_m > 0.0 else touching
    resets = int(np.count_nonzero(state.in_contact & ~held))
    state.in_contact[:] = held
    return int(np.count_nonzero(new)), resets


@compiled
def plastic_shear_return(surface, planes, soils, world_points_m, rotation, element, held, anchors, plastic_slip,
                         unloading_ratio) -> None:
    """Return map of the elastic-plastic shear (``GroundContact.shear_direction = "displacement"``)
    at the end of a step, in place: for every point ``held`` in contact, the elastic displacement j
    (from its anchor, on its element's x and y axes, as the law takes it) and its plastic slip kappa
    go through :func:`laws.plastic_return`; the anchor moves along j so that the elastic part is left
    (its normal offset is kept), and kappa grows by the part that flowed. The force does not jump.

    Parameters
    ----------
    world_points_m : ndarray (n, 3)
        The points' world positions now. [m]
    rotation : ndarray (n_elements, 3, 3)
        Element rotations (element -> world); ``element`` (n,) each point's element. [-]
    held : ndarray (n,) of bool
        Points in contact at the step's start and still touching.
    anchors, plastic_slip : ndarray
        :class:`PointState` ``anchor_m`` (n, 3) [m] and ``plastic_slip_m`` (n,) [m], updated.
    unloading_ratio : float
        R of :func:`laws.hardening_shear_mobilisation`. [-]
    """
    for k in range(world_points_m.shape[0]):
        if not held[k]:
            continue
        r = rotation[element[k]]
        d0, d1, d2 = (world_points_m[k, 0] - anchors[k, 0], world_points_m[k, 1] - anchors[k, 1],
                      world_points_m[k, 2] - anchors[k, 2])
        jx = d0 * r[0, 0] + d1 * r[1, 0] + d2 * r[2, 0]
        jy = d0 * r[0, 1] + d1 * r[1, 1] + d2 * r[2, 1]
        e = math.hypot(jx, jy)
        if e <= 0.0:
            continue
        soil = surface_point(surface, planes, k, world_points_m[k, 0], world_points_m[k, 1])[3]
        elastic, kappa = laws.plastic_return(e, plastic_slip[k], soils[soil][SOIL_K_SHEAR], unloading_ratio)
        if elastic < e:
            flow = 1.0 - elastic / e
            for c in range(3):
                anchors[k, c] += flow * (jx * r[c, 0] + jy * r[c, 1])
            plastic_slip[k] = kappa

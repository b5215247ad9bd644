"""Grouser traction rig: a straight run of the vehicle's own belt elements, grousers and all,
pressed into a soil under a load and driven at a steady slip (paper Sec. 2.4; issue 31).

Every force comes from the element-terrain law the vehicle uses
(:func:`~bunker_exudyn.physics.element_contact.element_ground_wrench` with the belt's
ground-law vector), on the vehicle's own contact points (the grouser layout of
:func:`~bunker_exudyn.physics.belt.grouser_layout` at ``elements`` per track). The elements lie
flat, one after another along x, the front first; the run sinks until its vertical force equals
the load. At slip i the belt material slides backwards, and a point x behind the front edge has
the shear displacement j = -i x (docs/terramechanics.md §3), set as its anchor. The thrust is the
run's forward force. Beside it: the Mohr-Coulomb strength of the shear areas (the tip plane and,
with the tip-plane law, the two side planes of the held soil), which no thrust may exceed, and the
closed form of :func:`~bunker_exudyn.physics.closed_form.grouser_track_thrust` (that strength
mobilised by Janosi's law along the contact). The point sampling of Janosi's curve along the run
puts the rig about 1 % above the closed form at 100 % slip on K = 1-2.5 cm soils (measured).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bunker_exudyn.params.soils import Soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.params.vehicle import VehicleParameters, load_vehicle
from bunker_exudyn.physics import closed_form
from bunker_exudyn.physics.belt import grouser_layout
from bunker_exudyn.physics.element_contact import (
    PointState, belt_ground_law, element_contact_points, element_ground_wrench, soil_constants)
from bunker_exudyn.studies.runs.rig import _check, _soil_and_contact, equilibrium_sinkage

__all__ = ["GrouserThrust", "grouser_thrust"]

_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_NO_ROTATION = (0.0, 0.0, 0.0)
#: Speed of the belt relative to the ground in the rig (saturates the laws' sign switches) [m/s].
_TRACK_SPEED_M_PER_S = 1.0


@dataclass(frozen=True)
class GrouserThrust:
    """Result of :func:`grouser_thrust` (SI units)."""

    soil: str
    grouser_traction: str  # the law: GroundContact.grouser_traction
    elements_per_track: int  # the belt's discretisation: element length and grouser layout
    run_elements: int  # elements in the run
    contact_length_m: float
    width_m: float
    grouser_height_m: float
    slip: float
    normal_load_N: float  # the run's vertical force (= the load)
    tip_depth_m: float  # depth of the grouser tips below the surface
    thrust_N: float  # forward force on the run
    mohr_coulomb_capacity_N: float  # strength of the shear areas: c A + W tan phi (+ the side planes for tip_plane)
    janosi_factor: float  # f(i), the contact-length mean of Janosi's mobilisation 1 - exp(-i x / K)
    closed_form_N: float  # closed_form.grouser_track_thrust (includes f(i))


def grouser_thrust(soil: Soil | str, load_N: float = 883.0, contact_length_m: float = 0.6, slip: float = 1.0,
                   vehicle: VehicleParameters | None = None, elements: int = 76) -> GrouserThrust:
    """Thrust of a straight run of belt elements driven at slip ``slip`` on ``soil``.

    Parameters
    ----------
    soil : Soil or str
        Soil, or a bundled soil name / TOML path.
    load_N : float, optional
        Vertical load on the run, > 0 (default: half the robot's weight) [N].
    contact_length_m : float, optional
        Length of the run, 0.05 .. 5 (rounded to whole elements) [m].
    slip : float, optional
        Slip i in (0, 1] [-].
    vehicle : VehicleParameters or None, optional
        Belt and ground-contact numbers (default: the built-in vehicle, authors' profile).
    elements : int, optional
        Elements per track that set the element length and grouser layout (a multiple of the
        38 grousers keeps every grouser on one element) [-].
    """
    _check("load_N", load_N, 0.0, 1e6)
    _check("contact_length_m", contact_length_m, 0.05, 5.0)
    _check("slip", slip, 0.0, 1.0)
    vehicle = vehicle if vehicle is not None else load_vehicle()
    soil, gc = _soil_and_contact(soil, vehicle.ground_contact)
    belt = vehicle.belt
    le = belt.length_m / elements
    sections = grouser_layout(belt, elements)
    count = max(1, int(round(contact_length_m / le)))
    runs = [element_contact_points(sections[i % elements], belt, le, gc.transversal_parts, gc.rubber_compression)
            for i in range(count)]
    centres_x = [-(i + 0.5) * le for i in range(count)]  # front edge at x = 0
    terrain = FlatTerrain(soil)
    law = belt_ground_law(gc, belt)
    velocity = (-slip * _TRACK_SPEED_M_PER_S, 0.0, 0.0)

    def wrench(tip_depth_m: float) -> np.ndarray:
        total = np.zeros(6)
        for points, x in zip(runs, centres_x):
            centre = np.array((x, 0.0, -tip_depth_m + belt.grouser_height_m + 0.5 * belt.thickness_m))
            world = centre + np.array([pt.position_m for pt in points])
            anchors = world.copy()
            anchors[:, 0] += slip * (0.0 - world[:, 0])  # j_x = -i (distance behind the front edge)
            state = PointState(anchors, np.ones(len(points), dtype=bool))
            total += element_ground_wrench(centre, _IDENTITY, velocity, _NO_ROTATION, points, terrain, gc, state,
                                           None, belt.width_m, law=law)
        return total

    depth = equilibrium_sinkage(lambda d: wrench(d)[2], load_N, 0.3,
                                f"a {count}-element belt run into {soil.name}")
    w = wrench(depth)
    length = count * le
    constants = soil_constants(soil, belt.width_m)
    f_i = closed_form._janosi_mean_factor(slip, length, constants.K_m)
    area = belt.width_m * length
    c, tan_phi = constants.cohesion_Pa, constants.tan_phi
    capacity = area * c + w[2] * tan_phi
    h = belt.grouser_height_m
    if gc.grouser_traction == "tip_plane":  # the side planes under the lateral earth pressure
        capacity += 2.0 * h * length * (c + gc.side_earth_pressure_ratio * w[2] / area * tan_phi)
    closed = closed_form.grouser_track_thrust(w[2], belt.width_m, length, h, slip, c, tan_phi, constants.K_m)
    return GrouserThrust(soil.name, gc.grouser_traction, elements, count, length, belt.width_m, h, float(slip),
                         float(w[2]), float(depth), float(w[0]), float(capacity), float(f_i), float(closed))

"""Soil test rigs on the vehicle's own element-terrain contact (paper Sec. 2.4).

The rigs do not restate any contact formula: every force comes from
:func:`.contact.element_ground_wrench` (the function the vehicle's Exudyn connectors call), on
a flat rigid plate made of :class:`.contact.ContactPoint` objects resting on
:class:`.terrain.FlatTerrain`. The closed forms of :mod:`.closed_form` stay independent oracles
for the tests.

Plate layout. A plate of width b (across) and length l (along x) carries ``points`` contact
points on its centre line, at x_k = l/2 - k l/(points - 1), k = 0 .. points - 1, i.e. on both
edges and evenly in between, with the areas of the trapezoid rule (b l/(points-1), halved at the
two edges). The plate face is the plane z = 0 of the plate frame. One transversal part: the
shear and pressure do not vary across a rigid plate without lateral slip. The rubber is rigid by
default (``rubber_stiffness_Pa_per_m=None`` -> k_r = inf, so the contact's series law reduces to
Bekker); a finite k_r [Pa/m] puts the vehicle's rubber-soil series spring under the plate.

Bekker width. The contact's ``bekker_width_m`` (b of k_c/b) is the smaller side of the plate,
min(b, l) (Bekker's definition), i.e. the plate width for every track-like plate (b <= l).

Steady slip (:func:`traction_at_slip`). The plate is the contact run of a track: the vehicle
moves forward at V = (1 - i) V_t, the belt runs backwards relative to the plate at the track
speed V_t, so the belt material in contact slides over the ground at -i V_t. A belt of
``points + 1`` material points circulates through the ``points`` slots of the contact run and
one lifted return slot (enough to clear the anchor of a point that leaves at the rear, as the
return run of a real track does). It is time-marched with one step = one slot spacing, calling
:func:`~bunker_exudyn.physics.shear_anchors.update_anchors` at every step exactly as the vehicle's contact manager does: a
point that touches down at the front edge keeps its world position there as its anchor. After
one belt revolution every point in contact entered at the front during the march and has the
shear displacement j = (world position - anchor) = -i x after travelling x back along the plate
(paper eq. (5); docs/terramechanics.md §3) - the kinematics of a steadily slipping track, produced by the
contact code's own anchor mechanism. Because the steps are aligned with the slots, a point
touches down exactly on the front edge and carries no anchor lag (the vehicle's contact has a
lag of at most one step, see :mod:`.contact`); the remaining discretisation error is that of
the trapezoid rule over the contact length, O(1/points^2), as long as the spacing s = l/(points-1)
resolves the shear build-up at the front (s i / K < 1). Where it does not (rigid floors,
K = 0.2 mm), the front edge point, still at j = 0, carries half a cell without shear: the
error is then about -s / (2 l), O(1/points).

Compaction resistance. The elastic terrain has no memory of the rut, so under a horizontal plate the
contact's normal forces are vertical and do no work along the travel. The motion resistance is
therefore taken as the work of the normal pressure per unit travel: the soil in front of the
plate is pressed from the surface to the plate's sinkage z0 by its front edge,
R_c = b int_0^z0 p dz (Bekker 1969; Wong 2001 Ch. 2; docs/terramechanics.md §2), with p(z) evaluated by the
same contact law on a probe point at the front edge, integrated over the soil sinkage (the
rubber's elastic deflection is recovered behind the plate).

Soil with memory (:mod:`bunker_exudyn.studies.runs.rig_memory`: ``plate_cycle``, ``track_passes``;
docs/soil_memory.md). The rigs keep
the ground's memory on a node grid of their own and update it after every load step with the
vehicle's own update (:meth:`~bunker_exudyn.physics.soil_memory.SoilMemory.remember`); the track
segment of :func:`~bunker_exudyn.studies.runs.rig_memory.track_passes` has real ramps, so its compaction resistance is the horizontal
force of the contact law on them, not an energy estimate.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from bunker_exudyn.params.soils import Soil, load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.params.vehicle import GroundContact, load_vehicle
from bunker_exudyn.physics.element_contact import (
    ContactPoint, PointOutput, PointState, element_ground_wrench, soil_constants)
from bunker_exudyn.physics.shear_anchors import update_anchors
from bunker_exudyn.schema import InputError

__all__ = [
    "DEFAULT_POINTS",
    "DEFAULT_MAX_SINKAGE_M",
    "DEFAULT_TRACK_SPEED_M_PER_S",
    "MAX_POINTS",
    "MAX_SINKAGE_LIMIT_M",
    "RigError",
    "PlateSinkage",
    "Traction",
    "plate_contact_points",
    "equilibrium_sinkage",
    "plate_sinkage",
    "compaction_resistance_N",
    "steady_slip_state",
    "traction_at_slip",
]

#: Contact points along the plate length (both edges included) by default [-].
DEFAULT_POINTS: int = 201
#: Largest number of points accepted (the cost grows as points^2 in the march) [-].
MAX_POINTS: int = 5000
#: Deepest plate sinkage a rig accepts; a load that sinks the plate deeper is refused
#: (the Bekker fits are for sinkages of the order of the plate width) [m].
DEFAULT_MAX_SINKAGE_M: float = 0.3
#: Track speed relative to the plate; the slip speed is i V_t, and below the contact's
#: regularisation speed (0.01 m/s) the shear is scaled down, as in the vehicle [m/s].
DEFAULT_TRACK_SPEED_M_PER_S: float = 1.0
_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_NO_ROTATION = (0.0, 0.0, 0.0)
#: Largest accepted ``max_sinkage_m`` [m].
MAX_SINKAGE_LIMIT_M: float = 1.0
#: Height of the return slot above the plate face: out of contact at any accepted sinkage [m].
_RETURN_SLOT_LIFT_M: float = 2.0 * MAX_SINKAGE_LIMIT_M
#: Samples of the compaction-work integral (graded towards the surface) [-].
_COMPACTION_SAMPLES: int = 400
#: Decades between the upper and lower end of the sinkage bracket (log-space solve) [-].
_SINKAGE_BRACKET_DECADES: float = 300.0


class RigError(InputError):
    """A rig input is invalid; ``argument`` names the offending parameter (one-line message)."""

    def __init__(self, argument: str, reason: str) -> None:
        super().__init__(f"{argument}: {reason}")
        self.argument = argument
        self.reason = reason


@dataclass(frozen=True)
class PlateSinkage:
    """Static equilibrium of a loaded rigid plate (inputs echoed, SI units in the names)."""

    soil: str
    load_N: float
    width_m: float
    length_m: float
    points: int
    bekker_width_m: float
    rubber_stiffness_Pa_per_m: float | None  # None: rigid plate
    sinkage_m: float  # soil sinkage below the undisturbed surface
    total_sinkage_m: float  # plate face below the surface (soil + rubber)
    rubber_deflection_m: float
    pressure_Pa: float  # mean normal pressure, vertical force / contact area
    contact_area_m2: float
    vertical_force_N: float  # from the contact at the equilibrium height (= load_N)

    def as_dict(self) -> dict:
        """JSON-ready dictionary, first key ``rig`` naming the rig."""
        name = "traction" if isinstance(self, Traction) else "plate_sinkage"
        return {"rig": name, **dataclasses.asdict(self)}


@dataclass(frozen=True)
class Traction(PlateSinkage):
    """Steady-state traction of a rigid track plate at constant slip (adds to :class:`PlateSinkage`)."""

    slip: float
    track_speed_m_per_s: float
    slip_velocity_m_per_s: float  # belt material over the ground, -i V_t (backwards)
    shear_cap: str  # active branch of tau_max = min(mu_s p, c + p tan phi)
    tractive_effort_N: float
    motion_resistance_N: float
    drawbar_pull_N: float


def _check(argument: str, value: float, lo: float, hi: float, closed_low: bool = False) -> None:
    """Raise :class:`RigError` unless ``value`` is finite and in (lo, hi] (or [lo, hi])."""
    low_ok = value >= lo if closed_low else value > lo
    if not (math.isfinite(value) and low_ok and value <= hi):
        bracket = "[" if closed_low else "("
        raise RigError(argument, f"must be in {bracket}{lo:g}, {hi:g}] (got {value!r})")


#: Plate sizes the rigs take [m]: from a grouser tip (1 mm; a subnormal width made the sinkage
#: solve meet NaN) to 10 m.
MIN_PLATE_SIZE_M, MAX_PLATE_SIZE_M = 1e-3, 10.0


def _check_plate(load_N: float, width_m: float, length_m: float, points: int,
                 max_sinkage_m: float, rubber_stiffness_Pa_per_m: float | None) -> None:
    """Validate the inputs shared by both rigs (see :func:`plate_sinkage`)."""
    _check("load_N", load_N, 0.0, math.inf)
    _check("width_m", width_m, MIN_PLATE_SIZE_M, MAX_PLATE_SIZE_M, closed_low=True)
    _check("length_m", length_m, MIN_PLATE_SIZE_M, MAX_PLATE_SIZE_M, closed_low=True)
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 2 <= points <= MAX_POINTS:
        raise RigError("points", f"must be an integer in [2, {MAX_POINTS}] (got {points!r})")
    _check("max_sinkage_m", max_sinkage_m, 0.0, MAX_SINKAGE_LIMIT_M)
    if rubber_stiffness_Pa_per_m is not None:
        _check("rubber_stiffness_Pa_per_m", rubber_stiffness_Pa_per_m, 0.0, math.inf)


def plate_contact_points(width_m: float, length_m: float, points: int,
                         rubber_stiffness_Pa_per_m: float = math.inf) -> list[ContactPoint]:
    """Contact points of a flat rigid plate face (no grouser), front edge first.

    Parameters
    ----------
    width_m : float
        Plate width b (across the travel). [m]
    length_m : float
        Plate length l (along x, the travel). [m]
    points : int
        Number of points along the length, both edges included, >= 2. [-]
    rubber_stiffness_Pa_per_m : float, optional
        k_r of the series rubber; ``math.inf`` for a rigid plate. [Pa/m]

    Returns
    -------
    list of ContactPoint
        Points at x_k = l/2 - k l/(points-1) on the plate face z = 0, with trapezoid-rule areas
        summing to b l. [m], [m^2]
    """
    spacing = length_m / (points - 1)
    result = []
    for k in range(points):
        weight = 0.5 if k in (0, points - 1) else 1.0
        # one transversal part carrying both edges (edge = 2), as element_contact_points does
        result.append(ContactPoint((0.5 * length_m - k * spacing, 0.0, 0.0), weight * spacing * width_m,
                                   rubber_stiffness_Pa_per_m, False, 0, 2, False, False, math.inf,
                                   weight * spacing, width_m))
    return result


def _rigid_or(rubber_stiffness_Pa_per_m: float | None) -> float:
    """k_r for the contact: the given stiffness, or ``math.inf`` (rigid plate) for None. [Pa/m]"""
    return math.inf if rubber_stiffness_Pa_per_m is None else float(rubber_stiffness_Pa_per_m)


def _empty_output(count: int) -> PointOutput:
    """A :class:`PointOutput` for ``count`` points (zeros)."""
    return PointOutput(*(np.zeros(count) for _ in range(5)))


def _free_state(count: int) -> PointState:
    """A :class:`PointState` with no anchors (no point in contact yet)."""
    return PointState(np.zeros((count, 3)), np.zeros(count, dtype=bool), np.full(count, -1.0))


def equilibrium_sinkage(vertical_force_N: Callable[[float], float], load_N: float,
                        max_sinkage_m: float, what: str) -> float:
    """Plate sinkage at which the contact's vertical force equals the load.

    Solved with Brent's method on log(sinkage) (the soils' roots span from ~1e-17 m, heavy clay
    with n = 0.13, to decimetres); relative accuracy ~1e-13.

    Parameters
    ----------
    vertical_force_N : callable
        Vertical contact force as a function of the plate face's depth below the surface,
        increasing. [m] -> [N]
    load_N : float
        Vertical load on the plate, > 0. [N]
    max_sinkage_m : float
        Deepest accepted sinkage. [m]
    what : str
        Description of plate and soil for the error message. [-]

    Returns
    -------
    float
        Depth of the plate face below the surface (total sinkage). [m]

    Raises
    ------
    RigError
        (argument ``load_N``) if the plate would sink deeper than ``max_sinkage_m``.
    """
    capacity_N = vertical_force_N(max_sinkage_m)
    if capacity_N < load_N:
        raise RigError("load_N", f"{load_N:g} N sinks {what} deeper than {max_sinkage_m:g} m; "
                                 f"allowed: (0, {capacity_N:.6g}] N")
    hi = math.log(max_sinkage_m)
    lo = hi - _SINKAGE_BRACKET_DECADES * math.log(10.0)
    if vertical_force_N(math.exp(lo)) >= load_N:
        return math.exp(lo)
    u = brentq(lambda v: vertical_force_N(math.exp(v)) - load_N, lo, hi, xtol=1e-13, rtol=1e-14)
    return math.exp(u)


def _plate_force(points: list[ContactPoint], terrain: FlatTerrain, gc: GroundContact, state: PointState,
                 out: PointOutput | None, bekker_width_m: float, centre_x_m: float,
                 velocity_m_per_s: tuple[float, float, float]) -> Callable[[float], tuple[float, ...]]:
    """Wrench on the plate (world frame) as a function of the face depth below the surface.

    The plate frame is horizontal with its origin on the face at x = ``centre_x_m``; the
    returned function calls :func:`.contact.element_ground_wrench` with the given state
    (anchors), so the shear present in ``state`` acts in every evaluation.
    """
    def wrench(depth_m: float) -> tuple[float, ...]:
        centre = (centre_x_m, 0.0, terrain.height(centre_x_m, 0.0) - depth_m)
        return element_ground_wrench(centre, _IDENTITY, velocity_m_per_s, _NO_ROTATION, points, terrain, gc,
                                     state, out, bekker_width_m)
    return wrench


def _soil_and_contact(soil: Soil | str, ground_contact: GroundContact | None) -> tuple[Soil, GroundContact]:
    """Resolve a soil name/path and the vehicle's ground-contact numbers (default: built-in vehicle)."""
    soil = soil if isinstance(soil, Soil) else load_soil(soil)
    gc = ground_contact if ground_contact is not None else load_vehicle().ground_contact
    return soil, gc


def _loaded_plate(soil: Soil, load_N: float, width_m: float, length_m: float, count: int,
                  points: list[ContactPoint], bekker_width_m: float, rubber_stiffness_Pa_per_m: float | None,
                  wrench: Callable[[float], tuple[float, ...]], out: PointOutput,
                  max_sinkage_m: float) -> PlateSinkage:
    """Solve the plate (``count`` points along) for its equilibrium depth; a :class:`PlateSinkage`."""
    what = f"a {width_m:g} x {length_m:g} m plate into {soil.name}"
    depth_m = equilibrium_sinkage(lambda d: wrench(d)[2], load_N, max_sinkage_m, what)
    fz = wrench(depth_m)[2]
    touching = out.total_sinkage_m > 0.0
    area = float(sum(pt.area_m2 for pt, t in zip(points, touching) if t))
    return PlateSinkage(soil.name, float(load_N), float(width_m), float(length_m), count, bekker_width_m,
                        rubber_stiffness_Pa_per_m, float(out.soil_sinkage_m[touching].mean()), depth_m,
                        float(out.rubber_deflection_m[touching].mean()), fz / area, area, fz)


def plate_sinkage(soil: Soil | str, load_N: float, width_m: float, length_m: float,
                  points: int = DEFAULT_POINTS, rubber_stiffness_Pa_per_m: float | None = None,
                  max_sinkage_m: float = DEFAULT_MAX_SINKAGE_M,
                  ground_contact: GroundContact | None = None) -> PlateSinkage:
    """Static sinkage of a rigid flat plate under a vertical load (plate-sinkage test).

    The plate (:func:`plate_contact_points`) is lowered into :class:`.terrain.FlatTerrain` at zero
    velocity until the vertical force of :func:`.contact.element_ground_wrench` equals the load
    (:func:`equilibrium_sinkage`). For a rigid plate this is the inverted Bekker relation
    z0 = (p / (k_c/b + k_phi))^(1/n), p = W / (b l) (paper Sec. 2.4; docs/terramechanics.md §1).

    Parameters
    ----------
    soil : Soil or str
        Soil, or a bundled soil name / TOML path for :func:`.soils.load_soil`.
    load_N : float
        Vertical load W, > 0. [N]
    width_m, length_m : float
        Plate width b and length l, > 0. [m]
    points : int, optional
        Contact points along the length, both edges included, 2 .. ``MAX_POINTS``. [-]
    rubber_stiffness_Pa_per_m : float or None, optional
        Series rubber stiffness k_r under the plate; None for a rigid plate. [Pa/m]
    max_sinkage_m : float, optional
        Deepest accepted sinkage, at most ``MAX_SINKAGE_LIMIT_M``; a load that sinks the plate
        deeper raises. [m]
    ground_contact : GroundContact or None, optional
        Rubber damping and slip regularisation; default: the built-in vehicle's.

    Returns
    -------
    PlateSinkage
        ``sinkage_m`` (soil), ``pressure_Pa`` (mean), rubber deflection, contact area. [SI]

    Raises
    ------
    RigError
        Invalid input or a load the soil cannot carry within ``max_sinkage_m``.
    SoilError
        Unknown soil name or invalid soil file.
    """
    _check_plate(load_N, width_m, length_m, points, max_sinkage_m, rubber_stiffness_Pa_per_m)
    soil, gc = _soil_and_contact(soil, ground_contact)
    bekker_width_m = min(width_m, length_m)
    pts = plate_contact_points(width_m, length_m, points, _rigid_or(rubber_stiffness_Pa_per_m))
    out = _empty_output(len(pts))
    wrench = _plate_force(pts, FlatTerrain(soil), gc, _free_state(len(pts)), out, bekker_width_m, 0.0,
                          (0.0, 0.0, 0.0))
    return _loaded_plate(soil, load_N, width_m, length_m, points, pts, bekker_width_m,
                         rubber_stiffness_Pa_per_m, wrench, out, max_sinkage_m)


def compaction_resistance_N(probe: ContactPoint, terrain: FlatTerrain, gc: GroundContact,
                            bekker_width_m: float, width_m: float, front_depth_m: float,
                            samples: int = _COMPACTION_SAMPLES) -> float:
    """Compaction resistance as the pressure work per unit travel of the plate's front edge.

    R_c = b int_0^z0 p d(dz): the contact law's pressure p on ``probe`` (zero velocity), as its
    depth below the surface goes from 0 to ``front_depth_m``, integrated over its soil sinkage
    dz (trapezoid rule on a grid graded as u^3 towards the surface, where p ~ dz^n is steep for
    n < 1; relative error ~1e-6 for 400 samples). For a rigid plate dz is the depth and the
    result is Bekker's R_c = b k z0^(n+1)/(n+1) (Bekker 1969; Wong 2001 Ch. 2; docs/terramechanics.md §2).

    Parameters
    ----------
    probe : ContactPoint
        A plate point (its rubber stiffness is used; its area is not). [-]
    terrain : FlatTerrain
    gc : GroundContact
    bekker_width_m : float
        b of k_c/b. [m]
    width_m : float
        Plate width b that sweeps the soil. [m]
    front_depth_m : float
        Depth of the plate face below the surface (total sinkage). [m]
    samples : int, optional
        Grid points of the integral. [-]

    Returns
    -------
    float
        R_c, opposing the travel, >= 0. [N]
    """
    out = _empty_output(1)
    wrench = _plate_force([probe], terrain, gc, _free_state(1), out, bekker_width_m, 0.0, (0.0, 0.0, 0.0))
    soil_sinkage = np.zeros(samples)
    pressure = np.zeros(samples)
    for k, u in enumerate(np.linspace(0.0, 1.0, samples)):
        wrench(front_depth_m * u ** 3)
        soil_sinkage[k], pressure[k] = out.soil_sinkage_m[0], out.pressure_Pa[0]
    return width_m * float(np.sum(0.5 * (pressure[1:] + pressure[:-1]) * np.diff(soil_sinkage)))


def steady_slip_state(points: list[ContactPoint], terrain: FlatTerrain, depth_m: float,
                      slip: float) -> tuple[list[ContactPoint], PointState, float]:
    """Time-march a belt through the plate's contact run until the shear anchors are steady.

    The ``len(points)`` slots of the contact run (front edge first, evenly spaced by s) and one
    lifted return slot carry ``len(points) + 1`` belt material points. Every step of
    dt = s / V_t moves the plate forward by V dt = (1 - i) s and the belt one slot backwards
    relative to the plate (so the positions do not depend on V_t itself), and calls
    :func:`~bunker_exudyn.physics.shear_anchors.update_anchors` with the points' world positions and sinkages (the vehicle's
    contact-manager step). After one belt revolution a point in
    slot k has j = -i k s along x (docs/terramechanics.md §3: j = i x).

    Parameters
    ----------
    points : list of ContactPoint
        Plate points from :func:`plate_contact_points`. [-]
    terrain : FlatTerrain
    depth_m : float
        Depth of the plate face below the surface during the march, > 0. [m]
    slip : float
        Slip i = 1 - V / V_t, 0 .. 1. [-]

    Returns
    -------
    belt_points : list of ContactPoint
        The contact point occupying each belt point's slot at the end (state order). [-]
    state : PointState
        Anchors of the belt points. [m]
    centre_x_m : float
        World x of the plate frame at the end. [m]
    """
    spacing = points[0].position_m[0] - points[1].position_m[0]
    lifted = dataclasses.replace(points[-1], position_m=(points[-1].position_m[0] - spacing, 0.0,
                                                         _RETURN_SLOT_LIFT_M))
    slots = points + [lifted]
    slot_x = np.array([pt.position_m[0] for pt in slots])
    slot_z = np.array([pt.position_m[2] for pt in slots])
    belt = len(slots)
    state = _free_state(belt)
    centre_x = 0.0
    steps = belt + 1  # one revolution and a step: every point in the run entered at the front
    for step in range(steps):
        centre_x = (1.0 - slip) * spacing * step
        slot_of = (np.arange(belt) + step) % belt
        surface = terrain.height(centre_x, 0.0)  # flat: one height for the whole plate
        world = np.column_stack((centre_x + slot_x[slot_of], np.zeros(belt),
                                 surface - depth_m + slot_z[slot_of]))
        update_anchors(state, world, surface - world[:, 2])
    return [slots[k] for k in slot_of], state, centre_x


def _shear_cap_branch(soil: Soil, bekker_width_m: float, pressure_Pa: float) -> str:
    """Active branch of tau_max = min(mu_s p, c + p tan phi) at the plate pressure (paper Sec. 2.4)."""
    constants = soil_constants(soil, bekker_width_m)
    friction = constants.mu_s * pressure_Pa
    return "mu_s p" if friction < constants.cohesion_Pa + pressure_Pa * constants.tan_phi else "c + p tan(phi)"


def traction_at_slip(soil: Soil | str, load_N: float, width_m: float, length_m: float, slip: float,
                     points: int = DEFAULT_POINTS, track_speed_m_per_s: float = DEFAULT_TRACK_SPEED_M_PER_S,
                     rubber_stiffness_Pa_per_m: float | None = None,
                     max_sinkage_m: float = DEFAULT_MAX_SINKAGE_M,
                     ground_contact: GroundContact | None = None) -> Traction:
    """Steady-state tractive effort, compaction resistance and drawbar pull of a rigid track plate.

    The plate of :func:`plate_sinkage` is driven at constant slip i: the shear anchors come from
    :func:`steady_slip_state` (the contact code's anchor mechanism on a marching belt), then the
    plate depth is solved again with that shear present (:func:`equilibrium_sinkage`). The
    tractive effort is the longitudinal force of :func:`.contact.element_ground_wrench`, with
    tau = min(mu_s p, c + p tan phi) (1 - exp(-j/K)) per point (paper Sec. 2.4, eq. (5)); for
    uniform pressure its closed form is F = A tau_max [1 - K/(i l) (1 - exp(-i l/K))]
    (docs/terramechanics.md §4). The motion resistance is the compaction resistance
    (:func:`compaction_resistance_N`); drawbar pull = tractive effort - motion resistance.

    Parameters
    ----------
    soil : Soil or str
        Soil, or a bundled soil name / TOML path.
    load_N : float
        Vertical load W, > 0. [N]
    width_m, length_m : float
        Plate width b and contact length l, > 0. [m]
    slip : float
        Slip i = 1 - V / V_t in [0, 1] (0: free rolling, 1: spinning in place). [-]
    points : int, optional
        Contact points along the length, both edges included, 2 .. ``MAX_POINTS``. [-]
    track_speed_m_per_s : float, optional
        Track speed V_t relative to the plate, > 0; only the slip speed i V_t matters, through
        the contact's slip-speed regularisation (shear scaled down below 0.01 m/s). [m/s]
    rubber_stiffness_Pa_per_m : float or None, optional
        Series rubber stiffness under the plate; None for a rigid plate. [Pa/m]
    max_sinkage_m : float, optional
        Deepest accepted sinkage. [m]
    ground_contact : GroundContact or None, optional
        Default: the built-in vehicle's.

    Returns
    -------
    Traction
        ``tractive_effort_N``, ``motion_resistance_N``, ``drawbar_pull_N``, ``sinkage_m`` and the
        inputs. [SI]

    Raises
    ------
    RigError, SoilError
        As :func:`plate_sinkage`; also a slip outside [0, 1].
    """
    _check_plate(load_N, width_m, length_m, points, max_sinkage_m, rubber_stiffness_Pa_per_m)
    _check("slip", slip, 0.0, 1.0, closed_low=True)
    _check("track_speed_m_per_s", track_speed_m_per_s, 0.0, math.inf)
    soil, gc = _soil_and_contact(soil, ground_contact)
    static = plate_sinkage(soil, load_N, width_m, length_m, points, rubber_stiffness_Pa_per_m, max_sinkage_m, gc)
    terrain = FlatTerrain(soil)
    plate = plate_contact_points(width_m, length_m, points, _rigid_or(rubber_stiffness_Pa_per_m))
    belt_points, state, centre_x = steady_slip_state(plate, terrain, static.total_sinkage_m, slip)
    slip_velocity = -slip * track_speed_m_per_s
    out = _empty_output(len(belt_points))
    wrench = _plate_force(belt_points, terrain, gc, state, out, static.bekker_width_m, centre_x,
                          (slip_velocity, 0.0, 0.0))
    loaded = _loaded_plate(soil, load_N, width_m, length_m, points, belt_points, static.bekker_width_m,
                           rubber_stiffness_Pa_per_m, wrench, out, max_sinkage_m)
    depth = loaded.total_sinkage_m
    tractive = wrench(depth)[0]
    resistance = compaction_resistance_N(plate[0], terrain, gc, static.bekker_width_m, width_m, depth)
    return Traction(**dataclasses.asdict(loaded), slip=float(slip), track_speed_m_per_s=float(track_speed_m_per_s),
                    slip_velocity_m_per_s=slip_velocity,
                    shear_cap=_shear_cap_branch(soil, static.bekker_width_m, loaded.pressure_Pa),
                    tractive_effort_N=tractive, motion_resistance_N=resistance,
                    drawbar_pull_N=tractive - resistance)

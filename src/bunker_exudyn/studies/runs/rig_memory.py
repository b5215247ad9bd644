"""Soil test rigs on a soil with memory (issue 17): a load-unload-reload plate cycle and a
multi-pass track segment, on the vehicle's own contact law (split from
:mod:`bunker_exudyn.studies.runs.rig`, whose plate and traction rigs they build on).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from bunker_exudyn.params.soils import Soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.params.vehicle import GroundContact
from bunker_exudyn.physics import laws
from bunker_exudyn.physics.element_contact import (
    ContactPoint, TerrainTables, element_ground_wrench, point_tables, soil_constants)
from bunker_exudyn.physics.soil_memory import SoilMemory
from bunker_exudyn.studies.runs.rig import (
    DEFAULT_MAX_SINKAGE_M, _NO_ROTATION, RigError, _check, _check_plate, _empty_output, _free_state, _soil_and_contact,
    equilibrium_sinkage, plate_contact_points)

__all__ = ["PlateCycle", "TrackPasses", "plate_cycle", "track_passes"]


#: Node spacing of the rigs' memory grid [m] (the plates are uniform, so it only sets how
#: finely the rut of the moving segment is sampled).
RIG_MEMORY_CELL_M: float = 0.005


@dataclass(frozen=True)
class PlateCycle:
    """A rigid plate pressed by a sequence of loads into a soil with memory (SI units in the names).

    ``sinkage_m[k]`` is the soil sinkage at equilibrium under ``loads_N[k]``;
    ``residual_sinkage_m`` the rut the plate leaves when it is lifted after the last load.
    """

    soil: str
    width_m: float
    length_m: float
    loads_N: tuple[float, ...]
    pressure_Pa: tuple[float, ...]
    sinkage_m: tuple[float, ...]
    deepest_sinkage_m: float
    residual_sinkage_m: float

    def as_dict(self) -> dict:
        """JSON-ready dictionary, first key ``rig`` naming the rig."""
        return {"rig": "plate_cycle", **dataclasses.asdict(self)}


def _memory_soil(soil: Soil) -> None:
    """Refuse (RigError) a soil without unloading parameters for the memory rigs."""
    if not soil.has_memory:
        raise RigError("soil", f"{soil.name} has no unloading parameters (unloading_k0_Pa_per_m, "
                               f"unloading_A_u_Pa_per_m2): it is elastic and keeps no rut")


class _RigGround:
    """A flat soil with memory under a rig's rigid bodies: the vehicle's contact law
    (:func:`.contact.element_ground_wrench`) and the vehicle's memory update
    (:meth:`~bunker_exudyn.physics.soil_memory.SoilMemory.remember`) on groups of contact points,
    each group a rigid face with its own rotation (world rotation matrices)."""

    def __init__(self, soil: Soil, gc: GroundContact, bekker_width_m: float,
                 faces: list[tuple[list[ContactPoint], np.ndarray, np.ndarray]], memory: SoilMemory) -> None:
        self.soil, self.gc, self.bekker_width_m, self.memory = soil, gc, bekker_width_m, memory
        self.terrain = FlatTerrain(soil)
        self.faces = faces  # (points, face origin relative to the body reference [m], rotation)
        self.tables = TerrainTables.of(self.terrain, bekker_width_m).with_memory(memory)
        points = [pt for pts, _, _ in faces for pt in pts]
        self.reals, _ = point_tables(points)
        self.rotations = np.ascontiguousarray(np.stack([r for _, _, r in faces]))
        self.point_face = np.repeat(np.arange(len(faces)), [len(pts) for pts, _, _ in faces])
        self.outputs = [_empty_output(len(pts)) for pts, _, _ in faces]

    def wrench(self, reference_m: np.ndarray) -> np.ndarray:
        """Total force (3,) on the faces with the body reference at ``reference_m`` (world). [N]"""
        force = np.zeros(3)
        for (pts, origin, rot), out in zip(self.faces, self.outputs):
            w = element_ground_wrench(reference_m + origin, rot, (0.0, 0.0, 0.0), _NO_ROTATION, pts, self.terrain,
                                      self.gc, _free_state(len(pts)), out, self.bekker_width_m, self.memory)
            force += w[:3]
        return force

    def remember(self, reference_m: np.ndarray, time_s: float) -> None:
        """Update the memory for the faces at ``reference_m`` (one rig step at time ``time_s``;
        the rig's points carry no state from step to step: they read the grid)."""
        world = np.concatenate([reference_m + origin + np.asarray([p.position_m for p in pts]) @ rot.T
                                for pts, origin, rot in self.faces])
        heights = np.full(len(world), self.terrain.height_m)
        self.memory.remember(self.tables.surface, np.zeros((len(world), 6)), self.tables.soils, world,
                             self.rotations, self.point_face, self.reals, _free_state(len(world)), time_s, heights)

    def depth_for(self, load_N: float, x_m: float, max_sinkage_m: float) -> float:
        """Depth of the body reference below the surface at which the vertical force is ``load_N``. [m]"""
        return equilibrium_sinkage(lambda d: self.wrench(np.array([x_m, 0.0, -d]))[2], load_N, max_sinkage_m,
                                   f"the rig body into {self.soil.name}")


def plate_cycle(soil: Soil | str, loads_N: tuple[float, ...], width_m: float, length_m: float,
                points: int = 21, max_sinkage_m: float = DEFAULT_MAX_SINKAGE_M,
                ground_contact: GroundContact | None = None) -> PlateCycle:
    """Press a rigid plate into a soil with memory with each load of ``loads_N`` in turn.

    Between two loads the ground keeps its memory (updated from the plate's contact as the
    vehicle's is, once per load step), so a smaller load unloads the soil along the
    unloading-reloading line and a larger one reloads along it and then follows the virgin
    Bekker curve (Wong 2001, Sec. 2.4.3; :func:`bunker_exudyn.physics.laws.memory_soil_pressure`).
    After the last load the plate is lifted: ``residual_sinkage_m`` is the rut it leaves.

    Closed form for a rigid plate (p = W / (b l), k = k_c / b + k_phi, z_u the deepest sinkage
    so far, p_u = k z_u^n, k_u = k_0 + A_u z_u): z = (p / k)^(1/n) where p >= p_u, else
    z = z_u - (p_u - p) / k_u; residual z_u - p_u / k_u (tests/unit/test_soil_memory_rig.py).

    Parameters
    ----------
    soil : Soil or str
        A soil with unloading parameters, or its name / TOML path.
    loads_N : sequence of float
        Vertical loads, each > 0, in order. [N]
    width_m, length_m : float
        Plate width b and length l. [m]
    points : int, optional
        Contact points along the length. [-]
    max_sinkage_m : float, optional
        Deepest accepted sinkage. [m]
    ground_contact : GroundContact or None, optional
        Default: the built-in vehicle's.

    Returns
    -------
    PlateCycle
    """
    _check_plate(1.0, width_m, length_m, points, max_sinkage_m, None)
    loads = tuple(float(w) for w in loads_N)
    if not loads:
        raise RigError("loads_N", "must hold at least one load")
    for w in loads:
        _check("loads_N", w, 0.0, math.inf)
    soil, gc = _soil_and_contact(soil, ground_contact)
    _memory_soil(soil)
    cell = min(RIG_MEMORY_CELL_M, 0.25 * min(width_m, length_m))
    nx, ny = int(math.ceil(length_m / cell)) + 5, int(math.ceil(width_m / cell)) + 5
    memory = SoilMemory.blank(-0.5 * (nx - 1) * cell, -0.5 * (ny - 1) * cell, cell, nx, ny)
    plate = plate_contact_points(width_m, length_m, points)
    ground = _RigGround(soil, gc, min(width_m, length_m), [(plate, np.zeros(3), np.eye(3))], memory)
    sinkage = []
    for k, w in enumerate(loads):
        depth = ground.depth_for(w, 0.0, max_sinkage_m)
        ground.wrench(np.array([0.0, 0.0, -depth]))
        sinkage.append(float(ground.outputs[0].soil_sinkage_m.mean()))
        ground.remember(np.array([0.0, 0.0, -depth]), float(k))
    surface, soils = ground.tables.surface, ground.tables.soils
    maps = memory.maps(surface, soils)
    centre = np.argmin(np.abs(maps["terrain/y_m"])), np.argmin(np.abs(maps["terrain/x_m"]))
    return PlateCycle(soil.name, float(width_m), float(length_m), loads,
                      tuple(w / (width_m * length_m) for w in loads), tuple(sinkage),
                      float(maps["terrain/max_soil_sinkage_m"][centre]),
                      float(maps["terrain/permanent_sinkage_m"][centre]))


@dataclass(frozen=True)
class TrackPasses:
    """A loaded rigid track segment driven several times along the same line over a soil with
    memory (SI units in the names); one entry per pass in the tuples.

    ``sinkage_m``: the soil sinkage under the flat part in the steady middle of the pass;
    ``compaction_resistance_N``: the mean horizontal force the soil puts against the travel
    there; ``rut_depth_m``: the rut left behind (mean over the steady middle);
    ``closed_form_compaction_resistance_N``: the work per unit travel of the repetitive-loading
    law between the pass's steady sinkage z0 and the state the previous pass left (z_u, p_u,
    k_u; all zero before the first)::

        R = b [k (z0^(n+1) - z_u^(n+1)) / (n+1) + p_u^2 / (2 k_u) - p0^2 / (2 k_u(z0))]

    (reloading along the line, then the virgin curve to z0, less what the unloading line gives
    back behind the segment; p0 = k z0^n). For the first pass it is Bekker's compaction
    resistance b k z0^(n+1)/(n+1) (Bekker 1969; Wong 2001, Ch. 2) less the elastic rebound.
    """

    soil: str
    load_N: float
    width_m: float
    flat_length_m: float
    ramp_angle_deg: float
    step_m: float
    sinkage_m: tuple[float, ...]
    compaction_resistance_N: tuple[float, ...]
    closed_form_compaction_resistance_N: tuple[float, ...]
    rut_depth_m: tuple[float, ...]

    def as_dict(self) -> dict:
        """JSON-ready dictionary, first key ``rig`` naming the rig."""
        return {"rig": "track_passes", **dataclasses.asdict(self)}


def _pitch(angle_rad: float) -> np.ndarray:
    """Rotation about the lateral y axis by ``angle_rad`` (element -> world). [-]"""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _segment_faces(width_m: float, flat_length_m: float, ramp_angle_rad: float, ramp_height_m: float,
                   spacing_m: float) -> list[tuple[list[ContactPoint], np.ndarray, np.ndarray]]:
    """Faces of a track segment: a flat part of length ``flat_length_m`` (reference at its
    centre) with a front ramp rising towards +x and a rear ramp rising towards -x at
    ``ramp_angle_rad`` to the height ``ramp_height_m``, points every ``spacing_m`` along each face. [m]"""
    flat = plate_contact_points(width_m, flat_length_m, max(int(round(flat_length_m / spacing_m)) + 1, 2))
    ramp_length = ramp_height_m / math.sin(ramp_angle_rad)
    count = max(int(round(ramp_length / spacing_m)), 1)
    # a ramp starts (local x = 0) on the flat part's edge; midpoint rule on segments graded as
    # (k / count)^3 towards the edge: the rear ramp's pressure drops from p0 to 0 within
    # p0 / k_u of depth, and a later pass presses only the last fraction of a millimetre
    edges = ramp_length * (np.arange(count + 1) / count) ** 3
    ramp = [dataclasses.replace(flat[0], position_m=(0.5 * (a + b), 0.0, 0.0), area_m2=(b - a) * width_m,
                                edge_length_m=b - a, footprint_x_m=None, footprint_length_m=None)
            for a, b in zip(edges[:-1], edges[1:])]
    mirrored = [dataclasses.replace(pt, position_m=(-pt.position_m[0], 0.0, 0.0)) for pt in ramp]
    half = 0.5 * flat_length_m
    return [(flat, np.zeros(3), np.eye(3)), (ramp, np.array([half, 0.0, 0.0]), _pitch(-ramp_angle_rad)),
            (mirrored, np.array([-half, 0.0, 0.0]), _pitch(ramp_angle_rad))]


def track_passes(soil: Soil | str, load_N: float, width_m: float, flat_length_m: float, passes: int = 2,
                 travel_m: float = 1.0, ramp_angle_deg: float = 15.0, ramp_height_m: float = 0.05,
                 step_m: float = 0.005, max_sinkage_m: float = DEFAULT_MAX_SINKAGE_M,
                 ground_contact: GroundContact | None = None) -> TrackPasses:
    """Drive a loaded rigid track segment ``passes`` times along the same line over a soil with memory.

    The segment (a flat part with a front and a rear ramp at ``ramp_angle_deg``, like a track's
    contact run between its front and rear wheel) is guided: it moves forward by ``step_m`` per
    rig step, quasi-statically, and sinks until the soil carries ``load_N`` (no pitch, no
    shear: the belt of a track lays down on the ground without sliding). After every step the
    ground's memory is updated as the vehicle's is. The soil then pushes on the ramps: the front
    ramp presses virgin soil (Bekker), the rear ramp rides on soil that unloads along the
    unloading line, so the horizontal force is the compaction resistance; on an elastic soil the
    rear ramp would get back what the front one spent. Each pass starts at x = 0 (the segment's
    centre) and ends at ``travel_m``; the steady part is the middle half of the travel.

    Parameters
    ----------
    soil : Soil or str
        A soil with unloading parameters, or its name / TOML path.
    load_N : float
        Vertical load on the segment. [N]
    width_m, flat_length_m : float
        Segment width and the length of its flat part. [m]
    passes : int, optional
        Passes over the same line, 1 .. 20. [-]
    travel_m, step_m : float, optional
        Travel per pass and advance per rig step. [m]
    ramp_angle_deg, ramp_height_m : float, optional
        Angle of both ramps [deg] and the height they rise to [m].
    max_sinkage_m : float, optional
        Deepest accepted sinkage. [m]
    ground_contact : GroundContact or None, optional
        Default: the built-in vehicle's.

    Returns
    -------
    TrackPasses
        Per pass: sinkage, compaction resistance, its closed form, rut depth.
    """
    _check_plate(load_N, width_m, flat_length_m, 2, max_sinkage_m, None)
    _check("travel_m", travel_m, 0.0, 100.0)
    _check("ramp_angle_deg", ramp_angle_deg, 1.0, 60.0, closed_low=True)
    _check("ramp_height_m", ramp_height_m, 0.0, 1.0)
    _check("step_m", step_m, 1e-4, 0.1, closed_low=True)
    if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)) or not 1 <= passes <= 20:
        raise RigError("passes", f"must be an integer in [1, 20] (got {passes!r})")
    soil, gc = _soil_and_contact(soil, ground_contact)
    _memory_soil(soil)
    alpha = math.radians(ramp_angle_deg)
    faces = _segment_faces(width_m, flat_length_m, alpha, ramp_height_m, 0.5 * step_m)
    reach = 0.5 * flat_length_m + ramp_height_m / math.tan(alpha)
    cell = min(RIG_MEMORY_CELL_M, step_m)
    nx = int(math.ceil((travel_m + 2.0 * reach) / cell)) + 5
    ny = int(math.ceil(width_m / cell)) + 5
    memory = SoilMemory.blank(-reach - 2.0 * cell, -0.5 * (ny - 1) * cell, cell, nx, ny,
                              pass_gap_s=0.5)
    ground = _RigGround(soil, gc, width_m, faces, memory)
    constants = soil_constants(soil, width_m)
    steps = int(round(travel_m / step_m))
    steady = slice(steps // 4, 3 * steps // 4 + 1)
    sinkage, resistance, closed_form, rut = [], [], [], []
    time_s, z_u, rebound_u = 0.0, 0.0, 0.0
    for _ in range(passes):
        depth, force = np.zeros(steps + 1), np.zeros(steps + 1)
        for k in range(steps + 1):
            x = k * step_m
            depth[k] = ground.depth_for(load_N, x, max_sinkage_m)
            force[k] = -ground.wrench(np.array([x, 0.0, -depth[k]]))[0]
            ground.remember(np.array([x, 0.0, -depth[k]]), time_s)
            time_s += 1e-3
        time_s += 10.0  # the next pass comes later than the pass gap
        z0 = float(depth[steady].mean())
        k, n = constants.k_soil, constants.n
        p0 = k * z0 ** n
        rebound = 0.5 * p0 * p0 / laws.unloading_stiffness(z0, constants.k0_unloading, constants.a_u_unloading)  # [J/m^2]
        sinkage.append(z0)
        resistance.append(float(force[steady].mean()))
        closed_form.append(width_m * (k * (z0 ** (n + 1.0) - z_u ** (n + 1.0)) / (n + 1.0) + rebound_u - rebound))
        z_u, rebound_u = max(z0, z_u), rebound
        maps = memory.maps(ground.tables.surface, ground.tables.soils)
        x_axis, y_axis = maps["terrain/x_m"], maps["terrain/y_m"]
        row = np.argmin(np.abs(y_axis))
        middle = (x_axis >= 0.25 * travel_m - 0.5 * flat_length_m) & (x_axis <= 0.75 * travel_m - reach)
        rut.append(float(maps["terrain/permanent_sinkage_m"][row, middle].mean()) if middle.any() else math.nan)
    return TrackPasses(soil.name, float(load_N), float(width_m), float(flat_length_m), float(ramp_angle_deg),
                       float(step_m), tuple(sinkage), tuple(resistance), tuple(closed_form), tuple(rut))

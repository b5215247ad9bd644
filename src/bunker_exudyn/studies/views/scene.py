"""The run as a 3-D scene: the belt elements with their grousers, the wheels, the chassis and the
terrain with its ruts, from the result file alone (no solve is repeated).

What each part is drawn from:

* **belt elements**: oriented boxes l_e x w_e x h (element frame: x along the belt, y across, z
  normal, the ground face at z = -h/2) at the recorded ``track_{side}/element_position_m`` and
  ``track_{side}/element_quaternion_1``; each element's **grouser** a box of its section inside the
  element (length lg, height h_g below the ground face, :func:`~bunker_exudyn.physics.belt.grouser_layout`).
  Cell data: ``part``, ``side`` (0 right, 1 left), ``element`` and ``pressure_Pa`` (the element's
  mean ground pressure ``element_pressure_Pa``);
* **wheels**: cylinders of each wheel's radius and width at ``track_{side}/wheel_position_m``,
  their axes along the chassis' lateral axis (the arms turn about lateral axes);
* **chassis**: a schematic box, not the CAD shape: from the rearmost to the foremost wheel
  centre, between the tracks' inner edges, from the lowest wheel centre to 0.06 m above the
  highest, at the chassis pose (``chassis/position_m``, ``chassis/rpy_rad``);
* **contact points**: the belts' ground contact points with their pressure, as vertices;
* **terrain**: the surface of the library terrain the result names (z = 0 where the terrain is
  not a library one) on a grid over the path plus :data:`TERRAIN_MARGIN_M`; on a soil with memory
  less the permanent rut z_p of the latest state at or before each frame (the ``--terrain-snapshots-s``
  snapshots and the final state), so the rut grows through the series. A step's vertical face
  is drawn as a ramp one grid cell long.

:func:`export_vtk_scene` writes it as VTK XML (:mod:`bunker_exudyn.io.vtk_xml`), one series
ParaView opens ready to play: ``series.pvd`` with, per frame, part 0 ``vehicle_NNNN.vtp``, part 1
``contact_points_NNNN.vtp`` and part 2 ``terrain_KK.vtp`` (one file per terrain state).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.io.vtk_xml import Mesh, merge, write_collection, write_polydata
from bunker_exudyn.model.contact_manager import rotation_from_euler_parameters
from bunker_exudyn.model.track_geometry import WHEEL_NAMES, wheel_parameters
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.physics.belt import grouser_layout
from bunker_exudyn.physics.kinematics import rotation_from_rpy
from bunker_exudyn.schema import InputError
from bunker_exudyn.studies.analysis.compaction.memory import GroundMemory

#: Cell ``part`` codes of the vehicle mesh. [-]
PART_ELEMENT, PART_GROUSER, PART_WHEEL, PART_CHASSIS = 0, 1, 2, 3
#: Side codes (``side`` cell data), in the order of the per-side channels. [-]
SIDE_CODES = {"right": 0, "left": 1}
#: Terrain drawn beyond the path's bounding box. [m]
TERRAIN_MARGIN_M = 1.0
#: Terrain grid cell, and the most cells along a side (a longer path gets coarser cells). [m], [-]
TERRAIN_CELL_M, TERRAIN_MAX_CELLS = 0.02, 300
#: Facets of a wheel's cylinder. [-]
WHEEL_FACETS = 24
#: Chassis box height above the highest wheel centre (schematic). [m]
CHASSIS_TOP_ABOVE_WHEELS_M = 0.06

# the 8 corners of a unit box (bits x, y, z) and its 6 quads, outward by the right-hand rule
_CORNERS = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
_BOX_FACES = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])


class SceneError(InputError):
    """A result the scene cannot be drawn from; one line naming what is missing."""


def boxes(centres: np.ndarray, rotations: np.ndarray, low: np.ndarray, high: np.ndarray, **cell_data) -> Mesh:
    """Oriented boxes: box k spans ``low[k]`` .. ``high[k]`` (B, 3) in its local frame, placed at
    ``centres[k]`` with ``rotations[k]`` (local -> world). Cell data per box (B,) is repeated
    over its 6 faces. [m]"""
    local = low[:, None, :] + (high - low)[:, None, :] * _CORNERS[None]  # (B, 8, 3)
    world = centres[:, None, :] + np.einsum("bij,bkj->bki", rotations, local)
    faces = (np.arange(len(centres))[:, None, None] * 8 + _BOX_FACES[None]).reshape(-1, 4)
    return Mesh.polygons(world.reshape(-1, 3), faces, {k: np.repeat(np.asarray(v), 6) for k, v in cell_data.items()})


def cylinders(centres: np.ndarray, axis: np.ndarray, radii: np.ndarray, widths: np.ndarray,
              facets: int = WHEEL_FACETS, **cell_data) -> Mesh:
    """Closed cylinders about the unit ``axis`` (3,): radius and width per cylinder (W,), as
    ``facets`` side quads and two ``facets``-gon caps each (cell data repeated over them). [m]"""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    u = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angle = np.linspace(0.0, 2.0 * np.pi, facets, endpoint=False)
    ring = np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * v  # (F, 3)
    meshes = []
    for centre, radius, width, *data in zip(centres, radii, widths, *cell_data.values()):
        points = np.concatenate([centre + radius * ring + s * 0.5 * width * axis for s in (-1.0, 1.0)])
        k = np.arange(facets)
        sides = np.column_stack([k, (k + 1) % facets, (k + 1) % facets + facets, k + facets])
        mesh = Mesh(points, np.concatenate([sides.ravel(), k[::-1], k + facets]),
                    np.concatenate([np.arange(1, facets + 1) * 4, [4 * facets + facets, 4 * facets + 2 * facets]]),
                    cell_data={name: np.full(facets + 2, value) for name, value in zip(cell_data, data)})
        meshes.append(mesh)
    return merge(meshes)


def surface_grid(x_m: np.ndarray, y_m: np.ndarray, z_m: np.ndarray, **point_data) -> Mesh:
    """The height field z (ny, nx) over the nodes x (nx) and y (ny) as quads. [m]"""
    nx, ny = len(x_m), len(y_m)
    gx, gy = np.meshgrid(x_m, y_m)
    index = np.arange(nx * ny).reshape(ny, nx)
    faces = np.stack([index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]], axis=-1).reshape(-1, 4)
    mesh = Mesh.polygons(np.column_stack([gx.ravel(), gy.ravel(), np.asarray(z_m).ravel()]), faces)
    mesh.point_data = {k: np.asarray(v, float).ravel() for k, v in point_data.items()}
    return mesh


@dataclass(frozen=True)
class VehicleShape:
    """The dimensions the scene draws, from the vehicle parameters and the element count.

    Attributes
    ----------
    element_low, element_high : ndarray (3,)
        The element box in its frame. [m]
    grouser_low, grouser_high : ndarray (N, 3)
        Each element's grouser box (NaN rows: no grouser). [m]
    wheel_radius_m, wheel_width_m : ndarray (8,)
        Per wheel of :data:`~bunker_exudyn.model.track_geometry.WHEEL_NAMES`. [m]
    chassis_inner_half_width_m : float
        Half the distance between the tracks' inner edges. [m]
    """

    element_low: np.ndarray
    element_high: np.ndarray
    grouser_low: np.ndarray
    grouser_high: np.ndarray
    wheel_radius_m: np.ndarray
    wheel_width_m: np.ndarray
    chassis_inner_half_width_m: float

    @classmethod
    def of(cls, params, elements: int) -> "VehicleShape":
        belt = params.belt
        le, b, h, hg = belt.length_m / elements, belt.width_m, belt.thickness_m, belt.grouser_height_m
        low, high = np.full((elements, 3), np.nan), np.full((elements, 3), np.nan)
        for k, section in enumerate(grouser_layout(belt, elements)):
            if section.has_grouser:
                x = section.centre_m - 0.5 * le
                low[k] = (x - 0.5 * section.length_m, -0.5 * b, -0.5 * h - hg)
                high[k] = (x + 0.5 * section.length_m, 0.5 * b, -0.5 * h)
        wheels = [wheel_parameters(params, name) for name in WHEEL_NAMES]
        return cls(np.array([-0.5 * le, -0.5 * b, -0.5 * h]), np.array([0.5 * le, 0.5 * b, 0.5 * h]), low, high,
                   np.array([w.radius_m for w in wheels]), np.array([w.width_m for w in wheels]),
                   0.5 * (params.chassis.track_gauge_m - b))


def check_channels(result: Result) -> None:
    """Raise :class:`SceneError` naming the first channel the scene needs and the result lacks."""
    needed = [f"track_{side}/{leaf}" for side in TRACK_SIDES
              for leaf in ("element_position_m", "element_quaternion_1", "wheel_position_m")]
    missing = [name for name in needed + ["chassis/position_m", "chassis/rpy_rad"] if name not in result.channels]
    if missing:
        raise SceneError(f"the result has no channel {missing[0]} (a run recorded without element fields, or "
                         f"written before the 3-D scene; run it again)")


def _chassis_box(result: Result, shape: VehicleShape, i: int, rotation: np.ndarray, first: int = 0) -> Mesh:
    """The schematic chassis box at sample ``i`` (chassis ``rotation`` there), its extent from the
    wheel centres at ``first``."""
    com, rpy = result["chassis/position_m"], result["chassis/rpy_rad"]
    r0 = rotation_from_rpy(rpy[first])
    wheels = np.concatenate([result[f"track_{side}/wheel_position_m"][first] for side in TRACK_SIDES])
    local = (wheels - com[first]) @ r0  # rows: R0^T (w - c)
    low = np.array([local[:, 0].min(), -shape.chassis_inner_half_width_m, local[:, 2].min()])
    high = np.array([local[:, 0].max(), shape.chassis_inner_half_width_m,
                     local[:, 2].max() + CHASSIS_TOP_ABOVE_WHEELS_M])
    return boxes(com[i][None], rotation[None], low[None], high[None], part=[PART_CHASSIS],
                 side=[-1], element=[-1], pressure_Pa=[0.0])


def vehicle_mesh(result: Result, shape: VehicleShape, i: int) -> Mesh:
    """Belt elements, grousers, wheels and chassis at sample ``i`` as one polygon mesh."""
    parts = []
    chassis = rotation_from_rpy(result["chassis/rpy_rad"][i])  # the wheels' axes: its lateral axis
    for side in TRACK_SIDES:
        pos = np.asarray(result[f"track_{side}/element_position_m"][i], float)
        rot = rotation_from_euler_parameters(np.asarray(result[f"track_{side}/element_quaternion_1"][i], float))
        n = len(pos)
        pressure = result.channels.get(f"track_{side}/element_pressure_Pa")
        pressure = np.nan_to_num(pressure[i]) if pressure is not None else np.zeros(n)
        code, index = np.full(n, SIDE_CODES[side]), np.arange(n)
        parts.append(boxes(pos, rot, np.tile(shape.element_low, (n, 1)), np.tile(shape.element_high, (n, 1)),
                           part=np.full(n, PART_ELEMENT), side=code, element=index, pressure_Pa=pressure))
        g = np.all(np.isfinite(shape.grouser_low[:n]), axis=1)
        parts.append(boxes(pos[g], rot[g], shape.grouser_low[:n][g], shape.grouser_high[:n][g],
                           part=np.full(g.sum(), PART_GROUSER), side=code[g], element=index[g],
                           pressure_Pa=pressure[g]))
        centres = np.asarray(result[f"track_{side}/wheel_position_m"][i], float)
        w = len(centres)
        parts.append(cylinders(centres, chassis[:, 1], shape.wheel_radius_m[:w], shape.wheel_width_m[:w],
                               part=np.full(w, PART_WHEEL), side=np.full(w, SIDE_CODES[side]), element=np.arange(w),
                               pressure_Pa=np.zeros(w)))
    parts.append(_chassis_box(result, shape, i, chassis))
    return merge(parts)


def contact_points_mesh(result: Result, i: int) -> Mesh:
    """The belts' ground contact points at sample ``i`` as vertices with ``pressure_Pa``."""
    xyz, pressure = [], []
    for side in TRACK_SIDES:
        name = f"track_{side}/point_position_m"
        if name not in result.channels:
            continue
        pts = np.asarray(result[name][i], float).reshape(-1, 3)
        p = result.channels.get(f"track_{side}/point_pressure_Pa")
        p = np.asarray(p[i], float).reshape(-1) if p is not None else np.zeros(len(pts))
        keep = np.all(np.isfinite(pts), axis=1)
        xyz.append(pts[keep])
        pressure.append(np.nan_to_num(p[keep]))
    if not xyz:
        return Mesh.point_cloud(np.zeros((0, 3)), {"pressure_Pa": np.zeros(0)})
    return Mesh.point_cloud(np.concatenate(xyz), {"pressure_Pa": np.concatenate(pressure)})


@dataclass(frozen=True)
class TerrainStates:
    """The terrain surface over the scene's grid and, on a soil with memory, the rut of each
    recorded state (the snapshots, then the final state at the run's end).

    Attributes
    ----------
    x_m, y_m : ndarray
        Grid nodes. [m]
    base_m : ndarray (ny, nx)
        The terrain's own surface height. [m]
    times_s : ndarray (K,)
        When each state was recorded. [s]
    ruts_m : list of ndarray (ny, nx)
        The permanent rut z_p of each state on the grid (nearest node of the memory grid). [m]
    """

    x_m: np.ndarray
    y_m: np.ndarray
    base_m: np.ndarray
    times_s: np.ndarray
    ruts_m: list

    def state_at(self, t_s: float) -> int:
        """Index of the latest state at or before ``t_s``; -1 before the first (no rut yet)."""
        return int(np.searchsorted(self.times_s, t_s + 1e-9, side="right")) - 1

    def mesh(self, state: int) -> Mesh:
        rut = self.ruts_m[state] if state >= 0 else np.zeros_like(self.base_m)
        return surface_grid(self.x_m, self.y_m, self.base_m - rut, height_m=self.base_m - rut, rut_depth_m=rut)


def terrain_states(result: Result, terrain=None) -> TerrainStates:
    """The :class:`TerrainStates` of a run on ``terrain`` (a library terrain; None: z = 0)."""
    xy = np.asarray(result["chassis/position_m"], float)[:, :2]
    low, high = xy.min(axis=0) - TERRAIN_MARGIN_M, xy.max(axis=0) + TERRAIN_MARGIN_M
    cell = max(TERRAIN_CELL_M, float(np.max(high - low)) / TERRAIN_MAX_CELLS)
    x = np.arange(low[0], high[0] + 0.5 * cell, cell)
    y = np.arange(low[1], high[1] + 0.5 * cell, cell)
    gx, gy = np.meshgrid(x, y)
    if terrain is None:
        base = np.zeros_like(gx)
    elif hasattr(terrain, "heights"):
        base = np.asarray(terrain.heights(gx, gy), float)
    else:
        base = np.vectorize(terrain.height)(gx, gy).astype(float)
    memory = GroundMemory.of(result)
    times, ruts = [], []
    if memory is not None:
        snapshot_times = np.atleast_1d(np.asarray(result.channels.get("terrain/snapshot_time_s", []), float))
        for k, t_k in enumerate(snapshot_times):
            snapshot = GroundMemory.of(result, f"terrain/snapshot_{k}")  # its own grid: the part loaded by then
            if snapshot is not None:
                times.append(float(t_k))
                ruts.append(snapshot.sample(snapshot.permanent_sinkage_m, gx, gy))
        times.append(float(result["time_s"][-1]))
        ruts.append(memory.sample(memory.permanent_sinkage_m, gx, gy))
    return TerrainStates(x, y, base, np.array(times), ruts)


def export_vtk_scene(result: Result, out_dir: str | Path, params, terrain=None, every: int = 10) -> Path:
    """Write the 3-D scene of every ``every``-th sample to ``out_dir`` (see the module text) and
    return ``series.pvd``. Raises :class:`SceneError` for a result without the element poses."""
    check_channels(result)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(result["time_s"], float)
    shape = VehicleShape.of(params, int(np.shape(result["track_left/element_position_m"])[1]))
    ground = terrain_states(result, terrain)
    written_states: dict[int, str] = {}
    entries = []
    for frame, i in enumerate(range(0, len(t), max(1, int(every)))):
        vehicle, points = f"vehicle_{frame:04d}.vtp", f"contact_points_{frame:04d}.vtp"
        write_polydata(out / vehicle, vehicle_mesh(result, shape, i))
        write_polydata(out / points, contact_points_mesh(result, i))
        state = ground.state_at(t[i])
        if state not in written_states:
            written_states[state] = f"terrain_{len(written_states):02d}.vtp"
            write_polydata(out / written_states[state], ground.mesh(state))
        entries += [(t[i], 0, vehicle), (t[i], 1, points), (t[i], 2, written_states[state])]
    return write_collection(out / "series.pvd", entries)

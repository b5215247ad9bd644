"""Soil that remembers: the height field of permanent sinkage a run leaves (issue 17).

The elastic soil of the paper springs back once an element has passed. A soil with the
repetitive-loading parameters k_0, A_u (Wong, Theory of Ground Vehicles, 3rd ed. (2001),
Sec. 2.4.3; :func:`bunker_exudyn.physics.laws.memory_soil_pressure`) keeps what it was pressed to:
loading from the current state follows the Bekker (virgin) curve beyond the deepest sinkage z_u
it has seen, unloading and reloading follow the line p = p_u - k_u (z_u - z), so only p_u / k_u
springs back and the rut z_p = z_u - p_u / k_u stays.

The state is one number per node of a square grid over the working area: z_u [m], the deepest
soil sinkage (below the original surface) that the ground at the node has been loaded to, read
bilinearly between the nodes (:func:`~bunker_exudyn.params.surface.memory_max_sinkage`).
:func:`remember_contacts` raises it once per time step, after the step, from every belt point in
contact, over the point's footprint (the rectangle of ground it stands for: a flat point its
element's whole face, a grouser tip the grouser's length, times the strip width, in the
element's axes): each node under it takes the static soil sinkage of the point's face plane at the node, so the
field follows the tilt of each element and is continuous along the belt. A point in contact
carries its own z_u (as it carries its shear anchor), taken from the grid where its contact
begins; the law reads the grid only for points not in contact. Within a step the law uses z_u of
the step's start and loads along the virgin curve beyond it, so loading is exact within the step
and only the update of the state lags (by one step of sinkage growth, which the next step's
virgin branch then carries).

Approximations (measured in tests/unit/test_soil_memory.py and the closing note of issue 17):
* the grid samples the field: the rut's edges are resolved to one cell (default 2 cm); a
  grouser (1.5 cm long) marks the nodes it happens to cover, so its grooves alias on a coarser
  grid; between nodes the law interpolates bilinearly;
* outside the grid the soil is elastic (the law's memory lookup returns -1 there); a run reports
  whether any point in contact left the grid;
* the rut walls are not modelled: bulldozing and grouser traction act on the sinkage below the
  local deformed surface, dz - z_p.

Loading history per node (for the compaction assessment): the number of passes (contact
episodes separated by at least ``pass_gap_s`` without load) and the peak static pressure of each
of the first :data:`MAX_RECORDED_PASSES` passes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.params.surface import (
    MEM_ACTIVE, MEM_INV_CELL, MEM_X0, MEM_Y0, MEMORY_COLUMNS, NO_PLANES, point_max_sinkage,
    surface_point, with_memory)
from bunker_exudyn.physics import laws
from bunker_exudyn.physics.element_contact import (
    PT_FOOTPRINT_LENGTH, PT_FOOTPRINT_X, PT_K_RUBBER, PT_STRIP_WIDTH, PT_X, SOIL_A_U_UNLOADING, SOIL_K,
    SOIL_K0_UNLOADING, SOIL_N, soil_remembers)

#: Passes whose peak pressure is kept per node [-].
MAX_RECORDED_PASSES: int = 8
#: Default node spacing of the memory grid [m] (the belt's elements are 2.8 cm long, its two
#: transversal parts 7.5 cm wide).
DEFAULT_CELL_M: float = 0.02
#: Default side of the square grid, centred on the start position [m].
DEFAULT_EXTENT_M: float = 16.0
#: Default time without load that separates two passes over a node [s]: longer than a node
#: stays unloaded between two road wheels of a passing track (0.2 m at 0.1 m/s); a later run
#: on the same ground (``initial_state``) is always a new pass.
DEFAULT_PASS_GAP_S: float = 3.0
#: Bytes per node of the state (z_u, passes, last load time, peak pressures) [B].
BYTES_PER_NODE: int = 8 + 8 + 8 + 8 * MAX_RECORDED_PASSES


@compiled
def _footprint(passes, last_loaded, peak, surface, planes, point, x, y, z, frame, half_length, half_width, soil_row,
               k_rubber, time_s, pass_gap_s) -> None:
    """Raise z_u at the nodes under the footprint of one belt point: the plan rectangle of half
    sizes ``half_length`` (along the plan direction (frame[3], frame[4]) of the element's x axis)
    and ``half_width`` around the footprint centre (x, y, z) [m] on the point's face plane (unit
    normal frame[0:3], world, pointing up). At each node the soil sinkage is that of the face
    plane there (total sinkage = surface height at the node - face height at the node, split
    with the rubber by :func:`laws.series_split_with_memory` on the node's own z_u), so the field
    follows the tilt of every element and the belt's sinkage is continuous from element to
    element. The node's static pressure is booked in its pass history."""
    memory, grid = surface[8], surface[9]
    inv = memory[MEM_INV_CELL]
    ny, nx = grid.shape[0], grid.shape[1]
    n0, n1, n2, ex0, ex1 = frame[0], frame[1], frame[2], frame[3], frame[4]
    reach = math.hypot(half_length, half_width)
    i0 = int(math.floor((x - reach - memory[MEM_X0]) * inv))
    i1 = int(math.ceil((x + reach - memory[MEM_X0]) * inv))
    j0 = int(math.floor((y - reach - memory[MEM_Y0]) * inv))
    j1 = int(math.ceil((y + reach - memory[MEM_Y0]) * inv))
    for j in range(max(j0, 0), min(j1, ny - 1) + 1):
        for i in range(max(i0, 0), min(i1, nx - 1) + 1):
            xn = memory[MEM_X0] + i / inv
            yn = memory[MEM_Y0] + j / inv
            dx, dy = xn - x, yn - y
            along = dx * ex0 + dy * ex1
            across = -dx * ex1 + dy * ex0
            if abs(along) > half_length or abs(across) > half_width:
                continue
            face = z - (n0 * dx + n1 * dy) / n2  # the face plane above the node
            s = surface_point(surface, planes, point, xn, yn)[0] - face
            if not s > 0.0:
                continue
            dz, _, p, _ = laws.series_split_with_memory(s, grid[j, i], soil_row[SOIL_K], soil_row[SOIL_N], k_rubber, n2,
                                                         soil_row[SOIL_K0_UNLOADING], soil_row[SOIL_A_U_UNLOADING])
            if dz > grid[j, i]:
                grid[j, i] = dz
            if p > 0.0:
                if time_s - last_loaded[j, i] > pass_gap_s:
                    passes[j, i] += 1.0
                last_loaded[j, i] = time_s
                k = int(passes[j, i]) - 1
                if k >= peak.shape[0]:
                    k = peak.shape[0] - 1
                if k >= 0 and p > peak[k, j, i]:
                    peak[k, j, i] = p


@compiled
def remember_contacts(surface, planes, soils, world, rot, point_element, reals, in_contact, point_memory, time_s,
                      pass_gap_s, passes, last_loaded, peak, heights):
    """Once per step (after it), on a soil with memory: carry each point's z_u, raise the grid
    under the points in contact (their footprints, :func:`_footprint`), and set ``heights`` to
    the deformed surface under the points (the original surface minus the rut z_p) for the
    contact manager's contact and anchor rules.

    A point in contact keeps its own z_u (``point_memory``, read by the law in the next step):
    from the grid where its contact begins, then the deepest static soil sinkage it reaches. The
    law thus sees, under a point, exactly the state that point made (an interpolated grid
    value differs from it by more than the rebound p_u / k_u, 0.08 mm on the plastic sandy loam,
    and would switch the pressure off between steps: measured, Newton then failed).

    Parameters
    ----------
    surface : tuple
        The run's compiled surface tuple (:func:`bunker_exudyn.params.surface.with_memory`) with memory (its z_u grid is
        updated in place); ``planes``, ``soils``: as for the contact law.
    world : ndarray (n_points, 3)
        World positions of the points. [m]
    rot : ndarray (n_elements, 3, 3)
        Element rotations; ``point_element`` (n_points,) the element of each point.
    reals : ndarray
        The points' rows of the point table (rubber stiffness, footprint).
    in_contact : ndarray (n_points,) of bool
        Contact flags of the last step (the points' shear anchors).
    point_memory : ndarray (n_points,)
        The points' own z_u [m] (-1: none), updated.
    time_s, pass_gap_s : float
        Solver time [s] and the time without load that starts a new pass [s].
    passes, last_loaded, peak : ndarray
        The pass history (ny, nx), (ny, nx), (MAX_RECORDED_PASSES, ny, nx), updated.
    heights : ndarray (n_points,)
        In: the original surface height under each point; out: the deformed one. [m]

    Returns
    -------
    int
        Points in contact with a soil with memory that lay outside the grid (elastic there).
    """
    frame = np.empty(5)
    outside = 0
    n = world.shape[0]
    sinkage = np.zeros(n)  # static soil sinkage of the points in contact
    rows = np.empty(n, dtype=np.int64)  # soil row under each point
    for j in range(n):
        x, y = world[j, 0], world[j, 1]
        rows[j] = surface_point(surface, planes, j, x, y)[3]
        own = point_memory[j]
        point_memory[j] = -1.0
        s = heights[j] - world[j, 2]
        soil_row = soils[rows[j]]
        if not (s > 0.0 and soil_remembers(soil_row)):
            continue
        z_u = point_max_sinkage(surface, own, in_contact[j], x, y)
        if z_u < 0.0:
            outside += 1
            continue
        e = point_element[j]
        dz = laws.series_split_with_memory(s, z_u, soil_row[SOIL_K], soil_row[SOIL_N], reals[j, PT_K_RUBBER], rot[e, 2, 2],
                                           soil_row[SOIL_K0_UNLOADING], soil_row[SOIL_A_U_UNLOADING])[0]
        if dz > 0.0:  # in contact: its own state goes on
            point_memory[j] = dz if dz > z_u else z_u
            sinkage[j] = dz
    for j in range(n):
        if not sinkage[j] > 0.0:
            continue
        soil_row = soils[rows[j]]
        e = point_element[j]
        # the footprint's centre: on the face, shifted along the element x from the point
        shift = reals[j, PT_FOOTPRINT_X] - reals[j, PT_X]
        cx, cy, cz = (world[j, 0] + shift * rot[e, 0, 0], world[j, 1] + shift * rot[e, 1, 0],
                      world[j, 2] + shift * rot[e, 2, 0])
        ex0, ex1 = rot[e, 0, 0], rot[e, 1, 0]
        norm = math.hypot(ex0, ex1)
        ex0, ex1 = (ex0 / norm, ex1 / norm) if norm > 0.0 else (1.0, 0.0)
        frame[0], frame[1], frame[2], frame[3], frame[4] = rot[e, 0, 2], rot[e, 1, 2], rot[e, 2, 2], ex0, ex1
        if not frame[2] > laws.COS_THETA_MIN:
            continue  # a face turned away from the ground presses nothing
        _footprint(passes, last_loaded, peak, surface, planes, j, cx, cy, cz, frame,
                   0.5 * reals[j, PT_FOOTPRINT_LENGTH] * norm, 0.5 * reals[j, PT_STRIP_WIDTH], soil_row,
                   reals[j, PT_K_RUBBER], time_s, pass_gap_s)
    for j in range(n):  # the deformed surface under every point: its new own state, else the grid's
        soil_row = soils[rows[j]]
        if not soil_remembers(soil_row):
            continue
        z_u = point_max_sinkage(surface, point_memory[j], True, world[j, 0], world[j, 1])
        if z_u > 0.0:
            heights[j] -= laws.permanent_sinkage(z_u, soil_row[SOIL_K], soil_row[SOIL_N], soil_row[SOIL_K0_UNLOADING],
                                                 soil_row[SOIL_A_U_UNLOADING])
    return outside


@compiled
def _node_ruts(surface, planes, soils, x_m, y_m, max_sinkage_m, height_m, permanent_m):
    """The original surface height [m] and the rut z_p [m] of every node (x_m[i], y_m[j]) with
    deepest sinkage ``max_sinkage_m`` (ny, nx), into ``height_m`` and ``permanent_m``
    (``planes``: a PLANES surface's row of node j nx + i; read by that kind only)."""
    nx = x_m.shape[0]
    for j in range(y_m.shape[0]):
        for i in range(nx):
            height, _, _, soil = surface_point(surface, planes, j * nx + i, x_m[i], y_m[j])
            soil_row = soils[soil]
            height_m[j, i] = height
            if max_sinkage_m[j, i] > 0.0:
                permanent_m[j, i] = laws.permanent_sinkage(max_sinkage_m[j, i], soil_row[SOIL_K], soil_row[SOIL_N],
                                                           soil_row[SOIL_K0_UNLOADING], soil_row[SOIL_A_U_UNLOADING])


@dataclass(frozen=True)
class MemorySettings:
    """How a run keeps the ground's memory (run options; lengths [m], times [s]).

    Attributes
    ----------
    enabled : bool
        False: every soil is elastic, even one with unloading parameters.
    cell_m : float
        Node spacing of the grid. [m]
    extent_m : float
        Side of the square grid, centred on the start position. [m]
    pass_gap_s : float
        Time without load that separates two passes over a node. [s]
    initial_state : str or None
        A result file (``result.h5`` of an earlier run on the same terrain) whose ``terrain/*``
        maps the ground starts from (multi-pass); None: virgin ground.
    snapshot_times_s : tuple of float
        Result times (0 = end of settling) at which the maps are also kept, besides the end. [s]
    """

    enabled: bool = True
    cell_m: float = DEFAULT_CELL_M
    extent_m: float = DEFAULT_EXTENT_M
    pass_gap_s: float = DEFAULT_PASS_GAP_S
    initial_state: str | None = None
    snapshot_times_s: tuple[float, ...] = ()


@dataclass
class SoilMemory:
    """The memory grid of one run: nodes at x0 + i cell, y0 + j cell (i < nx, j < ny), world frame.

    Attributes
    ----------
    x0_m, y0_m, cell_m : float
        Grid origin and node spacing. [m]
    max_sinkage_m : ndarray (ny, nx)
        z_u per node. [m]
    passes : ndarray (ny, nx)
        Passes over each node (float, whole numbers). [-]
    last_loaded_s : ndarray (ny, nx)
        Solver time the node last carried load (-inf: never). [s]
    peak_pressure_Pa : ndarray (MAX_RECORDED_PASSES, ny, nx)
        Peak static pressure of each pass (the last row collects passes beyond). [Pa]
    pass_gap_s : float
        Time without load that starts a new pass. [s]
    outside_points : int
        Point-steps in contact with a remembering soil outside the grid (elastic there). [-]
    """

    x0_m: float
    y0_m: float
    cell_m: float
    max_sinkage_m: np.ndarray
    passes: np.ndarray
    last_loaded_s: np.ndarray
    peak_pressure_Pa: np.ndarray
    pass_gap_s: float = DEFAULT_PASS_GAP_S
    outside_points: int = 0
    #: solver times [s] still to snapshot (ascending), and the snapshots taken: (time [s], maps)
    snapshot_due_s: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)

    @classmethod
    def blank(cls, x0_m: float, y0_m: float, cell_m: float, nx: int, ny: int,
              pass_gap_s: float = DEFAULT_PASS_GAP_S) -> "SoilMemory":
        """Virgin ground on an nx x ny node grid from (x0, y0) with spacing ``cell_m``. [m]"""
        if not (cell_m > 0.0 and nx >= 2 and ny >= 2):
            raise ValueError(f"SoilMemory: need cell_m > 0 and at least 2 x 2 nodes (got {cell_m}, {nx} x {ny})")
        return cls(float(x0_m), float(y0_m), float(cell_m), np.zeros((ny, nx)), np.zeros((ny, nx)),
                   np.full((ny, nx), -np.inf), np.zeros((MAX_RECORDED_PASSES, ny, nx)), float(pass_gap_s))

    @staticmethod
    def square(x_m: float, y_m: float, extent_m: float, cell_m: float,
               lattice_m: tuple[float, float] | None = None) -> tuple[float, float, int]:
        """(x0, y0, n) of a square grid of side at least ``extent_m`` centred on (x, y), nodes
        every ``cell_m``; with ``lattice_m`` = (x, y) of a node of another grid, the origin is moved
        onto that grid's nodes (and n grows by one to keep the square covered). [m]"""
        n = int(math.ceil(extent_m / cell_m)) + 1
        x0, y0 = x_m - 0.5 * (n - 1) * cell_m, y_m - 0.5 * (n - 1) * cell_m
        if lattice_m is None:
            return x0, y0, n
        lx, ly = lattice_m
        return lx + math.floor((x0 - lx) / cell_m) * cell_m, ly + math.floor((y0 - ly) / cell_m) * cell_m, n + 1

    @staticmethod
    def bytes_for(nodes: int) -> float:
        """Memory the state of a grid of ``nodes`` nodes needs [B] (the budget check before allocating)."""
        return float(nodes * BYTES_PER_NODE)

    @property
    def shape(self) -> tuple[int, int]:
        return self.max_sinkage_m.shape

    @property
    def x_m(self) -> np.ndarray:
        return self.x0_m + self.cell_m * np.arange(self.shape[1])

    @property
    def y_m(self) -> np.ndarray:
        return self.y0_m + self.cell_m * np.arange(self.shape[0])

    def row(self) -> np.ndarray:
        """The surface's memory row (:data:`~bunker_exudyn.params.surface.MEMORY_COLUMNS`)."""
        memory = np.zeros(MEMORY_COLUMNS)
        memory[MEM_ACTIVE], memory[MEM_X0], memory[MEM_Y0], memory[MEM_INV_CELL] = 1.0, self.x0_m, self.y0_m, \
            1.0 / self.cell_m
        return memory

    def surface(self, base_surface):
        """``base_surface`` (a terrain's compiled surface) carrying this memory (shared arrays)."""
        return with_memory(base_surface, self.row(), self.max_sinkage_m)

    def remember(self, surface, planes, soils, world, rot, point_element, reals, state, time_s: float,
                 heights: np.ndarray) -> None:
        """:func:`remember_contacts` on this memory (``surface`` from :meth:`surface`; ``state`` the
        points' :class:`~bunker_exudyn.physics.element_contact.PointState`)."""
        self.outside_points += int(remember_contacts(surface, planes, soils, world, rot, point_element, reals,
                                                     state.in_contact, state.max_sinkage_m, float(time_s),
                                                     self.pass_gap_s, self.passes, self.last_loaded_s,
                                                     self.peak_pressure_Pa, heights))

    def snapshot_if_due(self, time_s: float, surface, soils, node_planes=None) -> None:
        """Keep the maps (:meth:`maps`) if the solver time ``time_s`` [s] reached the next
        snapshot time (the state at the start of the step at or after it)."""
        while self.snapshot_due_s and time_s >= self.snapshot_due_s[0] - 1e-12:
            self.snapshots.append((float(time_s), self.maps(surface, soils, node_planes)))
            self.snapshot_due_s.pop(0)

    def snapshot_channels(self, settle_s: float) -> dict[str, np.ndarray]:
        """The snapshots as result channels: ``terrain/snapshot_time_s`` (result time of the state
        kept) and per snapshot k ``terrain/snapshot_<k>/...`` with the names of :meth:`maps`."""
        if not self.snapshots:
            return {}
        out = {"terrain/snapshot_time_s": np.array([t - settle_s for t, _ in self.snapshots])}
        for k, (_, maps) in enumerate(self.snapshots):
            out.update({name.replace("terrain/", f"terrain/snapshot_{k}/"): value for name, value in maps.items()})
        return out

    def touched(self) -> tuple[slice, slice]:
        """Index ranges (rows, columns) of the nodes ever loaded, one node of margin; empty
        slices for virgin ground."""
        rows, cols = np.nonzero(self.max_sinkage_m > 0.0)
        if rows.size == 0:
            return slice(0, 0), slice(0, 0)
        return (slice(max(rows.min() - 1, 0), min(rows.max() + 2, self.shape[0])),
                slice(max(cols.min() - 1, 0), min(cols.max() + 2, self.shape[1])))

    def maps(self, surface, soils, node_planes=None) -> dict[str, np.ndarray]:
        """Result channels of the loaded part of the grid (``surface``: the run's surface with
        memory, for the original height and the soil of every node; ``soils`` its soil table;
        ``node_planes(x, y)``: the PLANES rows at node positions, for a terrain without a
        compiled surface): axes, z_u, the rut z_p, the deformed surface height, passes and peak
        pressures."""
        rows, cols = self.touched()
        x, y = self.x_m[cols], self.y_m[rows]
        z_u = np.ascontiguousarray(self.max_sinkage_m[rows, cols])
        original, z_p = np.zeros(z_u.shape), np.zeros(z_u.shape)
        planes = NO_PLANES
        if node_planes is not None and z_u.size:
            gx, gy = np.meshgrid(x, y)
            planes = np.ascontiguousarray(node_planes(gx.ravel(), gy.ravel()))
        _node_ruts(surface, planes, soils, x, y, z_u, original, z_p)
        return {"terrain/x_m": x, "terrain/y_m": y, "terrain/max_soil_sinkage_m": z_u.copy(),
                "terrain/permanent_sinkage_m": z_p, "terrain/height_m": original - z_p,
                "terrain/passes": self.passes[rows, cols].copy(),
                "terrain/peak_pressure_per_pass_Pa": self.peak_pressure_Pa[:, rows, cols].copy()}

    @staticmethod
    def placed_maps(channels: dict, x0_m: float, y0_m: float, cell_m: float, nx: int, ny: int,
                    origin: str) -> tuple | None:
        """The ``terrain/*`` channels of an earlier run (:meth:`maps`) checked against a grid of
        nx x ny nodes from (x0, y0) every ``cell_m`` [m], without allocating it: (rows, columns,
        z_u, passes, peak pressures), or None for maps without nodes. Their nodes must lie on the
        grid's nodes (same spacing, origin on the same lattice) and inside it; ValueError (one
        line, naming ``origin``) otherwise."""
        x, y = np.asarray(channels["terrain/x_m"], float), np.asarray(channels["terrain/y_m"], float)
        z_u = np.asarray(channels["terrain/max_soil_sinkage_m"], float)
        if x.size == 0 or y.size == 0:
            return None
        if z_u.shape != (y.size, x.size) or not (np.all(np.isfinite(z_u)) and np.all(z_u >= 0.0)):
            raise ValueError(f"{origin}: terrain/max_soil_sinkage_m must be finite sinkages >= 0 m on the "
                             f"{y.size} x {x.size} nodes of terrain/y_m, terrain/x_m")
        passes = np.asarray(channels.get("terrain/passes", np.zeros_like(z_u)), float)
        peak = np.asarray(channels.get("terrain/peak_pressure_per_pass_Pa",
                                       np.zeros((MAX_RECORDED_PASSES,) + z_u.shape)), float)
        if passes.shape != z_u.shape or peak.shape != (MAX_RECORDED_PASSES,) + z_u.shape:
            raise ValueError(f"{origin}: terrain/passes and terrain/peak_pressure_per_pass_Pa do not match "
                             f"terrain/max_soil_sinkage_m")
        i, j = (x - x0_m) / cell_m, (y - y0_m) / cell_m
        if not (np.allclose(i, np.round(i), atol=1e-6) and np.allclose(j, np.round(j), atol=1e-6)):
            raise ValueError(f"{origin}: its terrain grid is not on the nodes of this run's grid "
                             f"(cell {cell_m:g} m from ({x0_m:g}, {y0_m:g}) m)")
        i, j = np.round(i).astype(int), np.round(j).astype(int)
        if i[0] < 0 or j[0] < 0 or i[-1] >= nx or j[-1] >= ny:
            raise ValueError(f"{origin}: its terrain grid reaches beyond this run's grid ({x0_m:g} .. "
                             f"{x0_m + (nx - 1) * cell_m:g} m x {y0_m:g} .. {y0_m + (ny - 1) * cell_m:g} m); "
                             f"start nearer to it or make the memory grid larger")
        return slice(j[0], j[-1] + 1), slice(i[0], i[-1] + 1), z_u, passes, peak

    def load_maps(self, channels: dict, origin: str) -> None:
        """Continue from the ``terrain/*`` channels of an earlier run (:meth:`placed_maps`). The
        pass count continues; the load times start afresh (the new run is a new pass)."""
        placed = self.placed_maps(channels, self.x0_m, self.y0_m, self.cell_m, self.shape[1], self.shape[0], origin)
        if placed is None:
            return
        rows, cols, z_u, passes, peak = placed
        self.max_sinkage_m[rows, cols] = z_u
        self.passes[rows, cols] = passes
        self.peak_pressure_Pa[:, rows, cols] = peak


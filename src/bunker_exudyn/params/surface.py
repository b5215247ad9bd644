"""Surface elevation of the terrains, compiled: one definition per terrain kind (paper Sec. 2.5).

Every terrain of :mod:`.terrain` describes its surface as a ``Surface`` tuple of numbers and
arrays; :func:`surface_point` evaluates the height, the slope and the soil row at a point. The
terrain classes' ``height``/``gradient``/``soil_at`` methods and the contact kernels inside the
implicit solve (:mod:`bunker_exudyn.physics.element_contact`) call this same function.

Kinds
-----
``FLAT``      z = h (params[0] = h).
``INCLINED``  z = h + s_x x + s_y y (params[0:3] = h, s_x, s_y).
``STEP``      z = H 0.5 (tanh(a (x - x_e)) + 1) (params[0:3] = H, x_e, a), the paper's Fig. 21 step.
``GRID``      C1 bicubic Hermite patches on a rectangular grid (coefficients from
              :func:`.terrain.hermite_coefficients`), clamped outside; one soil row per cell and
              ``params[0]`` = the soil row outside the grid.
``PLANES``    a tangent plane per contact point, refreshed once per time step from a terrain that
              has no compiled form (:class:`.terrain.AnalyticTerrain`, a Python function); see
              :func:`plane_rows`. Within a step the surface under a point is then its tangent
              plane at the point's position at the start of the step: the error is
              0.5 |z''| d^2 for a point that moved d since (0.5 mm per ms at 0.5 m/s), measured in
              tests/unit/test_terrain.py.

A ``Surface`` is ``(kind, params, x_m, y_m, inv_dx, inv_dy, coefficients, cell_soil, memory,
max_sinkage_m)``: kind (int), params (8 floats), the grid axes and inverse cell widths (1-element
dummies for the analytic kinds), coefficients (cells, 16) with cell k = j (nx - 1) + i and entry
4 a + b the factor of s^a t^b, the soil row of each cell (int64), and the soil's memory: its
:data:`MEMORY_COLUMNS` floats (``memory[MEM_ACTIVE] = 0``: no memory) and the deepest soil sinkage
z_u reached at each node of its grid (ny, nx) [m] (:mod:`bunker_exudyn.physics.soil_memory`
updates it once per step; :func:`memory_max_sinkage` reads it). A terrain's own surface has no
memory; a run puts a fresh one in with :func:`with_memory`, so runs never share it.
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.jit import compiled

FLAT, INCLINED, STEP, GRID, PLANES = 0, 1, 2, 3, 4
#: |u| beyond which tanh(u) rounds to +-1 in double precision (1 - tanh(20) ~ 8e-18).
TANH_SATURATION: float = 20.0
#: Columns of a PLANES row: (x0, y0, z0, dz/dx, dz/dy, soil row).
PLANE_COLUMNS: int = 6

#: Placeholder ``planes`` argument of :func:`surface_point` for the kinds other than PLANES.
NO_PLANES = np.zeros((1, PLANE_COLUMNS))
_DUMMY_AXIS = np.zeros(1)
_DUMMY_COEFFICIENTS = np.zeros((1, 16))
_DUMMY_CELLS = np.zeros(1, dtype=np.int64)
#: Entries of a surface's memory row: active flag, grid origin x, y [m], 1 / cell size [1/m].
MEM_ACTIVE, MEM_X0, MEM_Y0, MEM_INV_CELL = range(4)
MEMORY_COLUMNS: int = 8
_NO_MEMORY = np.zeros(MEMORY_COLUMNS)
_NO_MEMORY_GRID = np.zeros((1, 1))


def analytic_surface(kind: int, *params: float):
    """The ``Surface`` of an analytic kind (FLAT, INCLINED, STEP or PLANES) from its
    parameters (see the kinds above; PLANES takes none)."""
    values = np.zeros(8)
    values[:len(params)] = params
    return (int(kind), values, _DUMMY_AXIS, _DUMMY_AXIS, _DUMMY_AXIS, _DUMMY_AXIS, _DUMMY_COEFFICIENTS,
            _DUMMY_CELLS, _NO_MEMORY, _NO_MEMORY_GRID)


def grid_surface(x_m: np.ndarray, y_m: np.ndarray, coefficients: np.ndarray, cell_soil: np.ndarray,
                 outside_soil: int):
    """The ``Surface`` of a Hermite grid: axes [m], coefficients (ny-1, nx-1, 4, 4) [m],
    soil row per cell (ny-1, nx-1) and outside the grid."""
    # writable copies: numba types a read-only array (the terrain's checked axes and soil index)
    # apart from a writable one, so read-only arrays here would compile every kernel that takes a
    # surface a second time (about 35 s on a first field run) instead of reusing the flat
    # terrains' signature
    x, y = np.array(x_m, dtype=float, order="C"), np.array(y_m, dtype=float, order="C")
    params = np.zeros(8)
    params[0] = outside_soil
    return (GRID, params, x, y, 1.0 / np.diff(x), 1.0 / np.diff(y),
            np.array(coefficients, dtype=float, order="C").reshape(-1, 16),
            np.array(cell_soil, dtype=np.int64, order="C").ravel(), _NO_MEMORY, _NO_MEMORY_GRID)


def with_memory(surface, memory_row: np.ndarray, max_sinkage_m: np.ndarray):
    """``surface`` with the soil memory ``memory_row`` (:data:`MEMORY_COLUMNS` floats) and its node
    grid of z_u (ny, nx) [m]; the arrays are shared (updated in place), not copied."""
    return surface[:8] + (np.ascontiguousarray(memory_row, dtype=float),
                          np.ascontiguousarray(max_sinkage_m, dtype=float))


@compiled
def memory_max_sinkage(surface, x_m: float, y_m: float) -> float:
    """The deepest soil sinkage z_u the soil at (x, y) has been loaded to [m], bilinear between the
    nodes of the surface's memory grid; -1 where the surface has no memory or (x, y) lies outside
    its grid (the soil is elastic there)."""
    memory, grid = surface[8], surface[9]
    if memory[MEM_ACTIVE] == 0.0:
        return -1.0
    u = (x_m - memory[MEM_X0]) * memory[MEM_INV_CELL]
    v = (y_m - memory[MEM_Y0]) * memory[MEM_INV_CELL]
    nx, ny = grid.shape[1], grid.shape[0]
    if not (0.0 <= u <= nx - 1.0 and 0.0 <= v <= ny - 1.0):  # also NaN
        return -1.0
    i, j = int(u), int(v)
    if i > nx - 2:
        i = nx - 2
    if j > ny - 2:
        j = ny - 2
    fu, fv = u - i, v - j
    return ((1.0 - fv) * ((1.0 - fu) * grid[j, i] + fu * grid[j, i + 1])
            + fv * ((1.0 - fu) * grid[j + 1, i] + fu * grid[j + 1, i + 1]))


@compiled
def point_max_sinkage(surface, own_m: float, carried: bool, x_m: float, y_m: float) -> float:
    """z_u under a belt point at (x, y) [m]: the point's own ``own_m`` where it carries one
    (``carried``, and >= 0: a point in contact keeps the state it made), else the grid's
    (:func:`memory_max_sinkage`; -1 where there is no memory)."""
    return own_m if carried and own_m >= 0.0 else memory_max_sinkage(surface, x_m, y_m)


@compiled
def axis_cell(axis: np.ndarray, inv_width: np.ndarray, value: float) -> tuple[int, float, bool]:
    """Cell of ``value`` on a strictly increasing axis, clamped to the edge cells outside.

    Returns (cell index, local coordinate in [0, 1] (0 or 1 when clamped), inside the axis
    range). A value on an interior node belongs to the cell above it; NaN gives the last cell
    and a NaN coordinate.
    """
    if value < axis[0]:
        return 0, 0.0, False
    last = inv_width.shape[0] - 1
    if value >= axis[-1]:
        return last, 1.0, value == axis[-1]
    i = np.searchsorted(axis, value, side="right") - 1
    if i > last:
        i = last
    return i, (value - axis[i]) * inv_width[i], True


@compiled
def _cubic(c: np.ndarray, k: int, t: float) -> float:
    """c[k] + c[k+1] t + c[k+2] t^2 + c[k+3] t^3 (Horner)."""
    return ((c[k + 3] * t + c[k + 2]) * t + c[k + 1]) * t + c[k]


@compiled
def _cubic_slope(c: np.ndarray, k: int, t: float) -> float:
    """d/dt of :func:`_cubic`: c[k+1] + 2 c[k+2] t + 3 c[k+3] t^2."""
    return c[k + 1] + (2.0 * c[k + 2] + 3.0 * c[k + 3] * t) * t


@compiled
def surface_point(surface, planes: np.ndarray, point: int, x_m: float, y_m: float) -> tuple[float, float, float, int]:
    """Height [m], slope (dz/dx, dz/dy) [-] and soil row [-] of ``surface`` at (x, y).

    ``planes`` (rows of :data:`PLANE_COLUMNS`) and ``point`` (the row of this point) are read
    only by the PLANES kind.
    """
    kind, params = surface[0], surface[1]
    if kind == FLAT:
        return params[0], 0.0, 0.0, 0
    if kind == INCLINED:
        return params[0] + params[1] * x_m + params[2] * y_m, params[1], params[2], 0
    if kind == STEP:
        u = params[2] * (x_m - params[1])
        z = params[0] * 0.5 * (math.tanh(u) + 1.0)
        if abs(u) >= TANH_SATURATION:  # the height is constant in double precision there
            return z, 0.0, 0.0, 0
        e = math.exp(-2.0 * abs(u))  # sech^2(u) = 4 e^-2|u| / (1 + e^-2|u|)^2 cannot overflow
        return z, 2.0 * params[0] * params[2] * e / (1.0 + e) ** 2, 0.0, 0
    if kind == GRID:
        x_axis, y_axis, inv_dx, inv_dy, coefficients = surface[2], surface[3], surface[4], surface[5], surface[6]
        i, s, inside_x = axis_cell(x_axis, inv_dx, x_m)
        j, t, inside_y = axis_cell(y_axis, inv_dy, y_m)
        cell = j * inv_dx.shape[0] + i
        c = coefficients[cell]
        z = (((_cubic(c, 12, t) * s + _cubic(c, 8, t)) * s + _cubic(c, 4, t)) * s + _cubic(c, 0, t))
        # z = sum_a q_a(t) s^a with q_a(t) = sum_b c[4a + b] t^b; 0 slope along a clamped direction
        dz_ds = _cubic(c, 4, t) + (2.0 * _cubic(c, 8, t) + 3.0 * _cubic(c, 12, t) * s) * s
        dz_dt = (((_cubic_slope(c, 12, t) * s + _cubic_slope(c, 8, t)) * s + _cubic_slope(c, 4, t)) * s
                 + _cubic_slope(c, 0, t))
        soil = surface[7][cell] if inside_x and inside_y else int(params[0])
        return (z, dz_ds * inv_dx[i] if inside_x else 0.0, dz_dt * inv_dy[j] if inside_y else 0.0, soil)
    # PLANES: the point's tangent plane
    row = planes[point]
    return (row[2] + row[3] * (x_m - row[0]) + row[4] * (y_m - row[1]), row[3], row[4], int(row[5]))


@compiled
def surface_heights_array(surface, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """Heights [m] of ``surface`` at the points (x, y) (1-D arrays of one length; not PLANES)."""
    out = np.empty(x_m.shape[0])
    for k in range(x_m.shape[0]):
        out[k] = surface_point(surface, NO_PLANES, 0, x_m[k], y_m[k])[0]
    return out




@compiled
def surface_gradients_array(surface, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """Slopes (dz/dx, dz/dy) (n, 2) [-] of ``surface`` at the points (x, y) (not PLANES)."""
    out = np.empty((x_m.shape[0], 2))
    for k in range(x_m.shape[0]):
        _, gx, gy, _ = surface_point(surface, NO_PLANES, 0, x_m[k], y_m[k])
        out[k, 0], out[k, 1] = gx, gy
    return out


def plane_rows(terrain, x_m: np.ndarray, y_m: np.ndarray, soil_row) -> np.ndarray:
    """PLANES rows (x0, y0, z0, dz/dx, dz/dy, soil row) of a terrain without a compiled surface
    at the points (x, y) [m], by its Python ``height``/``gradient`` (``soil_row(x, y)`` gives the
    row of the soil there)."""
    rows = np.empty((len(x_m), PLANE_COLUMNS))
    for k, (x, y) in enumerate(zip(np.asarray(x_m, float).tolist(), np.asarray(y_m, float).tolist())):
        gx, gy = terrain.gradient(x, y)
        rows[k] = (x, y, terrain.height(x, y), gx, gy, soil_row(x, y))
    return rows

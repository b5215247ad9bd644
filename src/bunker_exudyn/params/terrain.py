"""Terrain library: surface elevation and soil per location (paper Sec. 2.5).

A terrain answers, for a world point (x, y), the surface height z, its gradient and the soil found
there. The contact code (:mod:`bunker_exudyn.physics.element_contact`) calls, per contact point
and per evaluation, in plain Python floats:

* ``height(x_m, y_m) -> float``: surface height z [m];
* ``gradient(x_m, y_m) -> (dz/dx, dz/dy)`` [-];
* ``soil_at(x_m, y_m) -> Soil``;
* and reads ``is_uniform`` (one soil everywhere) and ``name``.

These calls are the hot path (thousands per time step), so the simple terrains use the math
module only and the grid precomputes its patch coefficients at construction.

World frame: ROS REP 103, z up, x forward (the vehicle's initial heading), y left. Penetration is
measured vertically (sinkage = surface height - point height) and the normal force acts along the
element normal, as in the authors' model (docs/authors_model.md §7); a steep face such as the edge of
:class:`StepTerrain` is therefore felt as a large vertical penetration of the points that pass it.

Terrains
--------
:class:`FlatTerrain`       horizontal plane z = h.
:class:`InclinedPlane`     plane z = h + tan(alpha) x + tan(beta) y (slope and side slope).
:class:`StepTerrain`       the paper's Fig. 21 step, z = H 0.5 (tanh(a (x - x_e)) + 1).
:class:`AnalyticTerrain`   a user elevation function (gradient given or by central differences).
:class:`GridTerrain`       gridded elevation map, C1 bicubic Hermite patches, soil per cell.

Terrain files: :mod:`bunker_exudyn.params.terrain_files` (:func:`~bunker_exudyn.params.terrain_files.load_terrain`).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bunker_exudyn.params import surface as surf
from bunker_exudyn.params.soils import Soil
from bunker_exudyn.schema import InputError, Range, checked_number, over_memory_budget



__all__ = ["TerrainError", "DEFAULT_FD_STEP_M", "FlatTerrain", "InclinedPlane", "StepTerrain", "AnalyticTerrain",
           "GridTerrain", "node_slopes", "hermite_coefficients", "surface_heights"]

#: Step of the central differences of :class:`AnalyticTerrain` [m]: near the optimum
#: eps^(1/3) ~ 6e-6 for surfaces varying on the metre scale (truncation error ~ h^2 f''' / 6,
#: round-off ~ eps |f| / h, both ~ 1e-11 relative).
DEFAULT_FD_STEP_M: float = 1e-5

#: Largest accepted |surface height| of a terrain [m] (10 km: a larger value is a unit error,
#: and it keeps the slopes of a grid well inside the float range).
MAX_ABS_HEIGHT_M: float = 1e4

#: Largest accepted |coordinate| of a grid node [m] (10 000 km; keeps products of spacings finite).
MAX_ABS_COORDINATE_M: float = 1e7

#: Smallest accepted node spacing of a grid [m] (1 micrometre; with MAX_ABS_HEIGHT_M it bounds
#: the slopes and twists of the interpolant, which divide by the spacing).
MIN_GRID_SPACING_M: float = 1e-6

#: Hermite basis: row a holds the weights of (p(0), p(1), p'(0), p'(1)) in the s^a coefficient.
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, 0.0, 1.0, 0.0],
                     [-3.0, 3.0, -2.0, -1.0],
                     [2.0, -2.0, 1.0, 1.0]])

#: Numeric key -> (check, allowed range); shared by the classes and the file loader.
_NUMBER_RULES: dict[str, Range] = {
    "height_m": Range(-MAX_ABS_HEIGHT_M, MAX_ABS_HEIGHT_M, unit="m"),
    "longitudinal_slope_deg": Range(-90.0, 90.0, lo_open=True, hi_open=True, unit="deg"),
    "side_slope_deg": Range(-90.0, 90.0, lo_open=True, hi_open=True, unit="deg"),
    "edge_x_m": Range(unit="m"),
    # bounded so that the largest slope H a / 2 stays far inside the float range
    "sharpness_per_m": Range(0.0, 1e15, lo_open=True, unit="1/m"),
    "fd_step_m": Range(0.0, None, lo_open=True, unit="m"),
}


class TerrainError(InputError):
    """Invalid or missing terrain definition (one-line message naming file and key)."""


def terrain_error(origin: str, key: str | None, message: str) -> TerrainError:
    """One-line :class:`TerrainError` ``"<origin>: key '<key>': <message>"``."""
    prefix = origin if key is None else f"{origin}: key '{key}'"
    return TerrainError(f"{prefix}: {message}".replace("\n", " "))


def check_terrain_number(value: Any, key: str, origin: str) -> float:
    """A finite float obeying ``_NUMBER_RULES[key]``.

    Parameters
    ----------
    value : Any
        Raw value (int or float, not bool). [unit of the key]
    key : str
        Key naming the rule. [-]
    origin : str
        File or object named in messages. [-]

    Returns
    -------
    float
        The value. [unit of the key]
    """
    try:
        return checked_number(value, _NUMBER_RULES[key])
    except ValueError as exc:
        raise terrain_error(origin, key, str(exc)) from None


def _validate_fields(terrain: Any) -> None:
    """Check the soil and coerce the numeric fields of a terrain dataclass (in place).

    Parameters
    ----------
    terrain : dataclass instance
        A terrain with a ``soil`` field, a ``name`` and numeric fields named in
        ``_NUMBER_RULES``. [-]
    """
    origin = f"{type(terrain).__name__}({terrain.name!r})"
    if not isinstance(terrain.soil, Soil):
        raise terrain_error(origin, "soil", f"must be a Soil, got {type(terrain.soil).__name__}")
    for key in number_fields(type(terrain)):
        object.__setattr__(terrain, key, check_terrain_number(getattr(terrain, key), key, origin))


def number_fields(cls: type) -> tuple[str, ...]:
    """Names of the numeric (rule-checked) dataclass fields of ``cls``. [-]"""
    return tuple(f.name for f in dataclasses.fields(cls) if f.init and f.name in _NUMBER_RULES)


class _UniformSoil:
    """Mixin of the analytic terrain dataclasses: one soil (field ``soil``) everywhere.

    Its ``__post_init__`` (run by the dataclass ``__init__``) validates the soil and the numeric
    fields; subclasses that precompute values extend it.
    """

    def __post_init__(self) -> None:
        _validate_fields(self)
        object.__setattr__(self, "surface", self._surface())

    def _surface(self):
        """The compiled :data:`~.surface.Surface` of this terrain (None: no compiled form)."""
        return None

    def soil_at(self, x_m: float, y_m: float) -> Soil:
        """Soil at (x, y): the terrain's only soil."""
        return self.soil  # type: ignore[attr-defined]

    def soils_by_row(self) -> tuple[Soil, ...]:
        """The soils of the rows :func:`~.surface.surface_point` returns (row 0: the only soil)."""
        return (self.soil,)  # type: ignore[attr-defined]

    @property
    def is_uniform(self) -> bool:
        """True: one soil everywhere."""
        return True


class _CompiledSurface:
    """Mixin of the terrains with a compiled surface (attribute ``surface``, a
    :data:`~.surface.Surface`): height, slope and vectorised heights all evaluate
    :func:`~.surface.surface_point`, the function the contact kernels call."""

    def height(self, x_m: float, y_m: float) -> float:
        """Surface height at (x, y). [m]"""
        return surf.surface_point(self.surface, surf.NO_PLANES, 0, float(x_m), float(y_m))[0]

    def gradient(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Surface slope (dz/dx, dz/dy) at (x, y). [-]"""
        _, gx, gy, _ = surf.surface_point(self.surface, surf.NO_PLANES, 0, float(x_m), float(y_m))
        return (gx, gy)

    def heights(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """Surface heights at the points (x, y) (arrays that broadcast). [m]"""
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        flat = surf.surface_heights_array(self.surface, np.ascontiguousarray(x.ravel()),
                                          np.ascontiguousarray(y.ravel()))
        return flat.reshape(x.shape)

    def gradients(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """Surface slopes (dz/dx, dz/dy) at the points (x, y) (arrays that broadcast), shape
        (..., 2). [-]"""
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        flat = surf.surface_gradients_array(self.surface, np.ascontiguousarray(x.ravel()),
                                            np.ascontiguousarray(y.ravel()))
        return flat.reshape(x.shape + (2,))


@dataclass(frozen=True)
class FlatTerrain(_CompiledSurface, _UniformSoil):
    """Horizontal plane z = height_m with one soil everywhere.

    Attributes
    ----------
    soil : Soil
        Soil (or rigid surface) of the whole plane.
    height_m : float
        Surface height. [m]
    name : str
        Label used in results. [-]
    """

    soil: Soil
    height_m: float = 0.0
    name: str = "flat"
    surface: tuple = field(init=False, repr=False, compare=False)

    def _surface(self):
        return surf.analytic_surface(surf.FLAT, self.height_m)


@dataclass(frozen=True)
class InclinedPlane(_CompiledSurface, _UniformSoil):
    """Plane z = height_m + tan(alpha) x + tan(beta) y with one soil everywhere.

    A positive longitudinal slope rises along +x (uphill for a vehicle heading +x); a positive
    side slope rises along +y (the left track is uphill).

    Attributes
    ----------
    soil : Soil
        Soil of the whole plane.
    longitudinal_slope_deg : float
        alpha, dz/dx = tan(alpha); -90 < alpha < 90. [deg]
    side_slope_deg : float
        beta, dz/dy = tan(beta); -90 < beta < 90. [deg]
    height_m : float
        Height at the world origin. [m]
    name : str
        Label used in results. [-]
    slope_x, slope_y : float
        dz/dx and dz/dy, computed at construction. [-]
    """

    soil: Soil
    longitudinal_slope_deg: float = 0.0
    side_slope_deg: float = 0.0
    height_m: float = 0.0
    name: str = "inclined"
    slope_x: float = field(init=False, repr=False, compare=False)
    slope_y: float = field(init=False, repr=False, compare=False)
    surface: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "slope_x", math.tan(math.radians(self.longitudinal_slope_deg)))
        object.__setattr__(self, "slope_y", math.tan(math.radians(self.side_slope_deg)))
        super().__post_init__()

    def _surface(self):
        return surf.analytic_surface(surf.INCLINED, self.height_m, self.slope_x, self.slope_y)


@dataclass(frozen=True)
class StepTerrain(_CompiledSurface, _UniformSoil):
    """Smoothed step z = H 0.5 (tanh(a (x - x_e)) + 1), edge parallel to y (paper Fig. 21).

    The authors' ``Surface_with_step`` elevation (docs/authors_model.md §7): the vehicle approaches from -x
    and the default a = 1e4 1/m puts 80 % of the rise within +-0.11 mm of the edge. Penetration is
    measured vertically, so the step face is felt as a large vertical penetration of the points
    passing x_e, as in the authors' model. Unlike their surface rectangle (which falls back to
    z = 0 beyond x = 4 m, never reached in the experiment), the step continues to infinity.

    Attributes
    ----------
    soil : Soil
        Soil of the whole terrain (concrete in Fig. 21).
    height_m : float
        Step height H (negative for a step down). [m]
    edge_x_m : float
        Edge position x_e. [m]
    sharpness_per_m : float
        Steepness a of the tanh, > 0; the largest slope is H a / 2. [1/m]
    name : str
        Label used in results. [-]
    """

    soil: Soil
    height_m: float = 0.153
    edge_x_m: float = 0.3
    sharpness_per_m: float = 1e4
    name: str = "step"
    surface: tuple = field(init=False, repr=False, compare=False)

    def _surface(self):
        # slope H a / 2 sech^2(a (x - x_e)), written so that it cannot overflow (surface.py)
        return surf.analytic_surface(surf.STEP, self.height_m, self.edge_x_m, self.sharpness_per_m)


@dataclass(frozen=True)
class AnalyticTerrain(_UniformSoil):
    """User elevation function z = f(x, y) with one soil everywhere.

    Attributes
    ----------
    soil : Soil
        Soil of the whole terrain.
    height_fn : callable
        ``f(x_m, y_m) -> z`` in world coordinates; must be cheap (hot path). [m]
    gradient_fn : callable or None
        ``g(x_m, y_m) -> (dz/dx, dz/dy)``; None: central differences of ``height_fn`` with step
        ``fd_step_m`` (4 extra calls, error ~ h^2 |f'''| / 6). [-]
    name : str
        Label used in results. [-]
    fd_step_m : float
        Central-difference step h, > 0 (default :data:`DEFAULT_FD_STEP_M`). [m]
    """

    soil: Soil
    height_fn: Callable[[float, float], float]
    gradient_fn: Callable[[float, float], tuple[float, float]] | None = None
    name: str = "analytic"
    fd_step_m: float = DEFAULT_FD_STEP_M

    def __post_init__(self) -> None:
        super().__post_init__()
        for key in ("height_fn", "gradient_fn"):
            fn = getattr(self, key)
            if not (callable(fn) or (key == "gradient_fn" and fn is None)):
                raise terrain_error(f"AnalyticTerrain({self.name!r})", key,
                            f"must be a function of (x_m, y_m), got {fn!r}")

    def height(self, x_m: float, y_m: float) -> float:
        """Surface height f(x, y). [m]"""
        return float(self.height_fn(x_m, y_m))

    def gradient(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Surface slope (dz/dx, dz/dy): ``gradient_fn`` or central differences. [-]"""
        if self.gradient_fn is not None:
            gx, gy = self.gradient_fn(x_m, y_m)
            return (float(gx), float(gy))
        h, f = self.fd_step_m, self.height_fn
        return (float(f(x_m + h, y_m) - f(x_m - h, y_m)) / (2.0 * h),
                float(f(x_m, y_m + h) - f(x_m, y_m - h)) / (2.0 * h))


def surface_heights(terrain: Any, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """Surface heights of any terrain at the points (x, y) (arrays of one shape). [m]

    Uses the terrain's vectorised ``heights`` where it has one (flat, inclined, step) and its
    scalar ``height`` point by point otherwise (analytic, grid); both give the same values.
    """
    vectorised = getattr(terrain, "heights", None)
    if vectorised is not None:
        return vectorised(x_m, y_m)
    x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    return np.fromiter((terrain.height(a, b) for a, b in zip(x.ravel(), y.ravel())), float, x.size).reshape(x.shape)


def node_slopes(x_m: np.ndarray, y_m: np.ndarray,
                heights_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node derivatives dz/dx, dz/dy and d2z/dxdy of a height grid by finite differences.

    Second-order differences (``np.gradient``, ``edge_order=2``: central inside, one-sided at the
    edges, valid on non-uniform axes), exact for quadratics; first-order if an axis has only two
    nodes.

    Parameters
    ----------
    x_m, y_m : ndarray
        Strictly increasing axes, lengths nx and ny. [m]
    heights_m : ndarray
        Heights, shape (ny, nx), ``heights_m[j, i]`` at (x_m[i], y_m[j]). [m]

    Returns
    -------
    tuple of ndarray
        (dz/dx [-], dz/dy [-], d2z/dxdy [1/m]), each of shape (ny, nx).
    """
    z_x = np.gradient(heights_m, x_m, axis=1, edge_order=2 if len(x_m) > 2 else 1)
    y_order = 2 if len(y_m) > 2 else 1
    z_y = np.gradient(heights_m, y_m, axis=0, edge_order=y_order)
    z_xy = np.gradient(z_x, y_m, axis=0, edge_order=y_order)
    return z_x, z_y, z_xy


def hermite_coefficients(x_m: np.ndarray, y_m: np.ndarray, heights_m: np.ndarray) -> np.ndarray:
    """Per-cell coefficients of the bicubic Hermite interpolant of a height grid.

    In cell (j, i) = [x_i, x_{i+1}] x [y_j, y_{j+1}], with s = (x - x_i) / dx_i and
    t = (y - y_j) / dy_j in [0, 1], z = sum_{a,b} c[j, i, a, b] s^a t^b. The patch matches the
    height, both slopes and the twist d2z/dxdy of :func:`node_slopes` at its four corners. This
    is the paper's Surface model (Sec. 2.5: four heights and eight directional derivatives per
    face; Andres 2009) plus the twist term, which makes it the standard tensor-product Hermite
    patch: C1 across cell edges, exact for polynomials of degree <= 2 in x and in y (e.g. x^2 y^2),
    and third-order accurate for smooth surfaces (heights O(h^3), slopes O(h^2)).

    Parameters
    ----------
    x_m, y_m : ndarray
        Strictly increasing axes, lengths nx and ny >= 2. [m]
    heights_m : ndarray
        Heights, shape (ny, nx). [m]

    Returns
    -------
    ndarray
        Coefficients, shape (ny - 1, nx - 1, 4, 4). [m]
    """
    values = (heights_m,) + node_slopes(x_m, y_m, heights_m)  # order: z, z_x, z_y, z_xy
    dx = np.diff(x_m)[None, :]
    dy = np.diff(y_m)[:, None]
    ny, nx = heights_m.shape
    corners = np.empty((ny - 1, nx - 1, 4, 4))
    # corners[..., p, q]: p = ds + 2 ms (corner s = ds, ms-th s-derivative), q likewise in t
    for p in range(4):
        for q in range(4):
            (ms, ds), (mt, dt) = divmod(p, 2), divmod(q, 2)
            node = values[ms + 2 * mt][dt:dt + ny - 1, ds:ds + nx - 1]
            corners[..., p, q] = node * dx ** ms * dy ** mt
    return _HERMITE @ corners @ _HERMITE.T


def check_axis(values: Any, origin: str, key: str) -> np.ndarray:
    """A read-only, finite, strictly increasing float axis with at least two nodes [m]."""
    axis = _as_float_array(values, origin, key)
    if axis.ndim != 1 or axis.size < 2:
        raise terrain_error(origin, key, f"must be a list of >= 2 coordinates, got shape {axis.shape}")
    if not np.all(np.abs(axis) <= MAX_ABS_COORDINATE_M):  # NaN fails the comparison
        raise terrain_error(origin, key, f"must be finite with |coordinate| <= {MAX_ABS_COORDINATE_M:g} m (no NaN or inf)")
    with np.errstate(over="ignore", invalid="ignore"):  # [-1e308, 1e308]: an infinite step, refused below
        steps = np.diff(axis)
    if not np.all(steps > 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise terrain_error(origin, key, f"must be strictly increasing, got {axis[k]:g} then "
                                 f"{axis[k + 1]:g} at positions {k} and {k + 1}")
    spacing_ok = (steps >= MIN_GRID_SPACING_M) & np.isfinite(steps)
    if not np.all(spacing_ok):
        k = int(np.argmax(~spacing_ok))
        raise terrain_error(origin, key, f"node spacing must be finite and >= {MIN_GRID_SPACING_M:g} m, got {steps[k]:g} "
                                 f"between positions {k} and {k + 1}")
    return _read_only(axis)


def check_heights(values: Any, shape: tuple[int, int], origin: str, key: str) -> np.ndarray:
    """A read-only, finite float height grid of the given (ny, nx) shape [m]."""
    heights = _as_float_array(values, origin, key)
    if heights.shape != shape:
        raise terrain_error(origin, key, f"must have shape (len(y_m), len(x_m)) = {shape} (rows = y, "
                                 f"columns = x), got {heights.shape}")
    bad = np.argwhere(~(np.abs(heights) <= MAX_ABS_HEIGHT_M))  # NaN fails the comparison
    if bad.size:
        row, col = bad[0]
        raise terrain_error(origin, key, f"must be finite with |height| <= {MAX_ABS_HEIGHT_M:g} m, got "
                                 f"{heights[row, col]:g} at row {row}, column {col}")
    return _read_only(heights)


def check_soil_index(values: Any, shape: tuple[int, int], n_soils: int, origin: str,
                      key: str) -> np.ndarray:
    """A read-only integer soil index per cell, shape (ny - 1, nx - 1), values < n_soils [-]."""
    if values is None:
        return _read_only(np.zeros(shape, dtype=np.intp))
    index = _as_float_array(values, origin, key)
    if index.shape != shape:
        raise terrain_error(origin, key, f"must have one entry per cell, shape (len(y_m) - 1, "
                                 f"len(x_m) - 1) = {shape}, got {index.shape}")
    valid = np.isfinite(index) & (index == np.round(index)) & (index >= 0) & (index < n_soils)
    if not np.all(valid):
        row, col = np.argwhere(~valid)[0]
        raise terrain_error(origin, key, f"must hold integers 0 .. {n_soils - 1} (indices into soils), "
                                 f"got {index[row, col]:g} at row {row}, column {col}")
    return _read_only(index.astype(np.intp))


def _as_float_array(values: Any, origin: str, key: str) -> np.ndarray:
    """``values`` as a float ndarray (copy), or a TerrainError naming ``key``."""
    if isinstance(values, np.ndarray) and values.dtype.kind not in "biuf":  # e.g. complex, text, records
        raise terrain_error(origin, key, f"must be real numbers, got an array of dtype {values.dtype}")
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise terrain_error(origin, key, f"must be numbers ({exc})") from None


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` flagged read-only (the terrain keeps it)."""
    a.setflags(write=False)
    return a


def _check_soils(soils: Any, origin: str, key: str) -> tuple[Soil, ...]:
    """A non-empty tuple of Soil objects."""
    if isinstance(soils, Soil):
        soils = (soils,)
    soils = tuple(soils)
    if not soils or not all(isinstance(s, Soil) for s in soils):
        raise terrain_error(origin, key, "must be a non-empty sequence of Soil objects")
    return soils


@dataclass(frozen=True, eq=False, repr=False)
class GridTerrain(_CompiledSurface):
    """Gridded elevation map with C1 bicubic Hermite interpolation and one soil per cell.

    Heights and slopes are those of the bicubic Hermite patches of :func:`hermite_coefficients`
    (exact at the nodes and for biquadratic surfaces, third order for smooth ones), evaluated by
    :func:`~.surface.surface_point`. Outside the grid the surface is clamped, z(x, y) =
    z(clamp(x), clamp(y)) (the edge heights continue horizontally, slope 0 along a clamped
    direction), and the soil is ``default_soil``.

    Attributes
    ----------
    x_m : ndarray
        Strictly increasing x axis, nx >= 2 nodes. [m]
    y_m : ndarray
        Strictly increasing y axis, ny >= 2 nodes. [m]
    heights_m : ndarray
        Heights, shape (ny, nx): ``heights_m[j, i]`` is z at (x_m[i], y_m[j]). [m]
    soils : tuple of Soil
        Soils referenced by ``soil_index``.
    soil_index : ndarray of int or None
        Index into ``soils`` per cell, shape (ny - 1, nx - 1): entry [j, i] holds for
        x_m[i] <= x < x_m[i+1], y_m[j] <= y < y_m[j+1] (the last cell includes its far edges).
        None: all cells use soils[0].
    default_soil : Soil or None
        Soil outside the grid; None: soils[0].
    name : str
        Label used in results. [-]
    georeference : params.dem.Georeference or None
        For a DEM: the projected CRS the axes are in and their origin (easting, northing). [m]
    surface : tuple
        The compiled :data:`~.surface.Surface` (patch coefficients, soil row per cell), built
        at construction; soil rows index :meth:`soils_by_row`.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    heights_m: np.ndarray
    soils: tuple[Soil, ...]
    soil_index: np.ndarray | None = None
    default_soil: Soil | None = None
    name: str = "grid"
    georeference: Any = None  # params.dem.Georeference of a DEM terrain: the CRS and origin of x_m, y_m
    surface: tuple = field(init=False)
    _uniform: bool = field(init=False)

    def __post_init__(self) -> None:
        origin = f"GridTerrain({self.name!r})"
        x = check_axis(self.x_m, origin, "x_m")
        y = check_axis(self.y_m, origin, "y_m")
        heights = check_heights(self.heights_m, (y.size, x.size), origin, "heights_m")
        soils = _check_soils(self.soils, origin, "soils")
        index = check_soil_index(self.soil_index, (y.size - 1, x.size - 1), len(soils), origin,
                                  "soil_index")
        outside = soils[0] if self.default_soil is None else self.default_soil
        if not isinstance(outside, Soil):
            raise terrain_error(origin, "default_soil", f"must be a Soil, got {type(outside).__name__}")
        # the bicubic patches: 16 coefficients per cell plus the same again while they are built,
        # and the node slopes (3 per node): refused before allocating when over the budget
        cells = (x.size - 1) * (y.size - 1)
        reason = over_memory_budget(f"a grid of {x.size} x {y.size} nodes", 8.0 * (32 * cells + 4 * x.size * y.size))
        if reason is not None:
            raise terrain_error(origin, "heights_m", reason)
        coefficients = hermite_coefficients(x, y, heights)
        if not np.isfinite(coefficients).all():  # guard; the checks above (|height| <= 1e4 m,
            # spacing >= 1e-6 m) should prevent it
            raise terrain_error(origin, "heights_m", "heights and node spacing give a non-finite interpolant")
        # soil rows: the soils in order, then the outside soil
        surface = surf.grid_surface(x, y, coefficients, index, len(soils))
        cell_soils = {soils[k] for k in np.unique(index).tolist()}
        for key, value in (("x_m", x), ("y_m", y), ("heights_m", heights), ("soils", soils),
                           ("soil_index", index), ("default_soil", outside),
                           ("surface", surface),
                           ("_uniform", len(cell_soils | {outside}) == 1)):
            object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        x, y = self.x_m, self.y_m
        return (f"GridTerrain(name={self.name!r}, x_m=[{x[0]:g} .. {x[-1]:g}] ({x.size}), "
                f"y_m=[{y[0]:g} .. {y[-1]:g}] ({y.size}), soils={[s.name for s in self.soils]}, "
                f"default_soil={self.default_soil.name!r})")

    def soil_at(self, x_m: float, y_m: float) -> Soil:
        """Soil of the cell holding (x, y); ``default_soil`` outside the grid."""
        row = surf.surface_point(self.surface, surf.NO_PLANES, 0, float(x_m), float(y_m))[3]
        return self.soils_by_row()[row]

    def soils_by_row(self) -> tuple[Soil, ...]:
        """The soils of the rows :func:`~.surface.surface_point` returns: ``soils``, then
        ``default_soil`` (outside the grid)."""
        return (*self.soils, self.default_soil)

    @property
    def is_uniform(self) -> bool:
        """True if every cell and the outside have the same soil."""
        return self._uniform

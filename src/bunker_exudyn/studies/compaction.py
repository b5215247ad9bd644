"""Soil compaction assessment of a run on deformable soil (issue 6; reference §8).

Input: the contact-point field that a run records, ``track_{left,right}/point_position_m``
(T, elements, P, 3, world), ``point_pressure_Pa`` and ``point_soil_sinkage_m`` (T, elements, P),
the result attribute ``contact_point_area_m2`` (area of every point) and ``chassis/position_m``
and ``chassis/rpy_rad`` (path and heading).

* **Footprint map** (:func:`footprint`): the contact pressure binned onto a ground grid; per cell
  the peak and the time-mean pressure while loaded, and the contact time.
* **Rut depth** (:func:`rut_profile`): per ground cell the maximum soil sinkage reached, and its
  profile along the chassis path. The model's soil has no plastic memory: the Bekker contact is
  elastic, a point's soil sinkage returns to zero once it is unloaded. "Rut depth" here is
  therefore the *maximum soil sinkage that the cell experienced* under the track, not a permanent
  rut measured after the pass.
* **Vertical soil stress** (:func:`vertical_stress_Pa`, :func:`max_vertical_stress_map`): the
  Boussinesq / Froehlich / Soehne point-load solution with concentration factor xi, superposed
  over the contact patches, maximum over time under every ground cell at chosen depths, and the
  compaction risk against a precompression stress (:func:`compaction_risk_class`).

Conventions and simplifications
-------------------------------
* Every contact point carries the normal force p A of its patch; it is applied as a *vertical*
  point load at the point's horizontal position (flat ground; on a slope the normal is tilted by
  the slope angle, which is ignored).
* A point's patch is a rectangle of the point's area: across the track the strip width of the
  point (the lateral spacing of an element's points, read from the recorded positions), along
  the track area / width, aligned with the chassis heading. For binning and for the stress
  integral each patch is split into equal sub-patches no larger than a chosen spacing, each
  carrying its share of the force (force is conserved exactly).
* Depths are measured below the loaded surface (the contact is taken as the soil surface, as in
  SoilFlex, Keller et al. 2007); the sinkage of the contact itself (mm to cm) is not added.

References
----------
Boussinesq (1885); Froehlich, *Druckverteilung im Baugrunde* (1934); Soehne, Grundlagen der
Landtechnik 5 (1953) 49-63; Keller, Defossez, Weisskopf, Arvidsson, Richard, *SoilFlex: a model
for prediction of soil stresses and soil compaction due to agricultural field traffic*,
Soil Till. Res. 93 (2007) 391-411; Stettler et al., *Terranimo*, Landtechnik 69 (2014) 132-138
(stress against soil strength); terramechanics reference §8.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.schema import InputError

SIDES = ("left", "right")
DEFAULT_DEPTHS_M = (0.1, 0.2, 0.3, 0.5)
DEFAULT_XI = 5.0
DEFAULT_CELL_M = 0.02
#: stress grid cell and load sub-patch size at depth z: z * this (the stress field at depth z
#: varies over lengths of order z; measured under a uniform track rectangle, the map's peak is
#: within 0.5 % of the closed form at z/10, 3 % at z/5)
STRESS_RESOLUTION_PER_DEPTH = 0.1
#: footprint travel between the samples at which the stress at depth z is evaluated: z * this
TRAVEL_PER_DEPTH = 0.2
#: stress maps cover this many depths around the loaded area (beyond it a single point
#: load's stress is below 0.3 % (xi = 3) or 0.03 % (xi = 5) of its value on the axis)
INFLUENCE_DEPTHS = 3.0
#: longest automatic time stride [samples]: a standing vehicle's load still changes in time
MAX_AUTO_STRIDE = 10
#: risk classes of sigma_z / sigma_pc: index = class, upper bounds of the ratio
RISK_CLASSES = ("low", "moderate", "high")
RISK_RATIO_BOUNDS = (0.5, 1.0)
#: risk maps leave cells with sigma_z / sigma_pc below this blank (no load to speak of)
NEGLIGIBLE_RATIO = 0.05
RUT_NOTE = ("rut depth = maximum soil sinkage a ground cell experienced: the model's Bekker soil "
            "contact is elastic (no plastic memory), so no permanent rut is left behind")


class CompactionError(InputError):
    """Bad input to the compaction assessment: one line naming the argument or file."""

    def __init__(self, argument: str, reason: str) -> None:
        super().__init__(f"{argument}: {reason}")
        self.argument = argument
        self.reason = reason


# ---------------------------------------------------------------------------------------------
# Stress in the soil under point loads
# ---------------------------------------------------------------------------------------------

def _stress_kernel(r2_m2: np.ndarray, depth_m: float, load_N: np.ndarray, xi: float) -> np.ndarray:
    """sigma_z = xi P / (2 pi z^2) (z^2 / R^2)^(xi/2 + 1), the form used for speed."""
    z2 = depth_m * depth_m
    return xi / (2.0 * math.pi * z2) * load_N * (z2 / (r2_m2 + z2)) ** (0.5 * xi + 1.0)


def point_load_vertical_stress_Pa(radial_m, depth_m: float, load_N, xi: float = DEFAULT_XI) -> np.ndarray:
    """Vertical stress under a vertical point load on the surface (Froehlich / Soehne).

    Parameters
    ----------
    radial_m : array_like
        Horizontal distance from the load. [m]
    depth_m : float
        Depth below the loaded surface, > 0. [m]
    load_N : array_like
        Vertical point load P (broadcast with ``radial_m``). [N]
    xi : float
        Concentration factor, > 0: 3 = Boussinesq's elastic half-space; Soehne: about 4 for
        hard/dry, 5 for normal, 6 for wet/soft soil. [-]

    Returns
    -------
    ndarray
        sigma_z = xi P / (2 pi R^2) cos^xi(theta), R^2 = r^2 + z^2, cos(theta) = z / R. [Pa]
        Its integral over any horizontal plane is P for every xi (equilibrium).

    References
    ----------
    Boussinesq (1885) for xi = 3; Froehlich (1934); Soehne (1953); reference §8.
    """
    r = np.asarray(radial_m, dtype=float)
    return _stress_kernel(r * r, float(depth_m), np.asarray(load_N, dtype=float), float(xi))


def vertical_stress_Pa(x_m, y_m, depth_m: float, load_x_m, load_y_m, load_N, xi: float = DEFAULT_XI,
                       max_pairs: int = 2_000_000) -> np.ndarray:
    """Vertical stress at points (x, y, depth) under a set of vertical surface point loads.

    Parameters
    ----------
    x_m, y_m : array_like
        Horizontal positions of the evaluation points (same shape). [m]
    depth_m : float
        Depth below the loaded surface, > 0. [m]
    load_x_m, load_y_m, load_N : array_like
        Positions [m] and magnitudes [N] of the point loads (same length).
    xi : float
        Concentration factor. [-]
    max_pairs : int
        Evaluation points x loads handled per vectorised chunk (memory bound).

    Returns
    -------
    ndarray
        sigma_z at each evaluation point, shape of ``x_m``: the superposition of
        :func:`point_load_vertical_stress_Pa` over the loads. [Pa]
    """
    x = np.asarray(x_m, dtype=float)
    shape = x.shape
    x = x.ravel()
    y = np.asarray(y_m, dtype=float).ravel()
    lx, ly, p = (np.asarray(a, dtype=float).ravel() for a in (load_x_m, load_y_m, load_N))
    out = np.zeros(x.size)
    if lx.size == 0:
        return out.reshape(shape)
    step = max(1, max_pairs // lx.size)
    for s in range(0, x.size, step):
        dx = x[s:s + step, None] - lx[None, :]
        dy = y[s:s + step, None] - ly[None, :]
        out[s:s + step] = _stress_kernel(dx * dx + dy * dy, float(depth_m), p[None, :], float(xi)).sum(axis=1)
    return out.reshape(shape)


def compaction_risk_class(stress_ratio) -> np.ndarray:
    """Compaction risk class from sigma_z / sigma_pc (index into :data:`RISK_CLASSES`).

    Parameters
    ----------
    stress_ratio : array_like
        Vertical soil stress over the soil's precompression stress. [-]

    Returns
    -------
    ndarray of int
        0 "low" (ratio < 0.5), 1 "moderate" (0.5 <= ratio < 1: recompression range, elastic, but
        with little margin for wetter soil or repeated passes), 2 "high" (ratio >= 1: the stress
        exceeds the precompression stress, plastic (virgin) compression expected). The bound 1 is
        the physical one (Terranimo principle: stress against soil strength); 0.5 is this
        project's safety margin.
    """
    return np.digitize(np.asarray(stress_ratio, dtype=float), RISK_RATIO_BOUNDS).astype(int)


def depth_resolution_m(depth_m: float) -> float:
    """Stress grid cell and largest load sub-patch at a depth: depth x
    :data:`STRESS_RESOLUTION_PER_DEPTH`. [m]"""
    return float(depth_m) * STRESS_RESOLUTION_PER_DEPTH


def sample_durations_s(time_s) -> np.ndarray:
    """Time each sample stands for: half the interval to each neighbour (0 for a single sample). [s]"""
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        return np.zeros(t.size)
    edges = np.concatenate(([t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]))
    return np.diff(edges)


# ---------------------------------------------------------------------------------------------
# Ground grid
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Grid:
    """A rectangle of square ground cells on the global lattice of pitch ``cell_m``.

    Cell (j, i) (arrays are indexed [y, x]) covers x in [(i0 + i) c, (i0 + i + 1) c), likewise y.
    Windows of a grid sit on the same lattice, so a point falls into the same cell in both.
    """

    cell_m: float
    i0: int
    j0: int
    nx: int
    ny: int

    @classmethod
    def covering(cls, x_m, y_m, cell_m: float, margin_m: float = 0.0) -> "Grid":
        """Smallest grid holding all finite points (x, y) widened by ``margin_m``. [m]"""
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            return cls(cell_m, 0, 0, 1, 1)
        i0 = math.floor((x[ok].min() - margin_m) / cell_m)
        j0 = math.floor((y[ok].min() - margin_m) / cell_m)
        i1 = math.floor((x[ok].max() + margin_m) / cell_m)
        j1 = math.floor((y[ok].max() + margin_m) / cell_m)
        return cls(cell_m, i0, j0, i1 - i0 + 1, j1 - j0 + 1)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    @property
    def cell_area_m2(self) -> float:
        return self.cell_m * self.cell_m

    @property
    def x_edges_m(self) -> np.ndarray:
        return (self.i0 + np.arange(self.nx + 1)) * self.cell_m

    @property
    def y_edges_m(self) -> np.ndarray:
        return (self.j0 + np.arange(self.ny + 1)) * self.cell_m

    @property
    def x_centres_m(self) -> np.ndarray:
        return (self.i0 + np.arange(self.nx) + 0.5) * self.cell_m

    @property
    def y_centres_m(self) -> np.ndarray:
        return (self.j0 + np.arange(self.ny) + 0.5) * self.cell_m

    def cell_index(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """(i, j) of the cells holding the points; may lie outside [0, nx) x [0, ny)."""
        i = np.floor(np.asarray(x_m, dtype=float) / self.cell_m).astype(np.int64) - self.i0
        j = np.floor(np.asarray(y_m, dtype=float) / self.cell_m).astype(np.int64) - self.j0
        return i, j

    def window(self, i, j, pad: int = 0) -> tuple["Grid", tuple[slice, slice]]:
        """Sub-grid around cells (i, j) of this grid, widened by ``pad`` cells and clipped to it,
        and the slices that select it from a (ny, nx) array."""
        a = max(0, int(np.min(i)) - pad)
        b = min(self.nx, int(np.max(i)) + pad + 1)
        c = max(0, int(np.min(j)) - pad)
        d = min(self.ny, int(np.max(j)) + pad + 1)
        sub = Grid(self.cell_m, self.i0 + a, self.j0 + c, max(b - a, 0), max(d - c, 0))
        return sub, (slice(c, d), slice(a, b))

    def sample(self, values: np.ndarray, x_m, y_m, outside: float = 0.0) -> np.ndarray:
        """Value of the cell holding each point (``outside`` for points off the grid)."""
        i, j = self.cell_index(x_m, y_m)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        out = np.full(np.shape(i), outside, dtype=float)
        out[inside] = values[j[inside], i[inside]]
        return out


def bin_contact(x_m, y_m, force_N, area_m2, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Normal force and contact area of (sub-)patches summed per ground cell at one instant.

    Parameters
    ----------
    x_m, y_m : array_like
        Horizontal positions of the patch centres, all inside ``grid``. [m]
    force_N : array_like
        Normal force of each patch, p A. [N]
    area_m2 : array_like
        Contact area of each patch. [m^2]
    grid : Grid

    Returns
    -------
    (ndarray, ndarray)
        Force [N] and contact area [m^2] per cell, shape ``grid.shape``. The cell's contact
        pressure is force / contact area, so sum(pressure x contact area) = sum(force) exactly.
    """
    i, j = grid.cell_index(x_m, y_m)
    if i.size and (i.min() < 0 or i.max() >= grid.nx or j.min() < 0 or j.max() >= grid.ny):
        raise ValueError("bin_contact: a patch lies outside the grid")
    flat = j * grid.nx + i
    n = grid.nx * grid.ny
    force = np.bincount(flat, weights=np.asarray(force_N, dtype=float), minlength=n).reshape(grid.shape)
    area = np.bincount(flat, weights=np.asarray(area_m2, dtype=float), minlength=n).reshape(grid.shape)
    return force, area


# ---------------------------------------------------------------------------------------------
# The contact field of a result
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SubPatches:
    """Loaded sub-patches at one sample (flat arrays of equal length)."""

    x_m: np.ndarray
    y_m: np.ndarray
    force_N: np.ndarray
    area_m2: np.ndarray
    soil_sinkage_m: np.ndarray

    @property
    def size(self) -> int:
        return int(self.x_m.size)


@dataclass(frozen=True)
class ContactField:
    """Contact points of both tracks over time, flattened over track, element and point.

    Attributes
    ----------
    time_s : ndarray (T,)
    xy_m : ndarray (T, N, 2)
        Horizontal world position of each point (NaN for padding). [m]
    pressure_Pa : ndarray (T, N)
        Contact pressure, >= 0; 0 where a point is not loaded or is padding. [Pa]
    soil_sinkage_m : ndarray (T, N)
        Soil sinkage of each point, 0 where unloaded. [m]
    area_m2 : ndarray (N,)
        Area carried by each point (0 for padding). [m^2]
    width_m : ndarray (N,)
        Lateral width of each point's patch (the length along the track is area / width; 0 for
        padding). [m]
    heading_rad : ndarray (T,)
        Chassis yaw: the patches' along-track direction is (cos, sin) of it. [rad]
    path_m : ndarray (T, 2)
        Chassis (centre of mass) horizontal path. [m]
    """

    time_s: np.ndarray
    xy_m: np.ndarray
    pressure_Pa: np.ndarray
    soil_sinkage_m: np.ndarray
    area_m2: np.ndarray
    width_m: np.ndarray
    heading_rad: np.ndarray
    path_m: np.ndarray

    @property
    def force_N(self) -> np.ndarray:
        """Normal force of each point p A, (T, N). [N]"""
        return self.pressure_Pa * self.area_m2

    @cached_property
    def loaded(self) -> np.ndarray:
        """(T, N) mask of loaded points with a position."""
        return (self.pressure_Pa > 0.0) & np.isfinite(self.xy_m).all(axis=-1)

    @property
    def patch_size_m(self) -> float:
        """Largest side of any point's patch (how far a patch reaches beyond its point x 2). [m]"""
        real = self.area_m2 > 0.0
        if not real.any():
            return 0.0
        return float(max(self.width_m[real].max(), (self.area_m2[real] / self.width_m[real]).max()))

    def _divisions(self, spacing_m: float) -> tuple[int, int]:
        """Sub-patches along and across every patch so that none is longer than the spacing."""
        real = self.area_m2 > 0.0
        if not real.any():
            return 1, 1
        length = (self.area_m2[real] / self.width_m[real]).max()
        return (max(1, math.ceil(length / spacing_m - 1e-9)),
                max(1, math.ceil(self.width_m[real].max() / spacing_m - 1e-9)))

    def sub_patches(self, k: int, spacing_m: float) -> SubPatches:
        """Loaded sub-patches at sample ``k``, each no longer or wider than ``spacing_m``. [m]"""
        on = (self.pressure_Pa[k] > 0.0) & np.isfinite(self.xy_m[k]).all(axis=-1)  # this sample only
        m_a, m_l = self._divisions(spacing_m)
        u_a = (np.arange(m_a) + 0.5) / m_a - 0.5
        u_l = (np.arange(m_l) + 0.5) / m_l - 0.5
        w = self.width_m[on]
        along = (self.area_m2[on] / w)[:, None, None] * u_a[None, :, None]
        across = w[:, None, None] * u_l[None, None, :]
        c, s = math.cos(self.heading_rad[k]), math.sin(self.heading_rad[k])
        centre = self.xy_m[k, on]
        x = centre[:, 0, None, None] + along * c - across * s
        y = centre[:, 1, None, None] + along * s + across * c
        n = m_a * m_l
        share = np.ones((1, m_a, m_l))
        return SubPatches(x.ravel(), y.ravel(),
                          ((self.pressure_Pa[k, on] * self.area_m2[on])[:, None, None] / n * share).ravel(),
                          (self.area_m2[on][:, None, None] / n * share).ravel(),
                          (self.soil_sinkage_m[k, on][:, None, None] * share).ravel())

    def footprint_speed_m_per_sample(self) -> float:
        """Largest ground travel of any loaded point between samples from the chassis motion. [m]"""
        if self.time_s.size < 2:
            return 0.0
        on = self.loaded
        rel = self.xy_m - self.path_m[:, None, :]
        lever = float(np.sqrt(np.nanmax(np.where(on, (rel ** 2).sum(axis=-1), 0.0)))) if on.any() else 0.0
        step = np.hypot(*np.diff(self.path_m, axis=0).T) + np.abs(np.diff(np.unwrap(self.heading_rad))) * lever
        return float(step.max())


def result_from_patches(time_s, tracks: dict, path_m=None, yaw_rad=None) -> Result:
    """A minimal result holding a prescribed contact field (tests, hypothetical load cases).

    Parameters
    ----------
    time_s : array_like (T,)
        Sample times. [s]
    tracks : dict
        Side ("left", "right") -> dict with ``xy_m`` (T, elements, P, 2) point positions [m],
        ``pressure_Pa`` (T, elements, P) [Pa], ``area_m2`` (elements, P) [m^2] and optionally
        ``soil_sinkage_m`` (T, elements, P) [m] (default 0). Points of one element that sit side
        by side across the track define the strip width (see :func:`contact_field`).
    path_m : array_like (T, 2), optional
        Chassis path (default: the mean loaded point position, or 0). [m]
    yaw_rad : array_like (T,), optional
        Chassis heading (default 0: the track runs along x). [rad]
    """
    t = np.asarray(time_s, dtype=float)
    channels: dict[str, np.ndarray] = {"time_s": t}
    areas = {}
    centres = []
    for side, tr in tracks.items():
        xy = np.asarray(tr["xy_m"], dtype=float)[..., :2]
        p = np.asarray(tr["pressure_Pa"], dtype=float)
        z = np.asarray(tr.get("soil_sinkage_m", np.zeros_like(p)), dtype=float)
        channels[f"track_{side}/point_position_m"] = np.concatenate([xy, -z[..., None]], axis=-1)
        channels[f"track_{side}/point_pressure_Pa"] = p
        channels[f"track_{side}/point_soil_sinkage_m"] = z
        areas[side] = np.asarray(tr["area_m2"], dtype=float).tolist()
        centres.append(xy.reshape(t.size, -1, 2))
    if path_m is None:
        everything = np.concatenate(centres, axis=1) if centres else np.zeros((t.size, 1, 2))
        path_m = np.nan_to_num(np.nanmean(everything, axis=1))
    path = np.zeros((t.size, 3))
    path[:, :2] = path_m
    yaw = np.zeros(t.size) if yaw_rad is None else np.broadcast_to(np.asarray(yaw_rad, dtype=float), t.shape)
    channels["chassis/position_m"] = path
    channels["chassis/rpy_rad"] = np.stack([np.zeros(t.size), np.zeros(t.size), yaw], axis=1)
    return Result(channels, {"status": "completed", "contact_point_area_m2": json.dumps(areas)})


def load_result(path: str | Path) -> Result:
    """Read a result file, or raise :class:`CompactionError` naming the file."""
    p = Path(path)
    if not p.is_file():
        raise CompactionError(str(path), "no such result file (expected DIR/result.h5 of a run)")
    try:
        return Result.from_hdf5(p)
    except (OSError, ValueError, KeyError, TypeError) as exc:  # ValueError: e.g. an attribute that is not UTF-8
        reason = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise CompactionError(str(path), f"not an HDF5 result file ({reason})") from None


def _areas(result: Result, side: str, elements: int, points: int, source: str) -> np.ndarray:
    raw = result.attributes.get("contact_point_area_m2")
    try:
        table = json.loads(raw) if isinstance(raw, (str, bytes)) else raw
        rows = table[side]
        if len(rows) != elements or any(len(r) > points for r in rows):
            raise ValueError
        area = np.zeros((elements, points))
        for e, r in enumerate(rows):
            area[e, :len(r)] = r
    except (TypeError, KeyError, ValueError):
        raise CompactionError(source, f"attribute contact_point_area_m2 has no valid '{side}' table of "
                                      f"{elements} elements x <= {points} point areas [m^2]") from None
    if not (np.isfinite(area).all() and (area >= 0).all()):
        raise CompactionError(source, "attribute contact_point_area_m2 holds negative or non-finite areas")
    return area


def _heading_rad(result: Result, path_m: np.ndarray) -> np.ndarray:
    """Chassis yaw, or the direction of travel where the result has no attitude channel."""
    if "chassis/rpy_rad" in result.channels:
        return np.asarray(result["chassis/rpy_rad"], dtype=float)[:, 2]
    if path_m.shape[0] < 2:
        return np.zeros(path_m.shape[0])
    d = np.gradient(path_m, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def _strip_width_m(position_m: np.ndarray, heading_rad: np.ndarray) -> float | None:
    """Lateral spacing of an element's points (= strip width), None for one point across.

    Differences within an element cancel the chassis roll; 2 mm separates distinct strips from
    points of the same strip (flat face and grouser tip).
    """
    c, s = (f(heading_rad)[:, None, None] for f in (np.cos, np.sin))
    lateral = -position_m[..., 0] * s + position_m[..., 1] * c
    gaps = np.diff(np.sort(lateral, axis=-1), axis=-1)
    gaps = gaps[np.isfinite(gaps) & (gaps > 2e-3)]
    return float(np.median(gaps)) if gaps.size else None


def contact_field(result: Result, source: str = "result", strip_width_m: float | None = None) -> ContactField:
    """The contact-point field of a result (both tracks where recorded).

    Parameters
    ----------
    result : Result
    source : str
        Name of the result in error messages (its file).
    strip_width_m : float, optional
        Lateral width of every point's patch. Default: the lateral spacing of an element's
        points in the recorded positions; with one point across an element, a square patch. [m]

    Raises
    ------
    CompactionError
        When the result has no contact-point channels (e.g. recorded without element fields)
        or they are inconsistent.
    """
    need = ("point_position_m", "point_pressure_Pa", "point_soil_sinkage_m")
    sides = [s for s in SIDES if all(f"track_{s}/{n}" in result.channels for n in need)]
    if not sides or "time_s" not in result.channels or "chassis/position_m" not in result.channels:
        raise CompactionError(source, "has no contact-point channels (time_s, chassis/position_m and "
                                      "track_left|right/point_position_m, point_pressure_Pa, point_soil_sinkage_m); "
                                      "use a run on deformable soil recorded with element fields")
    t = np.asarray(result["time_s"], dtype=float)
    path = np.asarray(result["chassis/position_m"], dtype=float)[:, :2]
    heading = _heading_rad(result, path)
    xy, pressure, sinkage, area, width = [], [], [], [], []
    for side in sides:
        pos = np.asarray(result[f"track_{side}/point_position_m"], dtype=float)
        p = np.asarray(result[f"track_{side}/point_pressure_Pa"], dtype=float)
        z = np.asarray(result[f"track_{side}/point_soil_sinkage_m"], dtype=float)
        if pos.ndim != 4 or pos.shape[-1] != 3 or p.shape != pos.shape[:3] or z.shape != p.shape \
                or p.shape[0] != t.size or path.shape[0] != t.size or heading.shape[0] != t.size:
            raise CompactionError(source, f"track_{side} point channels do not have the shapes (T, elements, P[, 3]) "
                                          f"with T = {t.size} samples")
        a = _areas(result, side, p.shape[1], p.shape[2], source)
        w = strip_width_m or _strip_width_m(pos, heading)
        width.append(np.where(a > 0, w if w else np.sqrt(a), 0.0).ravel())  # 0 for padding
        xy.append(pos[..., :2].reshape(t.size, -1, 2))
        pressure.append(np.clip(np.nan_to_num(p, nan=0.0), 0.0, None).reshape(t.size, -1) * (a > 0).ravel())
        sinkage.append(np.clip(np.nan_to_num(z, nan=0.0), 0.0, None).reshape(t.size, -1))
        area.append(a.ravel())
    return ContactField(t, np.concatenate(xy, axis=1), np.concatenate(pressure, axis=1),
                        np.concatenate(sinkage, axis=1), np.concatenate(area), np.concatenate(width),
                        heading, path)


# ---------------------------------------------------------------------------------------------
# Footprint and rut
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Footprint:
    """Per ground cell (arrays (ny, nx) on ``grid``).

    Attributes
    ----------
    peak_pressure_Pa
        Largest contact pressure (cell force / cell contact area) over time. [Pa]
    mean_pressure_Pa
        Time-mean contact pressure while the cell is loaded (NaN where never loaded). [Pa]
    contact_time_s
        Time the cell carried load. [s]
    max_soil_sinkage_m
        "Rut depth": the largest soil sinkage of any patch on the cell over time (elastic soil,
        see the module notes). [m]
    """

    grid: Grid
    peak_pressure_Pa: np.ndarray
    mean_pressure_Pa: np.ndarray
    contact_time_s: np.ndarray
    max_soil_sinkage_m: np.ndarray

    @property
    def loaded_area_m2(self) -> float:
        """Ground area loaded at some time. [m^2]"""
        return round(float((self.peak_pressure_Pa > 0).sum() * self.grid.cell_area_m2), 9)


def footprint(field: ContactField, cell_m: float = DEFAULT_CELL_M, spacing_m: float | None = None) -> Footprint:
    """Footprint map of the contact pressure on a ground grid, over all samples.

    Parameters
    ----------
    field : ContactField
    cell_m : float
        Ground cell size. [m]
    spacing_m : float, optional
        Largest sub-patch size for binning (default cell_m / 2, so that each cell a patch
        overlaps receives its share). [m]

    Returns
    -------
    Footprint
        The cell pressure is force / contact area of the sub-patches in the cell, which does not
        depend on how much of the cell a patch covers; the time mean weighs each sample by the
        time it stands for (:func:`sample_durations_s`).
    """
    spacing = 0.5 * cell_m if spacing_m is None else spacing_m
    on = field.loaded
    grid = Grid.covering(field.xy_m[..., 0][on], field.xy_m[..., 1][on], cell_m, margin_m=field.patch_size_m + cell_m)
    peak, p_time, loaded_time, rut = (np.zeros(grid.shape) for _ in range(4))
    dt = sample_durations_s(field.time_s)
    weight = dt if dt.sum() > 0 else np.ones_like(dt)
    for k in range(field.time_s.size):
        sub = field.sub_patches(k, spacing)
        if sub.size == 0:
            continue
        win, cells = grid.window(*grid.cell_index(sub.x_m, sub.y_m))
        force, area = bin_contact(sub.x_m, sub.y_m, sub.force_N, sub.area_m2, win)
        p = np.divide(force, area, out=np.zeros_like(force), where=area > 0)
        np.maximum(peak[cells], p, out=peak[cells])
        p_time[cells] += weight[k] * p
        loaded_time[cells] += weight[k] * (area > 0)
        i, j = win.cell_index(sub.x_m, sub.y_m)
        np.maximum.at(rut[cells], (j, i), sub.soil_sinkage_m)
    mean = np.divide(p_time, loaded_time, out=np.full(grid.shape, np.nan), where=loaded_time > 0)
    contact = loaded_time if dt.sum() > 0 else np.zeros(grid.shape)
    return Footprint(grid, peak, mean, contact, rut)


@dataclass(frozen=True)
class RutProfile:
    """Rut depth (maximum soil sinkage, elastic soil) along the chassis path.

    Attributes
    ----------
    station_m : ndarray (T,)
        Distance travelled by the chassis centre of mass. [m]
    left_m, right_m : ndarray (T,)
        Deepest cell in the cross-section through the chassis at that station, left and right
        of the centre line (i.e. under the left and the right track). [m]
    """

    station_m: np.ndarray
    left_m: np.ndarray
    right_m: np.ndarray


def rut_profile(fp: Footprint, field: ContactField) -> RutProfile:
    """Profile of the footprint's rut depth along the chassis path (cross-section per sample)."""
    path, psi = field.path_m, field.heading_rad
    station = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    rel = field.xy_m - path[:, None, :]
    half = float(np.hypot(*rel[field.loaded].T).max()) if field.loaded.any() else 0.0
    offsets = np.arange(-half - fp.grid.cell_m, half + fp.grid.cell_m, 0.5 * fp.grid.cell_m)
    x = path[:, 0, None] - np.sin(psi)[:, None] * offsets[None, :]
    y = path[:, 1, None] + np.cos(psi)[:, None] * offsets[None, :]
    depth = fp.grid.sample(fp.max_soil_sinkage_m, x, y)
    left = offsets > 0
    return RutProfile(station, depth[:, left].max(axis=1, initial=0.0), depth[:, ~left].max(axis=1, initial=0.0))


# ---------------------------------------------------------------------------------------------
# Stress at depth, maximum over time
# ---------------------------------------------------------------------------------------------

def auto_time_stride(field: ContactField, travel_m: float) -> int:
    """Every how many samples to evaluate the stress so that the footprint moves at most
    ``travel_m`` in between: 1 to :data:`MAX_AUTO_STRIDE`, and no more than a tenth of the
    samples, so that a short or standing run is still evaluated at about 10 times. [samples]"""
    step = field.footprint_speed_m_per_sample()
    cap = min(MAX_AUTO_STRIDE, max(1, field.time_s.size // 10))  # at least about 10 samples
    return cap if step <= 0.0 else int(min(cap, max(1, math.floor(travel_m / step))))


def _evaluated_samples(field: ContactField, time_stride: int) -> range:
    return range(0, field.time_s.size, max(1, int(time_stride)))


@dataclass(frozen=True)
class StressMap:
    """Largest vertical stress over time under every ground cell at one depth.

    Attributes
    ----------
    depth_m : float
    grid : Grid
        Cell size = the resolution at this depth. [m]
    max_stress_Pa : ndarray (ny, nx)
    time_of_max_s : ndarray (ny, nx)
        Sample time of the maximum (NaN where never loaded). [s]
    time_stride : int
        Every how many samples the stress was evaluated.
    """

    depth_m: float
    grid: Grid
    max_stress_Pa: np.ndarray
    time_of_max_s: np.ndarray
    time_stride: int

    def peak(self) -> tuple[float, float, float, float]:
        """(stress [Pa], x [m], y [m], time [s]) of the largest stress."""
        j, i = np.unravel_index(int(np.argmax(self.max_stress_Pa)), self.grid.shape)
        return (float(self.max_stress_Pa[j, i]), float(self.grid.x_centres_m[i]), float(self.grid.y_centres_m[j]),
                float(self.time_of_max_s[j, i]))

    def area_above_m2(self, stress_Pa: float) -> float:
        """Ground area where the largest stress reached ``stress_Pa``. [m^2]"""
        return round(float((self.max_stress_Pa >= stress_Pa).sum() * self.grid.cell_area_m2), 9)


def deposit_loads(grid: Grid, x_m, y_m, load_N) -> np.ndarray:
    """Point loads shared out to the four nearest cell centres by bilinear (cloud-in-cell) weights.

    Keeps the total load and its first moments, so a stress computed from the cell loads is
    second-order accurate in the cell size. Returns the load per cell, ``grid.shape``. [N]
    """
    u = np.asarray(x_m, dtype=float) / grid.cell_m - grid.i0 - 0.5
    v = np.asarray(y_m, dtype=float) / grid.cell_m - grid.j0 - 0.5
    i, j = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    fu, fv = u - i, v - j
    if i.size and (i.min() < 0 or i.max() + 1 >= grid.nx or j.min() < 0 or j.max() + 1 >= grid.ny):
        raise ValueError("deposit_loads: a load lies within half a cell of the grid's edge or outside")
    out = np.zeros(grid.nx * grid.ny)
    p = np.asarray(load_N, dtype=float)
    for di, dj, w in ((0, 0, (1 - fu) * (1 - fv)), (1, 0, fu * (1 - fv)), (0, 1, (1 - fu) * fv), (1, 1, fu * fv)):
        out += np.bincount((j + dj) * grid.nx + i + di, weights=p * w, minlength=out.size)
    return out.reshape(grid.shape)


def cell_load_vertical_stress_Pa(grid: Grid, cell_load_N: np.ndarray, depth_m: float,
                                 xi: float = DEFAULT_XI) -> np.ndarray:
    """sigma_z at every cell centre of ``grid`` from loads at the cell centres (FFT convolution).

    The kernel spans every offset within the grid, so the result is the exact superposition of
    the cell loads (no cut-off); negative round-off of the FFT is clipped. [Pa]
    """
    from scipy.signal import fftconvolve
    dx = np.arange(1 - grid.nx, grid.nx) * grid.cell_m
    dy = np.arange(1 - grid.ny, grid.ny) * grid.cell_m
    kernel = _stress_kernel(dx[None, :] ** 2 + dy[:, None] ** 2, float(depth_m), np.ones(1), float(xi))
    return np.clip(fftconvolve(cell_load_N, kernel, mode="same"), 0.0, None)


def max_vertical_stress_map(field: ContactField, depth_m: float, xi: float = DEFAULT_XI,
                            resolution_m: float | None = None, time_stride: int | None = None) -> StressMap:
    """Maximum over time of sigma_z under every ground cell at one depth (worst time per cell).

    Parameters
    ----------
    field : ContactField
    depth_m : float
        Depth below the loaded surface. [m]
    xi : float
        Concentration factor. [-]
    resolution_m : float, optional
        Grid cell and largest load sub-patch (default :func:`depth_resolution_m`). [m]
    time_stride : int, optional
        Evaluate every k-th sample (default :func:`auto_time_stride`, travel depth x
        :data:`TRAVEL_PER_DEPTH`).

    Returns
    -------
    StressMap
        At each evaluated sample the sub-patch loads are shared out to the cell centres
        (:func:`deposit_loads`) and superposed by :func:`cell_load_vertical_stress_Pa` over the
        cells within :data:`INFLUENCE_DEPTHS` depths of the loaded area; error O(h^2) in the
        resolution h.
    """
    h = depth_resolution_m(depth_m) if resolution_m is None else float(resolution_m)
    stride = auto_time_stride(field, TRAVEL_PER_DEPTH * depth_m) if time_stride is None else int(time_stride)
    pad = math.ceil(INFLUENCE_DEPTHS * depth_m / h) + 1
    on = field.loaded
    grid = Grid.covering(field.xy_m[..., 0][on], field.xy_m[..., 1][on], h,
                         margin_m=pad * h + field.patch_size_m)
    peak = np.zeros(grid.shape)
    when = np.full(grid.shape, np.nan)
    for k in _evaluated_samples(field, stride):
        sub = field.sub_patches(k, h)
        if sub.size == 0:
            continue
        win, cells = grid.window(*grid.cell_index(sub.x_m, sub.y_m), pad=pad)
        s = cell_load_vertical_stress_Pa(win, deposit_loads(win, sub.x_m, sub.y_m, sub.force_N), depth_m, xi)
        best, at = peak[cells], when[cells]
        higher = s > best
        best[higher] = s[higher]
        at[higher] = field.time_s[k]
    return StressMap(float(depth_m), grid, peak, when, stride)


def max_stress_profile_Pa(field: ContactField, x_m, y_m, depths_m, xi: float = DEFAULT_XI,
                          spacing_m: float = DEFAULT_CELL_M, time_stride: int | None = None) -> np.ndarray:
    """Maximum over time of sigma_z at fixed ground points over a range of depths.

    Parameters
    ----------
    x_m, y_m : array_like (C,)
        Ground points (columns). [m]
    depths_m : array_like (D,)
        Depths below the loaded surface, > 0. [m]
    xi : float
        Concentration factor. [-]
    spacing_m : float
        Largest load sub-patch. [m]
    time_stride : int, optional
        Evaluate every k-th sample (default :func:`auto_time_stride`, travel shallowest depth x
        :data:`TRAVEL_PER_DEPTH`).

    Returns
    -------
    ndarray (D, C)
        sigma_z max over the evaluated samples. [Pa]
    """
    x, y = np.atleast_1d(np.asarray(x_m, dtype=float)), np.atleast_1d(np.asarray(y_m, dtype=float))
    depths = np.atleast_1d(np.asarray(depths_m, dtype=float))
    stride = auto_time_stride(field, TRAVEL_PER_DEPTH * depths.min()) if time_stride is None else int(time_stride)
    out = np.zeros((depths.size, x.size))
    for k in _evaluated_samples(field, stride):
        sub = field.sub_patches(k, spacing_m)
        for d, z in enumerate(depths):
            out[d] = np.maximum(out[d], vertical_stress_Pa(x, y, z, sub.x_m, sub.y_m, sub.force_N, xi))
    return out


def vertical_stress_at_time_Pa(field: ContactField, time_s: float, x_m, y_m, depth_m: float,
                               xi: float = DEFAULT_XI, spacing_m: float = DEFAULT_CELL_M) -> np.ndarray:
    """sigma_z at points (x, y, depth) at the sample nearest to ``time_s``. [Pa]"""
    k = int(np.argmin(np.abs(field.time_s - time_s)))
    sub = field.sub_patches(k, spacing_m)
    return vertical_stress_Pa(x_m, y_m, depth_m, sub.x_m, sub.y_m, sub.force_N, xi)


# ---------------------------------------------------------------------------------------------
# The assessment
# ---------------------------------------------------------------------------------------------

def _check_settings(xi: float, depths_m, cell_m: float, precompression_Pa: float | None,
                    time_stride: int | None) -> tuple[float, ...]:
    if not (math.isfinite(xi) and 0.0 < xi <= 20.0):
        raise CompactionError("xi", f"concentration factor must be in (0, 20] (got {xi:g})")
    depths = tuple(sorted({float(z) for z in depths_m}))
    if not depths or not all(math.isfinite(z) and 0.0 < z <= 100.0 for z in depths):
        raise CompactionError("depths_m", f"depths must be in (0, 100] m, at least one (got {list(depths_m)})")
    if not (math.isfinite(cell_m) and 0.0 < cell_m <= 1.0):
        raise CompactionError("cell_m", f"cell size must be in (0, 1] m (got {cell_m:g})")
    if precompression_Pa is not None and not (math.isfinite(precompression_Pa) and precompression_Pa > 0.0):
        raise CompactionError("precompression_Pa", f"must be > 0 (got {precompression_Pa:g})")
    if time_stride is not None and (int(time_stride) != time_stride or time_stride < 1):
        raise CompactionError("time_stride", f"must be an integer >= 1 (got {time_stride})")
    return depths


@dataclass(frozen=True)
class CompactionAssessment:
    """Footprint, rut and stress of one run (see :func:`assess_compaction`)."""

    field: ContactField
    xi: float
    precompression_Pa: float | None
    footprint: Footprint
    rut: RutProfile
    stress: tuple[StressMap, ...]
    profile_depths_m: np.ndarray
    profile_points_m: np.ndarray  # (2, 2): under the shallowest peak, on the vehicle centre line
    profile_Pa: np.ndarray  # (D, 2) max over time

    def ground_pressure_Pa(self) -> tuple[float, float]:
        """(peak point pressure, time-mean of total force / loaded contact area). [Pa]"""
        f = self.field
        on = f.loaded
        if not on.any():
            return 0.0, 0.0
        area = (on * f.area_m2).sum(axis=1)
        mean = np.divide(f.force_N.sum(axis=1), area, out=np.zeros_like(area), where=area > 0)
        dt = sample_durations_s(f.time_s)
        w = np.where(area > 0, dt if dt.sum() > 0 else 1.0, 0.0)
        return float(f.pressure_Pa.max()), float((w * mean).sum() / w.sum())

    def _centre_line_Pa(self, depth_m: float) -> float:
        return float(np.interp(depth_m, self.profile_depths_m, self.profile_Pa[:, 1]))

    def depth_rows(self) -> list[dict[str, float | None]]:
        """One row per depth: peak stress, where and when, centre-line stress, area at risk."""
        rows = []
        for m in self.stress:
            s, x, y, t = m.peak()
            row = {"depth_m": m.depth_m, "max_vertical_stress_Pa": s, "x_of_max_m": round(x, 6),
                   "y_of_max_m": round(y, 6), "time_of_max_s": round(t, 6) if math.isfinite(t) else None,
                   "centre_line_max_vertical_stress_Pa": self._centre_line_Pa(m.depth_m),
                   "resolution_m": round(m.grid.cell_m, 9), "time_stride": m.time_stride}
            if self.precompression_Pa is not None:
                pc = self.precompression_Pa
                row.update({"precompression_Pa": pc, "max_stress_ratio": s / pc,
                            "area_moderate_risk_m2": round(m.area_above_m2(RISK_RATIO_BOUNDS[0] * pc)
                                                           - m.area_above_m2(RISK_RATIO_BOUNDS[1] * pc), 9),
                            "area_above_precompression_m2": m.area_above_m2(pc)})
            rows.append(row)
        return rows

    def metrics(self) -> dict[str, float]:
        """Flat dict of floats for design sweeps (keys carry the unit and the depth in mm)."""
        peak, mean = self.ground_pressure_Pa()
        out = {"peak_ground_pressure_Pa": peak, "mean_ground_pressure_Pa": mean,
               "max_soil_sinkage_m": float(self.field.soil_sinkage_m.max(initial=0.0)),
               "footprint_area_m2": self.footprint.loaded_area_m2}
        for row in self.depth_rows():
            tag = f"{row['depth_m'] * 1000:g}_mm"
            out[f"max_vertical_stress_Pa_at_{tag}"] = row["max_vertical_stress_Pa"]
            if self.precompression_Pa is not None:
                out[f"max_stress_ratio_at_{tag}"] = row["max_stress_ratio"]
                out[f"area_above_precompression_m2_at_{tag}"] = row["area_above_precompression_m2"]
        return {k: float(v) for k, v in out.items()}


def assess_compaction(result: Result, xi: float = DEFAULT_XI, depths_m=DEFAULT_DEPTHS_M,
                      precompression_Pa: float | None = None, cell_m: float = DEFAULT_CELL_M,
                      time_stride: int | None = None, strip_width_m: float | None = None,
                      source: str = "result") -> CompactionAssessment:
    """Footprint, rut and vertical soil stress of a run (module notes for the conventions).

    Parameters
    ----------
    result : Result
        A run with contact-point channels.
    xi : float
        Concentration factor in (0, 20]. [-]
    depths_m : sequence of float
        Depths below the loaded surface for the stress maps. [m]
    precompression_Pa : float, optional
        Soil precompression stress sigma_pc; without it no risk is assessed. [Pa]
    cell_m : float
        Footprint cell (the stress maps have their own grids, :func:`depth_resolution_m`). [m]
    time_stride : int, optional
        Evaluate the stress every k-th sample (default: automatic per depth,
        :func:`auto_time_stride`).
    strip_width_m : float, optional
        Lateral width of the contact patches (default: from the recorded positions). [m]
    source : str
        Name of the result in error messages.
    """
    depths = _check_settings(xi, depths_m, cell_m, precompression_Pa, time_stride)
    field = contact_field(result, source, strip_width_m)
    if not field.loaded.any():
        raise CompactionError(source, "no contact point carries load at any sample (nothing touches deformable ground)")
    fp = footprint(field, cell_m)
    maps = tuple(max_vertical_stress_map(field, z, xi, time_stride=time_stride) for z in depths)
    _, x, y, t = maps[0].peak()
    k = int(np.argmin(np.abs(field.time_s - t)))
    ea = np.array([math.cos(field.heading_rad[k]), math.sin(field.heading_rad[k])])
    centre = field.path_m[k] + ((np.array([x, y]) - field.path_m[k]) @ ea) * ea
    columns = np.array([[x, y], centre])
    profile_depths = np.union1d(np.linspace(0.5 * depths[0], 1.2 * depths[-1], 24), depths)
    profile = max_stress_profile_Pa(field, columns[:, 0], columns[:, 1], profile_depths, xi,
                                    spacing_m=depth_resolution_m(depths[0]), time_stride=time_stride)
    return CompactionAssessment(field, float(xi), precompression_Pa, fp, rut_profile(fp, field), maps,
                                profile_depths, columns, profile)


def compaction_metrics(result: Result, xi: float = DEFAULT_XI, depths_m=DEFAULT_DEPTHS_M,
                       precompression_Pa: float | None = None, cell_m: float = DEFAULT_CELL_M,
                       time_stride: int | None = None) -> dict[str, float]:
    """Compaction metrics of a run as a flat dict of floats (for design sweeps).

    Keys: ``peak_ground_pressure_Pa``, ``mean_ground_pressure_Pa`` (time mean of total normal
    force over loaded contact area), ``max_soil_sinkage_m`` (elastic soil: maximum, not a
    permanent rut), ``footprint_area_m2``, and per depth (e.g. ``..._at_100_mm``)
    ``max_vertical_stress_Pa_at_*``; with ``precompression_Pa`` also ``max_stress_ratio_at_*``
    and ``area_above_precompression_m2_at_*``. Arguments as :func:`assess_compaction`.
    """
    return assess_compaction(result, xi, depths_m, precompression_Pa, cell_m, time_stride).metrics()


# ---------------------------------------------------------------------------------------------
# Files: CSV tables, PNG plots, JSON summary
# ---------------------------------------------------------------------------------------------

def _write_csv(path: Path, rows: list[dict]) -> Path:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _map_panel(fig, ax, grid: Grid, values: np.ndarray, label: str, title: str, path_m=None, **kw):
    """One map on ``grid`` (NaN blank) with its colour bar (returned) and the chassis path."""
    mesh = ax.pcolormesh(grid.x_edges_m, grid.y_edges_m, np.ma.masked_invalid(values), shading="flat", **kw)
    bar = fig.colorbar(mesh, ax=ax, label=label)
    if path_m is not None:
        ax.plot(path_m[:, 0], path_m[:, 1], "k-", lw=0.8, label="chassis path")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    return bar


def plot_assessment(a: CompactionAssessment, out_dir: Path) -> list[Path]:
    """footprint.png, rut_profile.png, stress_depth.png, stress_maps.png and (with a
    precompression stress) risk_maps.png in ``out_dir``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    files = []
    fp, path = a.footprint, a.field.path_m
    fig, ax = plt.subplots(2, 2, figsize=(12, 9))
    never = fp.peak_pressure_Pa <= 0
    _map_panel(fig, ax[0, 0], fp.grid, np.where(never, np.nan, fp.peak_pressure_Pa / 1e3), "kPa",
               "peak contact pressure", path)
    _map_panel(fig, ax[0, 1], fp.grid, fp.mean_pressure_Pa / 1e3, "kPa", "time-mean pressure while loaded", path)
    _map_panel(fig, ax[1, 0], fp.grid, np.where(never, np.nan, fp.contact_time_s), "s", "contact time", path)
    _map_panel(fig, ax[1, 1], fp.grid, np.where(never, np.nan, fp.max_soil_sinkage_m * 1e3), "mm",
               "rut depth = max soil sinkage (elastic soil)", path)
    fig.suptitle(f"footprint on a {fp.grid.cell_m * 100:g} cm grid")
    fig.tight_layout()
    files.append(out_dir / "footprint.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(a.rut.station_m, a.rut.left_m * 1e3, label="left track")
    ax.plot(a.rut.station_m, a.rut.right_m * 1e3, label="right track")
    ax.set_xlabel("distance travelled by the chassis [m]")
    ax.set_ylabel("rut depth = max soil sinkage [mm]")
    ax.set_title("rut depth along the path (elastic soil: maximum sinkage, no permanent rut)", fontsize=9)
    ax.ticklabel_format(useOffset=False)
    ax.legend()
    fig.tight_layout()
    files.append(out_dir / "rut_profile.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 6))
    rows = a.depth_rows()
    ax.plot([r["max_vertical_stress_Pa"] / 1e3 for r in rows], [r["depth_m"] for r in rows], "ko-",
            label="maximum over the ground")
    (xp, yp), (xc, yc) = a.profile_points_m
    ax.plot(a.profile_Pa[:, 0] / 1e3, a.profile_depths_m, "r-", label=f"under the peak ({xp:.2f}, {yp:.2f}) m")
    ax.plot(a.profile_Pa[:, 1] / 1e3, a.profile_depths_m, "b--", label=f"vehicle centre line ({xc:.2f}, {yc:.2f}) m")
    if a.precompression_Pa is not None:
        ax.axvline(a.precompression_Pa / 1e3, color="grey", ls=":", label="precompression stress")
    ax.invert_yaxis()
    ax.set_xlabel("max vertical stress over time sigma_z [kPa]")
    ax.set_ylabel("depth below the contact [m]")
    ax.set_title(f"Froehlich/Soehne, xi = {a.xi:g}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.append(out_dir / "stress_depth.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    n = len(a.stress)
    cmap = ListedColormap(["#4daf4a", "#ffd92f", "#e41a1c"])
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
    kinds = [("stress_maps.png", None)] + ([("risk_maps.png", a.precompression_Pa)] if a.precompression_Pa else [])
    for name, pc in kinds:
        fig, ax = plt.subplots(1, n, figsize=(4.5 * n, 4.2), squeeze=False)
        for axis, m in zip(ax[0], a.stress):
            if pc is None:
                _map_panel(fig, axis, m.grid, m.max_stress_Pa / 1e3, "kPa", f"max sigma_z at {m.depth_m:g} m", path)
            else:
                ratio = m.max_stress_Pa / pc
                risk = np.where(ratio >= NEGLIGIBLE_RATIO, compaction_risk_class(ratio), np.nan)
                bar = _map_panel(fig, axis, m.grid, risk, "risk class", f"risk at {m.depth_m:g} m "
                                 f"(sigma_pc = {pc / 1e3:g} kPa)", path, cmap=cmap, norm=norm)
                bar.set_ticks(range(len(RISK_CLASSES)), labels=RISK_CLASSES)
        fig.suptitle(f"xi = {a.xi:g}; risk low: sigma_z/sigma_pc < 0.5, moderate: < 1, high: >= 1; "
                     f"blank: < {NEGLIGIBLE_RATIO:g}" if pc else f"xi = {a.xi:g}")
        fig.tight_layout()
        files.append(out_dir / name)
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def run_assessment(result_path: str | Path, out_dir: str | Path, xi: float = DEFAULT_XI,
                   depths_m=DEFAULT_DEPTHS_M, precompression_Pa: float | None = None,
                   cell_m: float = DEFAULT_CELL_M, time_stride: int | None = None) -> dict:
    """Assess a result file and write its tables and plots (the ``compaction`` command).

    Writes ``compaction_depths.csv`` (one row per depth), ``rut_profile.csv`` and the plots of
    :func:`plot_assessment` into ``out_dir``; returns the JSON summary (metrics, per-depth
    rows, settings, files).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise CompactionError(str(out_dir), "--out must be a directory (a file of that name exists)")
    result = load_result(result_path)
    a = assess_compaction(result, xi, depths_m, precompression_Pa, cell_m, time_stride, source=str(result_path))
    out.mkdir(parents=True, exist_ok=True)
    rows = a.depth_rows()
    files = [_write_csv(out / "compaction_depths.csv", rows),
             _write_csv(out / "rut_profile.csv", [{"station_m": s, "left_rut_depth_m": l, "right_rut_depth_m": r}
                                                  for s, l, r in zip(a.rut.station_m, a.rut.left_m, a.rut.right_m)])]
    files += plot_assessment(a, out)
    summary = {"result": str(result_path), "xi": a.xi, "depths_m": [m.depth_m for m in a.stress],
               "precompression_Pa": precompression_Pa, "cell_m": cell_m,
               "samples": int(a.field.time_s.size), "metrics": a.metrics(), "depths": rows,
               "risk_classes": {"low": "sigma_z/sigma_pc < 0.5", "moderate": "0.5 <= ratio < 1", "high": "ratio >= 1"},
               "rut_depth_note": RUT_NOTE, "files": [str(f) for f in files]}
    return summary

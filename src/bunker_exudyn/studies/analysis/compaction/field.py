"""The contact field of a run as the compaction assessment reads it: the contact points' forces,
patches and positions over time (:class:`ContactField`), and the ground grid they are binned on.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.schema import InputError, over_memory_budget



DEFAULT_CELL_M = 0.02


class CompactionError(InputError):
    """Bad input to the compaction assessment: one line naming the argument or file."""

    def __init__(self, argument: str, reason: str) -> None:
        super().__init__(f"{argument}: {reason}")
        self.argument = argument
        self.reason = reason


def sample_durations_s(time_s) -> np.ndarray:
    """Time each sample stands for: half the interval to each neighbour (0 for a single sample). [s]"""
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        return np.zeros(t.size)
    edges = np.concatenate(([t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]))
    return np.diff(edges)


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

    def check_memory(self, what: str, arrays: int) -> None:
        """Refuse (CompactionError, one line) a map of ``arrays`` float arrays on this grid that
        exceeds the memory budget (:func:`~bunker_exudyn.schema.memory_budget_bytes`), before
        allocating it: the points of a run spread over 2 km ask for 1e10 cells of 2 cm."""
        reason = over_memory_budget(f"{what} ({self.nx} x {self.ny} cells of {self.cell_m:g} m)",
                                    8.0 * arrays * self.nx * self.ny)
        if reason is not None:
            raise CompactionError("compaction", reason)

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
    if not p.exists():
        raise CompactionError(str(path), "no such result file (expected DIR/result.h5 of a run)")
    try:
        result = Result.from_hdf5(p)
    except (OSError, ValueError, KeyError, TypeError) as exc:  # ValueError: e.g. an attribute that is not UTF-8
        reason = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise CompactionError(str(path), f"not an HDF5 result file ({reason})") from None
    invalid = result.first_invalid_channel()
    if invalid is not None:
        raise CompactionError(str(path), f"not a result file of this toolkit ({invalid})")
    return result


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
    sides = [s for s in TRACK_SIDES if all(f"track_{s}/{n}" in result.channels for n in need)]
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

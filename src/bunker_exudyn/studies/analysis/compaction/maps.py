"""Maps of a contact field on the ground grid: the footprint (pressure, contact time), the rut
(maximum soil sinkage) and the vertical soil stress at depth, maximum over time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bunker_exudyn.physics.soil_stress import DEFAULT_XI, vertical_stress_Pa, vertical_stress_kernel_Pa
from bunker_exudyn.studies.analysis.compaction.field import (
    ContactField, DEFAULT_CELL_M, Grid, bin_contact, sample_durations_s)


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

RUT_NOTE = ("rut depth = maximum soil sinkage a ground cell experienced: the model's Bekker soil "
            "contact is elastic (no plastic memory), so no permanent rut is left behind")


def depth_resolution_m(depth_m: float) -> float:
    """Stress grid cell and largest load sub-patch at a depth: depth x
    :data:`STRESS_RESOLUTION_PER_DEPTH`. [m]"""
    return float(depth_m) * STRESS_RESOLUTION_PER_DEPTH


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
    grid.check_memory("the footprint map", arrays=8)  # 4 accumulators, the mean, contact time, results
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


def rut_profile(fp: Footprint, field: ContactField, ground=None) -> RutProfile:
    """Profile of the rut depth along the chassis path (cross-section per sample): the footprint's
    deepest sinkage, or with ``ground`` (a :class:`~.memory.GroundMemory`, soil with memory) the
    permanent rut the ground kept."""
    path, psi = field.path_m, field.heading_rad
    station = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    rel = field.xy_m - path[:, None, :]
    half = float(np.hypot(*rel[field.loaded].T).max()) if field.loaded.any() else 0.0
    offsets = np.arange(-half - fp.grid.cell_m, half + fp.grid.cell_m, 0.5 * fp.grid.cell_m)
    x = path[:, 0, None] - np.sin(psi)[:, None] * offsets[None, :]
    y = path[:, 1, None] + np.cos(psi)[:, None] * offsets[None, :]
    depth = fp.grid.sample(fp.max_soil_sinkage_m, x, y) if ground is None else \
        ground.sample(ground.permanent_sinkage_m, x, y)
    left = offsets > 0
    return RutProfile(station, depth[:, left].max(axis=1, initial=0.0), depth[:, ~left].max(axis=1, initial=0.0))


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
    kernel = vertical_stress_kernel_Pa(dx[None, :] ** 2 + dy[:, None] ** 2, float(depth_m), np.ones(1), float(xi))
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
    grid.check_memory(f"the stress map at {depth_m:g} m", arrays=4)  # peak, time of the peak, results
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

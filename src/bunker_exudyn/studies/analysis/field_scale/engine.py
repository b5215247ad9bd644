"""The field engine: footprints of the library stamped along the traffic onto the field grid,
passes counted, ruts kept by the soil memory's law, the stress at depth per pass and the bulk
density it leaves (issue 33).

For every sample of the traffic (pose x, y, yaw in the field's local frame, and the library entry
chosen for its speed and turn rate, :mod:`.footprints`) every field cell within the entry's reach
is looked up in the entry's vehicle-frame fields (:class:`StampFields`), which were prepared once
per entry:

* ``max_soil_sinkage_m`` and ``contact_fraction`` of the footprint (a cell under a track);
* sigma_z at each depth: the largest over the footprint's samples (the envelope over the belt's
  phase and the chassis' oscillation) of the Froehlich / Soehne superposition of each sample's
  loads, as in the compaction assessment
  (:func:`~bunker_exudyn.studies.analysis.compaction.maps.cell_load_vertical_stress_Pa`), on the footprint
  grid widened by three depths (the stress beyond it is below 2 % of the peak). A cell on a wheel
  line thus takes the worst phase of the window, where in the full model each cell sees the phase
  the wheel passes it at: the engine's strip peak matches the full model's, its typical cell lies
  above (measured: docs/compaction.md, field scale).

Each field is max-pooled over one field cell before it is sampled at the cell's centre, so a
field cell takes the largest value inside it (a coarse cell does not miss a track or a wheel
between its centres; the pool is a square in the vehicle frame, a rotated field cell covers
slightly more).

Per field cell the engine keeps, with ``gap_s`` without load separating passes (as the soil
memory, :data:`~bunker_exudyn.physics.soil_memory.DEFAULT_PASS_GAP_S`):

* passes (loaded episodes) and the deepest soil sinkage z_u; the permanent rut is the soil
  memory's z_p = z_u - p_u / k_u (Wong 2001 Sec. 2.4.3,
  :func:`~bunker_exudyn.physics.laws.permanent_sinkage`): a later pass at the same load reloads
  along the unloading line and adds no rut; on an elastic soil the rut is 0;
* per depth and pass the largest sigma_z of the pass. When the pass ends the pass is judged
  against the precompression stress the cell had before it (above it: a pass that compacts), the
  compression law (:mod:`bunker_exudyn.physics.soil_compression`) moves the specific volume, and
  the precompression stress becomes max(sigma_pc, sigma_z of the pass) (the stress history of
  SoilFlex, Keller et al. 2007).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bunker_exudyn.jit import compiled
from bunker_exudyn.physics.laws import permanent_sinkage
from bunker_exudyn.physics.soil_compression import specific_volume_after_load, state_at_yield_stress
from bunker_exudyn.physics.soil_stress import DEFAULT_XI
from bunker_exudyn.studies.analysis.compaction.field import Grid
from bunker_exudyn.studies.analysis.compaction.maps import INFLUENCE_DEPTHS, cell_load_vertical_stress_Pa
from bunker_exudyn.studies.analysis.field_scale.footprints import Footprint

#: Stress below this share of an entry's peak at a depth does not open a pass there. [-]
NEGLIGIBLE_STRESS_SHARE = 0.01


@dataclass(frozen=True)
class StampFields:
    """The fields of the library entries, pooled to the field cell, on one padded stack.

    ``x0_m[e]``, ``y0_m[e]``: vehicle-frame corner of entry e's grid, ``shape[e]`` its (ny, nx);
    ``sinkage_m``, ``loaded`` (E, H, W), ``stress_Pa`` (E, D, H, W); ``cell_m`` the footprint
    cell. [m, Pa]
    """

    cell_m: float
    x0_m: np.ndarray
    y0_m: np.ndarray
    shape: np.ndarray
    sinkage_m: np.ndarray
    loaded: np.ndarray
    stress_Pa: np.ndarray
    depths_m: tuple[float, ...]


def pooled(values: np.ndarray, cells: int) -> np.ndarray:
    """Max over a ``cells`` x ``cells`` window centred on every cell (1: unchanged)."""
    if cells <= 1:
        return values
    from scipy.ndimage import maximum_filter
    return maximum_filter(values, size=cells, mode="constant", cval=0.0)


def entry_fields(entry: Footprint, depths_m, xi: float, field_cell_m: float) -> tuple[float, float, list[np.ndarray]]:
    """One entry's grid corner and its fields [sinkage, loaded, stress at each depth] on the
    footprint grid widened by :data:`INFLUENCE_DEPTHS` x the deepest depth, pooled to the field
    cell."""
    c = entry.cell_m
    pad = int(math.ceil(INFLUENCE_DEPTHS * max(depths_m) / c))
    ny, nx = entry.shape
    grid = Grid(c, int(round(entry.x0_m / c)) - pad, int(round(entry.y0_m / c)) - pad, nx + 2 * pad, ny + 2 * pad)
    inner = (slice(pad, pad + ny), slice(pad, pad + nx))
    sinkage = np.zeros(grid.shape)
    sinkage[inner] = entry.max_soil_sinkage_m
    loaded = np.zeros(grid.shape)
    loaded[inner] = entry.contact_fraction > 0.0
    cells = max(1, int(round(field_cell_m / c)))
    fields = [pooled(sinkage, cells), pooled(loaded, cells)]
    load = np.zeros(grid.shape)
    envelopes = [np.zeros(grid.shape) for _ in depths_m]
    for sample in entry.sample_load_N:
        load[inner] = sample
        for envelope, depth in zip(envelopes, depths_m):
            np.maximum(envelope, cell_load_vertical_stress_Pa(grid, load, float(depth), xi), out=envelope)
    for stress in envelopes:
        stress[stress < NEGLIGIBLE_STRESS_SHARE * stress.max(initial=0.0)] = 0.0
        fields.append(pooled(stress, cells))
    return grid.i0 * c, grid.j0 * c, fields


def stamp_fields(entries: list[Footprint], depths_m, xi: float = DEFAULT_XI, field_cell_m: float = 0.1) -> StampFields:
    """:class:`StampFields` of the entries (one common footprint cell)."""
    cells = {round(e.cell_m, 12) for e in entries}
    if len(cells) != 1:
        raise ValueError("stamp_fields: the entries' footprint cells differ")
    prepared = [entry_fields(e, depths_m, xi, field_cell_m) for e in entries]
    h = max(f[2][0].shape[0] for f in prepared)
    w = max(f[2][0].shape[1] for f in prepared)
    E, D = len(entries), len(depths_m)
    sink, loaded, stress = np.zeros((E, h, w)), np.zeros((E, h, w)), np.zeros((E, D, h, w))
    shape = np.zeros((E, 2), dtype=np.int64)
    for e, (_, _, fields) in enumerate(prepared):
        ny, nx = fields[0].shape
        shape[e] = (ny, nx)
        sink[e, :ny, :nx], loaded[e, :ny, :nx] = fields[0], fields[1]
        for d in range(D):
            stress[e, d, :ny, :nx] = fields[2 + d]
    return StampFields(entries[0].cell_m, np.array([p[0] for p in prepared]), np.array([p[1] for p in prepared]),
                       shape, sink, loaded, stress, tuple(float(d) for d in depths_m))


@dataclass(frozen=True)
class FieldGrid:
    """The field's cells in its local frame: cell (j, i) (arrays [y, x]) covers
    x in [x0 + i c, x0 + (i + 1) c), y likewise. [m]"""

    x0_m: float
    y0_m: float
    cell_m: float
    nx: int
    ny: int

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    @property
    def x_edges_m(self) -> np.ndarray:
        return self.x0_m + np.arange(self.nx + 1) * self.cell_m

    @property
    def y_edges_m(self) -> np.ndarray:
        return self.y0_m + np.arange(self.ny + 1) * self.cell_m

    @property
    def x_centres_m(self) -> np.ndarray:
        return self.x0_m + (np.arange(self.nx) + 0.5) * self.cell_m

    @property
    def y_centres_m(self) -> np.ndarray:
        return self.y0_m + (np.arange(self.ny) + 0.5) * self.cell_m

    def cell_index(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """(i, j) of the cells holding the points; may lie outside the grid."""
        return (np.floor((np.asarray(x_m, dtype=float) - self.x0_m) / self.cell_m).astype(np.int64),
                np.floor((np.asarray(y_m, dtype=float) - self.y0_m) / self.cell_m).astype(np.int64))

    def sample(self, values: np.ndarray, x_m, y_m, outside):
        """Value of the cell holding each point (``outside`` off the grid)."""
        i, j = self.cell_index(x_m, y_m)
        ok = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        out = np.full(np.shape(i), outside, dtype=np.asarray(values).dtype)
        out[ok] = values[j[ok], i[ok]]
        return out


@dataclass(frozen=True)
class CellLaw:
    """Per field cell: the compression law's parameters (by the cell's soil class) and the
    starting state. Arrays (ny, nx); cells outside the field have ``inside`` False."""

    inside: np.ndarray
    N: np.ndarray
    lam: np.ndarray
    kap: np.ndarray
    kap2: np.ndarray
    m: np.ndarray
    precompression_Pa: np.ndarray
    specific_volume: np.ndarray


@dataclass
class FieldState:
    """What the traffic did to every field cell (arrays (ny, nx), per depth (D, ny, nx))."""

    passes: np.ndarray
    max_soil_sinkage_m: np.ndarray
    peak_stress_Pa: np.ndarray
    precompression_Pa: np.ndarray
    specific_volume: np.ndarray
    compacting_passes: np.ndarray
    worst_ratio: np.ndarray


@compiled
def initial_states(precompression_Pa, N, lam, kap, m, inside):
    """Specific volume per cell whose yield stress is the cell's precompression stress (the
    law's :func:`~bunker_exudyn.physics.soil_compression.state_at_yield_stress`); 1 outside."""
    out = np.ones(precompression_Pa.shape)
    for j in range(out.shape[0]):
        for i in range(out.shape[1]):
            if inside[j, i]:
                out[j, i] = state_at_yield_stress(precompression_Pa[j, i], N[j, i], lam[j, i], kap[j, i], m[j, i])
    return out


@compiled
def permanent_ruts(max_sinkage_m, k_soil, n, k0, a_u):
    """The soil memory's rut z_p per cell from its deepest sinkage and its soil's Bekker k, n and
    unloading k_0, A_u (:func:`~bunker_exudyn.physics.laws.permanent_sinkage`). [m]"""
    out = np.zeros(max_sinkage_m.shape)
    for j in range(out.shape[0]):
        for i in range(out.shape[1]):
            out[j, i] = permanent_sinkage(max_sinkage_m[j, i], k_soil[j, i], n[j, i], k0[j, i], a_u[j, i])
    return out


@compiled
def _close_pass(j, i, episode_max, precompression, volume, compacting, worst, N, lam, kap, kap2, m):
    for d in range(episode_max.shape[0]):
        s = episode_max[d, j, i]
        if s <= 0.0:
            continue
        ratio = s / precompression[d, j, i]
        if ratio > worst[d, j, i]:
            worst[d, j, i] = ratio
        if s > precompression[d, j, i]:
            compacting[d, j, i] += 1
            precompression[d, j, i] = s
        volume[d, j, i] = specific_volume_after_load(s, volume[d, j, i], N[j, i], lam[j, i], kap[j, i], kap2[j, i], m[j, i])
        episode_max[d, j, i] = 0.0


@compiled
def stamp_traffic(t, x, y, yaw, entry, fx0, fy0, fshape, fcell, sink, loaded, stress,
                  gx0, gy0, gcell, inside, gap_s, N, lam, kap, kap2, m,
                  passes, zmax, peak, precompression, volume, compacting, worst):
    """Stamp every traffic sample (module text); the state arrays are updated in place.

    t, x, y, yaw (K,): sample time [s], pose in the field's local frame [m, rad]; entry (K,):
    library entry per sample (-1: none). fx0, fy0, fshape, fcell, sink, loaded, stress: the
    :class:`StampFields`. gx0, gy0, gcell: the field grid's lower-left corner and cell [m];
    inside (ny, nx) the field mask. The law's parameters per cell; then the state."""
    ny, nx = inside.shape
    D = stress.shape[1]
    last_loaded = np.full((ny, nx), -1e300)
    last_seen = np.full((ny, nx), -1e300)
    episode_max = np.zeros((D, ny, nx))
    for k in range(t.size):
        e = entry[k]
        if e < 0:
            continue
        c, s = math.cos(yaw[k]), math.sin(yaw[k])
        h, w = fshape[e, 0], fshape[e, 1]
        u0, v0 = fx0[e], fy0[e]
        u1, v1 = u0 + w * fcell, v0 + h * fcell
        xmin, xmax, ymin, ymax = 1e300, -1e300, 1e300, -1e300
        for cu in (u0, u1):
            for cv in (v0, v1):
                wx = x[k] + c * cu - s * cv
                wy = y[k] + s * cu + c * cv
                xmin, xmax = min(xmin, wx), max(xmax, wx)
                ymin, ymax = min(ymin, wy), max(ymax, wy)
        i0 = max(0, int(math.floor((xmin - gx0) / gcell)))
        i1 = min(nx - 1, int(math.floor((xmax - gx0) / gcell)))
        j0 = max(0, int(math.floor((ymin - gy0) / gcell)))
        j1 = min(ny - 1, int(math.floor((ymax - gy0) / gcell)))
        for j in range(j0, j1 + 1):
            cy = gy0 + (j + 0.5) * gcell - y[k]
            for i in range(i0, i1 + 1):
                if not inside[j, i]:
                    continue
                cx = gx0 + (i + 0.5) * gcell - x[k]
                u = c * cx + s * cy
                v = -s * cx + c * cy
                a = int(math.floor((u - u0) / fcell))
                b = int(math.floor((v - v0) / fcell))
                if a < 0 or a >= w or b < 0 or b >= h:
                    continue
                touched = False
                for d in range(D):
                    if stress[e, d, b, a] > 0.0:
                        touched = True
                if not touched and loaded[e, b, a] <= 0.0:
                    continue
                if t[k] - last_seen[j, i] > gap_s:
                    _close_pass(j, i, episode_max, precompression, volume, compacting, worst, N, lam, kap, kap2, m)
                last_seen[j, i] = t[k]
                for d in range(D):
                    sd = stress[e, d, b, a]
                    if sd > episode_max[d, j, i]:
                        episode_max[d, j, i] = sd
                    if sd > peak[d, j, i]:
                        peak[d, j, i] = sd
                if loaded[e, b, a] > 0.0:
                    if t[k] - last_loaded[j, i] > gap_s:
                        passes[j, i] += 1
                    last_loaded[j, i] = t[k]
                    if sink[e, b, a] > zmax[j, i]:
                        zmax[j, i] = sink[e, b, a]
    for j in range(ny):
        for i in range(nx):
            _close_pass(j, i, episode_max, precompression, volume, compacting, worst, N, lam, kap, kap2, m)


def run_engine(t, x, y, yaw, entry, fields: StampFields, grid: FieldGrid, law: CellLaw, gap_s: float) -> FieldState:
    """Stamp the traffic onto ``grid`` (its cells must match ``law``'s arrays) and return the
    :class:`FieldState`."""
    D = len(fields.depths_m)
    shape = grid.shape
    state = FieldState(np.zeros(shape, dtype=np.int64), np.zeros(shape), np.zeros((D,) + shape),
                       np.repeat(law.precompression_Pa[None], D, axis=0).astype(float),
                       np.repeat(law.specific_volume[None], D, axis=0).astype(float),
                       np.zeros((D,) + shape, dtype=np.int64), np.zeros((D,) + shape))
    f64 = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
    stamp_traffic(f64(t), f64(x), f64(y), f64(yaw), np.ascontiguousarray(entry, dtype=np.int64),
                  f64(fields.x0_m), f64(fields.y0_m), np.ascontiguousarray(fields.shape, dtype=np.int64),
                  float(fields.cell_m), f64(fields.sinkage_m), f64(fields.loaded), f64(fields.stress_Pa),
                  float(grid.x0_m), float(grid.y0_m), float(grid.cell_m),
                  np.ascontiguousarray(law.inside, dtype=np.bool_), float(gap_s),
                  f64(law.N), f64(law.lam), f64(law.kap), f64(law.kap2), f64(law.m),
                  state.passes, state.max_soil_sinkage_m, state.peak_stress_Pa, state.precompression_Pa,
                  state.specific_volume, state.compacting_passes, state.worst_ratio)
    return state

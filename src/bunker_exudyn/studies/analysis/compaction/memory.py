"""The ground's memory in the compaction assessment: permanent ruts, passes and the loading
history per node, read from the ``terrain/*`` maps of a run on a soil with memory
(:mod:`bunker_exudyn.physics.soil_memory`), and the stress history of an earlier pass that
raises the soil's precompression stress for the next one.

On a soil with memory the rut is what the ground keeps after the track has passed
(``terrain/permanent_sinkage_m``), not the deepest elastic sinkage; a node loaded again
(``terrain/passes`` >= 2) reloads along its unloading line before it sinks further.
Accumulated state for the risk of a later pass: a soil layer already loaded to sigma_z by an
earlier pass only compacts further where the new stress exceeds that, so the precompression
stress of a cell becomes max(sigma_pc, sigma_z of the earlier passes) (the stress-history
concept of Keller et al., SoilFlex, Soil Till. Res. 93 (2007) 391-411: the precompression stress
is the largest stress the soil has carried).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bunker_exudyn.io.results import Result

#: The rut note of a run on a soil with memory.
MEMORY_RUT_NOTE = ("rut depth = permanent sinkage the ground kept after the track passed (soil with memory: "
                   "terrain/permanent_sinkage_m of the run)")


@dataclass(frozen=True)
class GroundMemory:
    """The ``terrain/*`` maps of a run (node grid ``x_m`` x ``y_m``, arrays (ny, nx)).

    Attributes
    ----------
    x_m, y_m : ndarray
        Node positions. [m]
    permanent_sinkage_m, max_soil_sinkage_m : ndarray
        The rut z_p and the deepest soil sinkage z_u per node. [m]
    passes : ndarray
        Passes over each node. [-]
    peak_pressure_per_pass_Pa : ndarray (passes kept, ny, nx)
        Peak static contact pressure of each pass. [Pa]
    """

    x_m: np.ndarray
    y_m: np.ndarray
    permanent_sinkage_m: np.ndarray
    max_soil_sinkage_m: np.ndarray
    passes: np.ndarray
    peak_pressure_per_pass_Pa: np.ndarray

    @classmethod
    def of(cls, result: Result, group: str = "terrain") -> "GroundMemory | None":
        """The maps of ``result`` (``group``: ``terrain`` for the final state, ``terrain/snapshot_<k>``
        for a snapshot), or None for a run without memory (elastic soil)."""
        names = tuple(f"{group}/{leaf}" for leaf in ("x_m", "y_m", "permanent_sinkage_m", "max_soil_sinkage_m",
                                                    "passes", "peak_pressure_per_pass_Pa"))
        if not all(name in result.channels for name in names):
            return None
        return cls(*(np.asarray(result[name], dtype=float) for name in names))

    @property
    def cell_m(self) -> float:
        return float(self.x_m[1] - self.x_m[0]) if self.x_m.size > 1 else 0.0

    def sample(self, values: np.ndarray, x_m, y_m) -> np.ndarray:
        """``values`` (a node map) at the nearest node of each point; 0 off the grid."""
        if self.x_m.size < 2 or self.y_m.size < 2:
            return np.zeros(np.shape(x_m))
        i = np.rint((np.asarray(x_m, float) - self.x_m[0]) / self.cell_m).astype(np.int64)
        j = np.rint((np.asarray(y_m, float) - self.y_m[0]) / self.cell_m).astype(np.int64)
        inside = (i >= 0) & (i < self.x_m.size) & (j >= 0) & (j < self.y_m.size)
        out = np.zeros(np.shape(i), dtype=float)
        out[inside] = values[j[inside], i[inside]]
        return out

    def metrics(self) -> dict[str, float]:
        """Flat metrics: deepest and mean permanent rut over the loaded nodes, the most passes,
        and the ground area passed once and at least twice. [m], [-], [m^2]"""
        loaded = self.max_soil_sinkage_m > 0.0
        area = self.cell_m ** 2
        rut = self.permanent_sinkage_m[loaded]
        return {"permanent_rut_max_m": float(rut.max(initial=0.0)),
                "permanent_rut_mean_m": float(rut.mean()) if rut.size else 0.0,
                "max_passes": float(self.passes.max(initial=0.0)),
                "area_passed_once_m2": float((self.passes == 1.0).sum() * area),
                "area_passed_twice_or_more_m2": float((self.passes >= 2.0).sum() * area)}

    def rows(self) -> list[dict[str, float]]:
        """One row per loaded node: position, passes, rut, deepest sinkage, peak pressure per pass."""
        j, i = np.nonzero(self.max_soil_sinkage_m > 0.0)
        kept = self.peak_pressure_per_pass_Pa.shape[0]
        rows = []
        for a, b in zip(j.tolist(), i.tolist()):
            row = {"x_m": float(self.x_m[b]), "y_m": float(self.y_m[a]), "passes": int(self.passes[a, b]),
                   "permanent_rut_m": float(self.permanent_sinkage_m[a, b]),
                   "max_soil_sinkage_m": float(self.max_soil_sinkage_m[a, b])}
            row.update({f"peak_pressure_pass_{k + 1}_Pa": float(self.peak_pressure_per_pass_Pa[k, a, b])
                        for k in range(kept)})
            rows.append(row)
        return rows

"""What a sweep varies and how it is sampled: grid, zip, Latin hypercube, Sobol (scipy.stats.qmc).
"""
from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np


@dataclasses.dataclass(frozen=True)
class Variable:
    """One varied quantity of a sweep.

    Attributes
    ----------
    path : str
        Study option, ``soil.<field>`` or vehicle parameter path. [-]
    target : str
        ``"option"``, ``"soil"`` or ``"vehicle"``. [-]
    values : tuple or None
        Explicit values. [unit of the quantity]
    bounds : tuple of float or None
        Range (lo, hi). [unit of the quantity]
    count : int or None
        Grid / zip levels over the range. [-]
    scale : str
        ``"linear"`` or ``"log"``. [-]
    integer : bool
        Integer quantity (levels and samples rounded). [-]
    """

    path: str
    target: str
    values: tuple | None = None
    bounds: tuple[float, float] | None = None
    count: int | None = None
    scale: str = "linear"
    integer: bool = False

    def levels(self) -> tuple:
        """Values of a grid or zip sweep. [unit of the quantity]"""
        if self.values is not None:
            return self.values
        lo, hi = self.bounds
        x = np.geomspace(lo, hi, self.count) if self.scale == "log" else np.linspace(lo, hi, self.count)
        return tuple(int(v) for v in np.round(x)) if self.integer else tuple(float(v) for v in x)

    def at(self, u: np.ndarray) -> list:
        """Values at unit-cube coordinates ``u`` in [0, 1) (Latin hypercube, Sobol). [unit of the quantity]"""
        u = np.asarray(u, dtype=float)
        if self.values is not None:
            k = len(self.values)
            return [self.values[i] for i in np.minimum((u * k).astype(int), k - 1)]
        lo, hi = self.bounds
        if self.integer:  # uniform over the integers lo..hi
            return [int(v) for v in np.minimum(np.floor(lo + u * (hi - lo + 1)), hi)]
        if self.scale == "log":
            return [float(v) for v in np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))]
        return [float(v) for v in lo + u * (hi - lo)]


def unit_samples(method: str, dimensions: int, samples: int, seed: int) -> np.ndarray:
    """Points in the unit cube [0, 1)^d from ``scipy.stats.qmc``.

    Parameters
    ----------
    method : str
        ``"latin-hypercube"`` (one sample in each of ``samples`` equal strata of every
        dimension) or ``"sobol"`` (scrambled, ``samples`` a power of 2). [-]
    dimensions, samples, seed : int
        Dimension d, number of points, seed of the scrambling / permutations. [-]

    Returns
    -------
    ndarray
        (samples, dimensions). [-]
    """
    from scipy.stats import qmc
    engine_type = qmc.LatinHypercube if method == "latin-hypercube" else qmc.Sobol
    try:  # SciPy >= 1.15 names the seed `rng`
        engine = engine_type(d=dimensions, rng=seed)
    except TypeError:
        engine = engine_type(d=dimensions, seed=seed)
    if method == "sobol":
        return engine.random_base2(int(round(math.log2(samples))))
    return engine.random(samples)


def sample_points(variables: Sequence[Variable], method: str, samples: int | None = None,
                  seed: int = 0) -> list[dict[str, Any]]:
    """The points of a sweep: one dict path -> value each (see the module docstring).

    Parameters
    ----------
    variables : sequence of Variable
    method : str
        One of :data:`~bunker_exudyn.studies.runs.sweep.spec.METHODS`. [-]
    samples : int or None
        Number of points for latin-hypercube and sobol. [-]
    seed : int
        Seed for latin-hypercube and sobol. [-]
    """
    paths = [v.path for v in variables]
    if method == "grid":
        rows = itertools.product(*(v.levels() for v in variables))
    elif method == "zip":
        rows = zip(*(v.levels() for v in variables))
    else:
        u = unit_samples(method, len(variables), samples, seed)
        rows = zip(*(v.at(u[:, j]) for j, v in enumerate(variables)))
    return [dict(zip(paths, row)) for row in rows]

"""Memory budgets (issue 18, class 4): a terrain grid or a compaction map whose estimated memory
exceeds the budget is refused in one line before anything is allocated; the budget is set by
BUNKER_EXUDYN_MEMORY_BUDGET_GB, and a bad value of it is itself bad input."""
from __future__ import annotations

import time

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import GridTerrain, TerrainError
from bunker_exudyn.schema import MEMORY_BUDGET_VARIABLE, InputError, memory_budget_bytes
from bunker_exudyn.studies.analysis import compaction as cp


def _grid(n: int) -> GridTerrain:
    axis = np.linspace(0.0, 10.0, n)
    return GridTerrain(axis, axis, np.zeros((n, n)), (load_soil("sandy_loam_paper"),), name="g")


def test_a_grid_over_the_budget_is_refused_and_the_variable_raises_it(monkeypatch):
    monkeypatch.setenv(MEMORY_BUDGET_VARIABLE, "0.01")  # 10 MiB: 300 x 300 nodes need about 23 MiB
    with pytest.raises(TerrainError, match=r"300 x 300 nodes would need about 0\.02\d* GiB.*BUNKER_EXUDYN_MEMORY_BUDGET_GB"):
        _grid(300)
    _grid(100)  # 2.6 MiB: fits
    monkeypatch.setenv(MEMORY_BUDGET_VARIABLE, "1")
    _grid(300)


@pytest.mark.parametrize("value", ["lots", "0", "-1", "nan", "1e9"])
def test_a_bad_budget_value_is_bad_input(monkeypatch, value):
    monkeypatch.setenv(MEMORY_BUDGET_VARIABLE, value)
    with pytest.raises(InputError, match=MEMORY_BUDGET_VARIABLE):
        memory_budget_bytes()


def test_compaction_of_points_spread_over_2_km_is_refused_at_once():
    """Two patches 2 km apart ask for a footprint of 1e5 x 1 cells of 2 cm and stress maps of
    1e10 cells: refused within a second instead of allocating 75 GB."""
    t = np.array([0.0, 1.0])
    xy = np.zeros((2, 1, 1, 2))
    xy[1, 0, 0] = (2000.0, 2000.0)
    tracks = {"left": {"xy_m": xy, "pressure_Pa": np.full((2, 1, 1), 5e4), "area_m2": np.full((1, 1), 0.01)}}
    result = cp.result_from_patches(t, tracks)
    start = time.perf_counter()
    with pytest.raises(cp.CompactionError, match="would need about .* GiB, above the memory budget"):
        cp.assess_compaction(result)
    assert time.perf_counter() - start < 5.0  # refused from the estimate, not after allocating

"""Issue 33's check of the field engine against the full model (marked ``slow``: about 12 min on
one core; ``pytest -m slow tests/validation/test_field_engine.py``; with
``BUNKER_FIELD_RUNS=DIR`` the completed runs in DIR are used, the missing ones made there).

The bounds are the issue's: permanent rut within 10 %, peak sigma_z at 0.1 and 0.3 m within 15 %,
the trafficked cells the same within one cell width (at most 0.5 % of them farther, a margin
for the odd edge cell: one of 813 in the right U-turn)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from bunker_exudyn.studies.analysis.field_scale.check import CHECK_RUNS, check_library, check_run

pytestmark = pytest.mark.slow
pytest.importorskip("rasterio")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    given = os.environ.get("BUNKER_FIELD_RUNS")
    return Path(given) if given else tmp_path_factory.mktemp("field_runs")


@pytest.mark.parametrize("name", list(CHECK_RUNS))
def test_engine_against_the_full_model(runs, name):
    c = check_run(runs, name, check_library(runs))
    assert c.rut_m[0] == pytest.approx(c.rut_m[1], rel=0.10)
    assert c.depths_m == (0.1, 0.3)
    for engine, full in c.peak_stress_Pa:
        assert engine == pytest.approx(full, rel=0.15)
    assert max(c.cells_farther_than_one) <= 0.005 * min(c.trafficked_cells)

"""Issue 31: the physical profile's terrain-normal force is the gradient of its stored energy, so
the account's terrain-normal dissipation never falls (split from test_energy_balance.py so that
the test workers share the energy tests)."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.simulation.study import Study, straight_inputs

#: long: scheduled first among the slower tiers (tests/conftest.py), the physical profile on the floor, about 30 s on CI
pytestmark = pytest.mark.long


@pytest.mark.parametrize("soil", ["linoleum", "sandy_loam_paper"])
def test_the_physical_ground_law_never_generates_energy(params, soil):
    """With the physical profile the terrain's normal force is the gradient of its stored energy
    plus its damping (issue 31; docs/terramechanics.md §9), so its loss is the damping's power,
    which the account books directly (docs/energy.md): the cumulative terrain-normal dissipation
    never decreases, on the floor and on the sandy loam, not by a single sample (sums of
    non-negative terms; before, the books' difference dipped by up to 0.04 J per sample on the
    floor, the trapezoid's error on the rubber's kHz contact, which now shows in the balance
    residual). The sandy loam takes a real share of the drive work; the authors' law, measured
    the same way (vertical sinkage, force along the element's normal), generates energy: -1.3 %
    of the drive work in this acceleration on the floor."""
    # short: the monotony is the booking's (a sum of non-negative terms, its law checked in
    # tests/unit/test_physical_ground.py); the floor is the slower case (the physical profile's
    # light rubber there takes 0.5 ms steps, about 70 CPU s per simulated s while accelerating);
    # on the floor the drive starts 0.05 s after the drop, the rubber still ringing (the books
    # must stay monotone through that too; 16.6 s against 25.6 s with 0.15 s of settling)
    duration, settle = (0.1, 0.05) if soil == "linoleum" else (0.25, 0.15)
    study = Study("straight", params.with_profile("physical"), FlatTerrain(load_soil(soil)),
                  straight_inputs(10.0, duration, start_s=0.0), duration_s=duration, settle_s=settle,
                  record_element_fields=False)
    r = study.run()
    assert r.completed, r.status
    lost = r["energy/dissipated_terrain_normal_J"]
    work = r["energy/drive_work_J"].sum(axis=1)
    assert np.diff(lost).min() >= 0.0
    if soil != "linoleum":
        assert lost[-1] - lost[0] > 0.01 * (work[-1] - work[0])  # the soil takes a real share

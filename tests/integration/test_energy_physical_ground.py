"""Issue 31: the physical profile's terrain-normal force is the gradient of its stored energy, so
the account's terrain-normal dissipation never falls (split from test_energy_balance.py so that
the test workers share the energy tests)."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.simulation.study import Study, straight_inputs


@pytest.mark.parametrize("soil", ["linoleum", "sandy_loam_paper"])
def test_the_physical_ground_law_never_generates_energy(params, soil):
    """With the physical profile the terrain's normal force is the gradient of its stored energy
    (issue 31; docs/terramechanics.md §9). On the sandy loam the cumulative terrain-normal
    dissipation never decreases beyond 1e-3 J per sample (measured over 2 s: at most 1.4e-5 J; the
    authors' law: 0.6 J). On the floor the rubber's contact is too stiff for the 2 ms step to resolve
    (element modes of kHz), so the account's quadrature of the contact events shows: the bound is
    that of every other mechanism in test_every_mechanism_dissipates, 0.5 % of the drive work
    (measured in this 0.25 s acceleration: -0.24 %, over 2.5 s of straight driving -0.02 %; the authors'
    ground law: -1.3 % in this acceleration with the authors' profile, -0.85 % over the 2.5 s with
    the physical profile's drive)."""
    duration = 0.25 if soil == "linoleum" else 0.4  # the floor is the slower case (4.6 Newton iterations per step)
    study = Study("straight", params.with_profile("physical"), FlatTerrain(load_soil(soil)),
                  straight_inputs(10.0, duration, start_s=0.0), duration_s=duration, settle_s=0.3,
                  record_element_fields=False)
    r = study.run()
    assert r.completed, r.status
    lost = r["energy/dissipated_terrain_normal_J"]
    work = r["energy/drive_work_J"].sum(axis=1)
    if soil == "linoleum":
        assert (lost - lost[0]).min() >= -0.005 * (work[-1] - work[0])
    else:
        assert np.diff(lost).min() >= -1e-3
        assert lost[-1] - lost[0] > 0.01 * (work[-1] - work[0])  # the soil takes a real share

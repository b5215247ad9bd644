"""Issue 16: the drive torque and power do not depend on the solver step once Newton has converged
(straight driving on linoleum; a file of its own, so that the two runs go to another test worker
than the energy account's)."""
from __future__ import annotations

import pytest

from bunker_exudyn.io.results import source_sha256
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.simulation.energy import energy_summary
from bunker_exudyn.simulation.settling import SettleCache, settle_key
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, straight_inputs

#: long: scheduled first among the slower tiers (tests/conftest.py), 0.3 s of settling and two drives of 0.6 s at Newton 1e-6, about 45 s on CI
pytestmark = pytest.mark.long


def test_drive_power_and_torque_do_not_depend_on_the_step(params, tmp_path):
    """Issue 16: with Newton converged (relative tolerance 1e-6), h = 1 and 2 ms give the same
    mean drive power and torque to 3 % (straight at 10 rad/s, 0.3 s of settling and 0.6 s of
    driving, window t >= 0.35 s; measured 1.05 % with both drives from the state settled at 1 ms,
    1.26 % when each step settled itself; with 0.8 s and t >= 0.5 s 1.4 %, 2.0 % for t >= 0.6 s:
    shortened for the suite's time, issues 35 and 32). The torque is the drive
    work over the sprocket's rotation. At the default tolerance 1e-4 the Newton error of the 2 ms
    step adds 7-9 % (docs/energy.md), which this check would catch."""
    summaries, cache, kept = [], SettleCache(tmp_path / "settled"), None
    for step_s in (1e-3, 2e-3):
        study = Study("straight", params, FlatTerrain(load_soil("linoleum")), straight_inputs(10.0, 0.6, start_s=0.0),
                      duration_s=0.6, settle_s=0.3, record_element_fields=False,
                      solver=SolverSettings(step_s=step_s, newton_relative_tolerance=1e-6))
        key = settle_key(study, source_sha256())
        if kept is not None:  # both drives start from the state settled at 1 ms: the step's
            # effect on the drive alone, and one settling less (the key holds the solver)
            assert cache.put(key, cache.get(kept)) is None
        r = study.run(settle_cache=cache)
        assert r.completed, r.status
        assert r.attributes["settled_state"].startswith("computed" if kept is None else "restored")
        kept = key
        summaries.append(energy_summary(r.channels, r["time_s"] >= 0.35, r.attributes["total_mass_kg"]
                                        * params.environment.gravity_m_per_s2))
    one, two = summaries
    for key in ("mean_drive_power_W", "mean_drive_torque_N_m"):
        assert two[key] == pytest.approx(one[key], rel=0.03), key
    # about 11 N m per side (docs/energy.md), not the hundreds issue 16 found
    assert 5.0 < one["mean_drive_torque_N_m"]["right"] < 20.0

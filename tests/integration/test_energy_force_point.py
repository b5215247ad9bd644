"""Issue 30: with the roller-belt force under the wheel centre (``roller_contact.force_point =
"wheel_centre"``, the authors' code) the energy books close and the drive power does not depend
on the step at the default solver settings; with the force at the step's anchor (the default)
the books keep the contact's lag (docs/energy.md, "The residual is the contact's lag")."""
from __future__ import annotations

import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.simulation.energy import energy_summary
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, straight_inputs

#: long: scheduled first among the slower tiers (tests/conftest.py), about 25 s on CI
pytestmark = pytest.mark.long


def _straight(params, step_s: float):
    """0.3 s of settling and 0.6 s of straight driving at 10 rad/s on linoleum at the default
    Newton tolerance, N = 40: (energy summary over t >= 0.35 s, balance residual / drive work at
    the end). Shortened from 0.8 s and N = 80 for the suite's time (issues 35 and 32). The
    coarser belt is the harder case for the force point: its wheels meet the polygon's corners
    at twice the pitch (at N = 40 the anchored force point's drive power moves 7.3 % between
    h = 1 and 2 ms at tolerance 1e-6, at N = 80 1.3 %)."""
    study = Study("straight", params, FlatTerrain(load_soil("linoleum")), straight_inputs(10.0, 0.6, start_s=0.0),
                  duration_s=0.6, elements_per_track=40, settle_s=0.3, record_element_fields=False,
                  solver=SolverSettings(step_s=step_s))
    r = study.run()
    assert r.completed, r.status
    work = r["energy/drive_work_J"].sum(axis=1)
    summary = energy_summary(r.channels, r["time_s"] >= 0.35, r.attributes["total_mass_kg"]
                             * params.environment.gravity_m_per_s2)
    return summary, float(r["energy/balance_residual_J"][-1] / work[-1])


def test_force_under_the_wheel_centre_closes_the_books_at_the_default_step(params):
    """Force under the wheel centre, tolerance 1e-4: h = 1 and 2 ms give the same mean drive power
    to 3 % (issue 30's criterion; measured here 0.37 %, at N = 80 1.1 %; bench/energy.py measured
    0.7 % over 1.5 s at N = 80) and the balance residual at 2 ms is within 1.5 % of the drive work
    (measured here +0.13 %, at N = 80 -0.19 %; over 4 s at N = 80: -0.81 %).
    At the step's anchor (the default) the N = 80 run leaves +2.28 % (over 4 s: +4.09 %, the lag's
    work; docs/energy.md): that contrast is the bench's (bench/energy.py), no longer run here for
    the suite's time."""
    centred = params.replace_values({"roller_contact.force_point": "wheel_centre"})
    (one, _), (two, residual) = _straight(centred, 1e-3), _straight(centred, 2e-3)
    for side in ("right", "left"):
        assert two["mean_drive_power_W"][side] == pytest.approx(one["mean_drive_power_W"][side], rel=0.03)
    assert abs(residual) <= 0.015, residual

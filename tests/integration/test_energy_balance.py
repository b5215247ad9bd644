"""The energy account of a run (src/bunker_exudyn/simulation/energy.py): straight driving on linoleum, 0.3 s
of settling and 0.6 s at 10 rad/s (acceleration, then ~0.3 s steady), and a drop onto the
ground (the closed form of energy conservation).

Checks: the books close (residual = the solver's energy error, bounded below); every
mechanism's dissipation is >= 0 except the terrain normal contact's (the authors' law is not
conservative, bounded below); the account gives plausible drive torques (tens of N m, not the
hundreds of issue 16); the channels are written to HDF5 and summarised.
"""
from __future__ import annotations

import h5py
import numpy as np
import pytest
from result_tree import loads_as_a_tree  # tests/result_tree.py

from shared_runs import shared_result, straight_on_the_floor  # tests/shared_runs.py
from bunker_exudyn.simulation.energy import MECHANISMS
from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.runner import Runner, build_model
from bunker_exudyn.simulation.study import rest_inputs
from bunker_exudyn.studies.runs.registry import summarise
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.model.vehicle import Pose


@pytest.fixture(scope="module")
def run(params, tmp_path_factory):
    study = straight_on_the_floor(params)  # tests/shared_runs.py: test_straight.py reads the same run
    result = shared_result(study, tmp_path_factory)
    assert result.completed, result.status
    return study, result


def test_the_books_close(run):
    """|residual| <= 4 % of the drive work (settling and 0.6 s of driving). The residual is the
    solver's energy error, not a missing term: it falls with the Newton tolerance and the step
    (measured on this run in steady state: 4.7 % at the defaults h = 2 ms, tol 1e-4; 3.2 % at tol
    1e-6; 1.7 % at h = 0.5 ms, tol 1e-6; docs/energy.md), and measured 2.3 % for this window."""
    _, r = run
    work = r["energy/drive_work_J"].sum(axis=1)
    residual = r["energy/balance_residual_J"]
    assert work[-1] > 100.0
    assert abs(residual[-1]) <= 0.04 * work[-1]
    # the balance as the channels give it (the residual channel is what the books leave)
    change = (r["energy/kinetic_J"][-1] + r["energy/potential_J"][-1]
              - r["energy/kinetic_J"][0] - r["energy/potential_J"][0])
    lost = sum(r[f"energy/dissipated_{m}_J"][-1] - r[f"energy/dissipated_{m}_J"][0] for m in MECHANISMS)
    assert (work[-1] - work[0]) - change - lost == pytest.approx(residual[-1] - residual[0], abs=1e-6)


def test_every_mechanism_dissipates(run):
    """Cumulative dissipation >= 0 at every sample, to 0.5 % of the drive work (the quadrature
    of stiff contact events). The terrain normal contact is the exception: the authors' law
    takes the sinkage vertically but pushes along the element normal, which is not a
    conservative spring on a tilted element; measured -1.3 % of the drive work here (acceleration,
    the belt pitching), -0.1 W of 215 W in steady driving; bounded by 3 %."""
    _, r = run
    work = r["energy/drive_work_J"].sum(axis=1)[-1]
    for m in MECHANISMS:
        lost = r[f"energy/dissipated_{m}_J"]
        floor = -0.03 * work if m == "terrain_normal" else -0.005 * work
        assert lost.min() >= floor, m
    for m in ("belt_bushings", "roller_belt", "terrain_shear", "suspension_dampers"):
        assert r[f"energy/dissipated_{m}_J"][-1] > 0.01 * work, m  # each takes a real share
    assert np.all(r["energy/dissipated_bulldozing_J"] == 0.0)  # the 1 mm rule: none on a floor


def test_the_bushings_sub_accounts_hold_what_their_dampers_take(run):
    """The bushings' sub-accounts (energy/dissipated_belt_bushings_viscous_J by term, the
    hysteresis branches' loss): the viscous parts never decrease (each is the integral of D u'^2
    >= 0); the authors' belt has no hysteresis, so its loss is the viscous one plus the books'
    error on the stiff elastic terms (the trapezoidal power of a kHz element mode against its
    stored-energy change): measured 6.3 % of the bushings' loss over this run, bounded by 10 %
    (a damping term missed or counted twice shows: the axial term alone is 11.5 % of the loss,
    the bending 79 %)."""
    _, r = run
    viscous = r["energy/dissipated_belt_bushings_viscous_J"]
    assert viscous.shape == (len(r["time_s"]), 6)
    assert np.diff(viscous, axis=0).min() >= 0.0
    np.testing.assert_array_equal(r["energy/dissipated_belt_hysteresis_J"], 0.0)
    total = r["energy/dissipated_belt_bushings_J"][-1] - r["energy/dissipated_belt_bushings_J"][0]
    parts = viscous[-1].sum() - viscous[0].sum()
    assert 0.0 <= total - parts <= 0.10 * total, (total, parts)


def test_drive_torque_is_tens_of_newton_metres(run):
    """Steady straight driving at 0.86 m/s on the floor: the chain transmits ~11 N m per side
    (issue 16 found 800 N m read at the wrong time); drive power = torque x speed."""
    _, r = run
    t = r["time_s"]
    m = t >= 0.45
    for i, side in enumerate(("right", "left")):
        torque = r[f"{side}/sprocket_torque_N_m"][m].mean()
        assert 3.0 < torque < 40.0
        power = r["energy/drive_power_W"][m, i]
        np.testing.assert_allclose(power, r[f"{side}/sprocket_torque_N_m"][m] * r[f"{side}/sprocket_speed_rad_per_s"][m],
                                   rtol=1e-9)


def test_energy_channels_are_written_and_summarised(run, tmp_path):
    study, r = run
    back = Result.from_hdf5(r.to_hdf5(tmp_path / "result.h5"))
    n = len(r["time_s"])
    assert back["energy/drive_work_J"].shape == (n, 2)
    for name in ["energy/kinetic_J", "energy/potential_J", "energy/balance_residual_J"] + \
            [f"energy/dissipated_{m}_J" for m in MECHANISMS]:
        assert back[name].shape == (n,)
        np.testing.assert_array_equal(back[name], r[name])
    # self-describing: every dataset has its unit, and time_s is the scale of the time axis
    with h5py.File(tmp_path / "result.h5", "r") as f:
        for name in r.channels:
            assert f[name].attrs["units"], name
            if name != "time_s":
                assert list(f[name].dims[0].keys()) == ["time_s"], name
        assert f["right/sprocket_torque_N_m"].attrs["units"] == "N m"
        assert f["chassis/velocity_vehicle_m_per_s"].attrs["frame"] == "vehicle"
    loads_as_a_tree(tmp_path / "result.h5", back)  # a run's result as an xarray tree (issue 35)
    summary = summarise(study, r)["energy_steady_window"]
    assert 0.05 < summary["cost_of_transport"] < 0.5
    assert sum(summary["dissipation_share"].values()) == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("terrain", ["linoleum", "sandy_loam_paper"])
def test_a_drop_onto_the_ground_conserves_energy(params, terrain):
    """The vehicle released 5 mm above the ground with the sprockets held comes to rest: the
    gravitational energy it gives up (24 J on the floor, 46 J on the sandy loam, where it sinks)
    is found again as elastic energy and dissipation. Closed form: drive work ~ 0, kinetic energy
    0 at both ends, so -dE_gravity = dE_elastic + sum of the dissipation. |residual| <= 1 % of the
    released energy (measured 0.4 % and 0.2 %: without rolling, the solver's energy error is
    small); every mechanism >= -0.5 % of it (quadrature of the impacts)."""
    drive = rest_inputs(1.0).filtered(params.drive.speed_filter_cutoff_Hz)
    sc, mbs, model = build_model(params, load_terrain(terrain), drive, 80, Pose(ground_clearance_m=0.005))
    runner = Runner(mbs, model, drive, horizon_s=0.5, record_element_fields=False)
    runner.advance(0.5)
    channels, _, status, _ = runner.finish(0.5)
    assert status == "completed"
    released = channels["energy/potential_gravity_J"][0] - channels["energy/potential_gravity_J"][-1]
    assert released > 20.0
    assert channels["energy/kinetic_J"][-1] < 0.01 * released  # at rest again
    assert abs(channels["energy/drive_work_J"][-1].sum()) < 1e-3 * released
    assert abs(channels["energy/balance_residual_J"][-1]) <= 0.01 * released
    for m in MECHANISMS:
        assert channels[f"energy/dissipated_{m}_J"].min() >= -0.005 * released, m
    assert channels["energy/dissipated_suspension_dampers_J"][-1] > 0.1 * released

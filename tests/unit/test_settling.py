"""Settled-state keys and files (bunker_exudyn.simulation.settling)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.settling import SettleCache, SettledState, capture_time_s, settle_key
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, rest_inputs, step_steer_inputs
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import AnalyticTerrain, FlatTerrain, GridTerrain
from bunker_exudyn.model.vehicle import Pose


@pytest.fixture(scope="module")
def study():
    return Study("s", load_vehicle(), FlatTerrain(load_soil("linoleum")), rest_inputs(1.0), 1.0, 40, settle_s=0.5)


def test_capture_time_is_before_the_ramp_in():
    assert capture_time_s(0.5) == pytest.approx(0.49)
    assert capture_time_s(0.015) == pytest.approx(0.0075)  # never earlier than half the settling


def test_key_changes_with_everything_the_settling_depends_on(study):
    base = settle_key(study, "code")
    p = study.params
    variants = {
        "code": settle_key(study, "other code"),
        "parameters": settle_key(replace(study, params=p.replace_values({"chassis.mass_kg": 150.0})), "code"),
        "elements": settle_key(replace(study, elements_per_track=80), "code"),
        "terrain height": settle_key(replace(study, terrain=FlatTerrain(load_soil("linoleum"), height_m=0.1)), "code"),
        "soil": settle_key(replace(study, terrain=FlatTerrain(load_soil("sandy_loam_paper"))), "code"),
        "pose": settle_key(replace(study, pose=Pose(yaw_rad=0.1)), "code"),
        "pretension": settle_key(replace(study, pretension_N=500.0), "code"),
        "settling time": settle_key(replace(study, settle_s=0.6), "code"),
        "solver": settle_key(replace(study, solver=SolverSettings(step_s=5e-4)), "code"),
    }
    assert base is not None
    for what, key in variants.items():
        assert key is not None and key != base, what
    assert len(set(variants.values())) == len(variants)
    # ... and not with what only happens after it
    assert settle_key(replace(study, inputs=step_steer_inputs(0.5, 1.0, 2.0), duration_s=2.0, name="x"), "code") == base


def test_grid_terrains_are_keyed_by_their_heights(study):
    x, y = np.arange(3.0), np.arange(4.0)
    soil = load_soil("linoleum")
    a = GridTerrain(x, y, np.zeros((4, 3)), [soil])
    h = np.zeros((4, 3))
    h[2, 1] = 1e-3
    b = GridTerrain(x, y, h, [soil])
    assert settle_key(replace(study, terrain=a), "c") != settle_key(replace(study, terrain=b), "c")
    # a terrain given by a Python function cannot be compared: never cached
    assert settle_key(replace(study, terrain=AnalyticTerrain(soil, lambda x, y: 0.0)), "c") is None
    assert settle_key(replace(study, settle_s=0.0), "c") is None


def test_state_files_round_trip_and_damage_counts_as_absent(tmp_path):
    rng = np.random.default_rng(0)
    state = SettledState(0.49, rng.normal(size=10), rng.normal(size=10), rng.normal(size=10), rng.normal(size=3),
                         rng.normal(size=2), {"left": rng.normal(size=(4, 3))}, {"left": np.array([1, 0, 1, 1], bool)})
    cache = SettleCache(tmp_path / "new" / "dir")
    assert cache.get("k") is None
    cache.put("k", state)
    back = cache.get("k")
    assert back.time_s == state.time_s
    for name in ("ode2", "ode2_t", "ode2_tt", "ae", "data"):
        np.testing.assert_array_equal(getattr(back, name), getattr(state, name))
    np.testing.assert_array_equal(back.anchor_m["left"], state.anchor_m["left"])
    np.testing.assert_array_equal(back.in_contact["left"], state.in_contact["left"])
    assert list((tmp_path / "new" / "dir").iterdir()) == [cache.path("k")]  # no temporary left
    cache.path("k").write_bytes(b"\x00" * 10)
    assert cache.get("k") is None
    np.savez(cache.path("k"), ode2=np.zeros(3))  # readable, but not a settled state
    assert cache.get("k") is None


def test_a_settled_state_that_is_no_regular_file_counts_as_absent(tmp_path):
    """Issue 34, class 3: a FIFO in a state's place is not waited on, a symlink (here to a good
    state) is not followed; both count as absent, and a put replaces them by a regular file."""
    import os

    from deadline import outcome_within  # tests/deadline.py
    rng = np.random.default_rng(1)
    state = SettledState(0.49, rng.normal(size=4), rng.normal(size=4), rng.normal(size=4), rng.normal(size=1),
                         rng.normal(size=1), {}, {})
    cache = SettleCache(tmp_path)
    cache.put("good", state)
    for plant in ("fifo", "symlink"):
        path = cache.path("k")
        if path.exists() or path.is_symlink():
            path.unlink()
        os.mkfifo(path) if plant == "fifo" else path.symlink_to(cache.path("good"))
        assert outcome_within(lambda: cache.get("k")) == [None], plant
        cache.put("k", state)
        assert path.is_file() and not path.is_symlink() and cache.get("k") is not None, plant


def test_a_signal_before_the_solver_runs_stops_at_once():
    """Issue 34, class 6: SIGTERM while the model is built (the belt wrapping takes seconds)
    raises Terminated at once (exit 143 from the CLI) instead of waiting for a first step; once
    a Runner holds the request (``running``), the signal only sets it and the solve stops at its
    next step with what it computed."""
    import os
    import signal

    from bunker_exudyn.simulation.stopping import Terminated, stop_on_signals
    with stop_on_signals() as stop:
        with pytest.raises(Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs between bytecodes of this loop at the latest
                pass
        assert stop.reason == "terminated" and stop.exit_code == 143
    with stop_on_signals() as stop:
        stop.running = True
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):
            pass
        assert stop.reason == "terminated"

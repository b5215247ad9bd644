"""Settled-state cache: a restored settling continues like the computed one."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.study import Study, step_steer_inputs
from bunker_exudyn.params.terrain_files import load_terrain

CHANNELS = ("chassis/position_m", "chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s")


def _final_differences(a, b) -> list[float]:
    return [float(np.abs(a[name][-1] - b[name][-1]).max()) for name in CHANNELS]


def test_restored_settling_continues_like_the_computed_one(tmp_path):
    # 0.1 s of settling and 0.06 s of driving, N = 40, keep the test short
    late = Study("late", load_vehicle(), load_terrain("linoleum"), step_steer_inputs(0.5, 1.0, 0.06, start_s=0.02),
                 0.06, 40, settle_s=0.1, record_element_fields=False)
    cache = SettleCache(tmp_path / "settled")
    plain = late.run()
    first = late.run(settle_cache=cache)
    files = list((tmp_path / "settled").glob("*.npz"))
    assert len(files) == 1 and first.attributes["settled_state"] == f"computed, kept in {files[0]}"
    assert plain.attributes["settled_state"] == "computed"
    # keeping the state does not change the steps
    for name in plain.channels:
        np.testing.assert_array_equal(first[name], plain[name], err_msg=name)
    again = late.run(settle_cache=cache)
    assert again.attributes["settled_state"] == f"restored from {files[0]}"
    assert again.attributes["status"] == "completed"
    # the restored run skips the settling (steps before t = 0: about 10 ms of it, not 100 ms)
    assert again.attributes["settling_effort"][1] < 0.25 * plain.attributes["settling_effort"][1]
    np.testing.assert_allclose(again["time_s"][::2], plain["time_s"][::2], rtol=0, atol=1.5e-3)  # same 10 ms grid
    # what a restore cannot carry (the generalized-alpha algorithmic accelerations, the step
    # control's history) is all that differs: held to 1e-6 m, 1e-5 m/s and 1e-5 rad/s at the
    # end, through the start of the turn
    dp, dv, dw = _final_differences(again, plain)
    assert dp < 1e-6 and dv < 1e-5 and dw < 1e-5, (dp, dv, dw)

    # the state does not depend on the input: a study whose input starts at once (ramped in
    # over the last 10 ms of settling, after the state was taken) restores the same file
    at_once = replace(late, name="at once", inputs=step_steer_inputs(0.5, 1.0, 0.06, start_s=0.0))
    restored = at_once.run(settle_cache=cache)
    assert restored.attributes["settled_state"] == f"restored from {files[0]}"
    dp, dv, dw = _final_differences(restored, at_once.run())
    assert dp < 1e-6 and dv < 1e-5 and dw < 1e-5, (dp, dv, dw)

    # a damaged file counts as absent: the run settles again and replaces it
    files[0].write_bytes(b"not an npz")
    damaged = late.run(settle_cache=cache)
    assert damaged.attributes["settled_state"].startswith("computed, kept in")
    np.testing.assert_array_equal(damaged["chassis/position_m"], plain["chassis/position_m"])
    assert cache.get(files[0].stem) is not None


def test_cli_keeps_and_restores_settled_states(tmp_path, capsys):
    from bunker_exudyn.cli import main
    from bunker_exudyn.io.results import Result
    args = ["run", "rest", "--elements", "40", "--duration", "0.02", "--settle-s", "0.04", "--quiet",
            "--settle-cache", str(tmp_path / "cache")]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    a, b = (Result.from_hdf5(tmp_path / d / "result.h5").attributes["settled_state"] for d in "ab")
    assert a.startswith("computed, kept in") and b.startswith("restored from")
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 1


def test_stepping_api_shares_the_settled_state(tmp_path):
    # the controller-in-the-loop simulation settles with zero input like a study: it restores
    # a study's kept state, and a restored and a settling simulation start from the same state
    from bunker_exudyn.simulation.stepping import Simulation
    study = Study("s", load_vehicle(), load_terrain("linoleum"), step_steer_inputs(0.5, 1.0, 0.02, start_s=0.0),
                  0.02, 40, settle_s=0.1, record_element_fields=False)
    cache = SettleCache(tmp_path / "settled")
    kept = study.run(settle_cache=cache)
    assert kept.attributes["settled_state"].startswith("computed, kept in")
    settling, restored = Simulation(study), Simulation(study, settle_cache=cache)
    for sim in (settling, restored):
        sim.step(0.01, sprocket_rad_per_s=(0.0, 0.0))
    a, b = settling.observe(), restored.observe()
    np.testing.assert_allclose(b.position_m, a.position_m, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.angular_velocity_rad_per_s, a.angular_velocity_rad_per_s, rtol=0, atol=1e-5)
    assert restored.result().attributes["settled_state"].startswith("restored from")
    assert settling.result().attributes["settled_state"] == "computed"
    for sim in (settling, restored):
        sim.close()


def _short_study():
    return Study("short", load_vehicle(), load_terrain("linoleum"), step_steer_inputs(0.5, 1.0, 0.04, start_s=0.02),
                 0.04, 40, settle_s=0.1, record_element_fields=False)


def test_a_damaged_or_foreign_state_is_discarded_not_restored(tmp_path):
    """A kept state with a NaN, a wrong contact table or a wrong time is never restored (issue
    18: it made every later run with that key diverge): the file is deleted, the settling
    computed and a good state kept in its place; a file that is not a state at all counts as
    absent."""
    study = _short_study()
    cache = SettleCache(tmp_path / "settled")
    study.run(settle_cache=cache)
    (path,) = (tmp_path / "settled").glob("*.npz")
    good = dict(np.load(path))
    for name, damage in (("ode2", lambda a: np.where(np.arange(a.size) == 3, np.nan, a)),
                         ("anchor_m/left", lambda a: a[:-1]),
                         ("time_s", lambda a: a + 0.5)):
        bad = dict(good)
        bad[name] = damage(good[name])
        np.savez(path, **bad)
        result = study.run(settle_cache=cache)
        assert result.completed, (name, result.status)
        assert result.attributes["settled_state"].startswith(f"computed, kept in {path} (the file there was discarded"), name
        assert np.isfinite(np.load(path)["ode2"]).all() and len(np.load(path)["anchor_m/left"]) == len(good["anchor_m/left"])
    path.write_bytes(b"not a state")
    assert study.run(settle_cache=cache).attributes["settled_state"] == f"computed, kept in {path}"


def test_a_state_that_cannot_be_written_leaves_the_run_going(tmp_path):
    """A cache folder that cannot take the file (here: a directory in the file's place; a
    read-only folder does not stop root) only disables keeping, with one warning."""
    import pytest
    from bunker_exudyn.simulation.settling import SettleCacheWarning, settle_key
    from bunker_exudyn.io.results import source_sha256
    study = _short_study()
    cache = SettleCache(tmp_path / "settled")
    cache.path(settle_key(study, source_sha256())).mkdir(parents=True)
    with pytest.warns(SettleCacheWarning, match="not written"):
        result = study.run(settle_cache=cache)
    assert result.completed
    assert result.attributes["settled_state"].startswith("computed, not kept: ")

"""Environment and API inputs (issue 34, class 5): bad input is refused in one line before
anything runs, and a refused call leaves the object usable."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.stepping import MIN_STEP_S


@pytest.mark.parametrize("value", ["abc", "-1", "nan", "0", "1e9", ""])
def test_a_bad_memory_budget_is_bad_input_before_anything_runs(tmp_path, capsys, monkeypatch, value):
    monkeypatch.setenv("BUNKER_EXUDYN_MEMORY_BUDGET_GB", value)
    code = main(["run", "straight", "--duration", "0.01", "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "BUNKER_EXUDYN_MEMORY_BUDGET_GB" in err, err
    assert not (tmp_path / "out").exists()  # nothing ran


def test_step_refuses_a_hold_too_short_to_take_and_stays_usable():
    """A hold below 1 us rounds to no step (the time is kept to 1 ps): refused, and the
    simulation goes on; numpy scalars are numbers."""
    sim = ReducedSimulation(load_reduced_parameters("linoleum"))
    for bad in (1e-13, 0.0, -0.1, math.nan, True, "0.1"):
        with pytest.raises(ValueError, match="duration_s must be in"):
            sim.step(bad, v_m_per_s=0.5, omega_rad_per_s=0.0)
    sim.step(np.float32(0.05), v_m_per_s=0.5, omega_rad_per_s=0.0)
    sim.step(np.float64(0.05), v_m_per_s=0.5, omega_rad_per_s=0.0)
    sim.step(MIN_STEP_S, v_m_per_s=0.5, omega_rad_per_s=0.0)
    assert sim.time_s == pytest.approx(0.1 + MIN_STEP_S, abs=1e-9)


def test_gym_refuses_a_bad_episode_limit_and_a_failed_reset_changes_nothing():
    gym_env = pytest.importorskip("bunker_exudyn.interfaces.gym_env")
    for bad in (math.nan, -1.0, 0.0, math.inf, True, "10"):
        with pytest.raises(ValueError, match="max_episode_s"):
            gym_env.BunkerEnv("reduced", max_episode_s=bad)
    env = gym_env.BunkerEnv("reduced", max_episode_s=1.0)
    env.reset(seed=1)
    with pytest.raises(Exception):
        env.reset(options={"terrain": "no_such_terrain"})
    assert env.terrain is None
    observation, _info = env.reset(seed=1)  # the environment is as it was
    assert np.isfinite(observation["imu_angular_rate_rad_per_s"]).all()
    env.close()


def test_values_and_files_nested_too_deeply_are_bad_input(tmp_path, capsys):
    """An array nested thousands deep (tomllib recurses) is one line and exit 2, never an
    internal error: in --set, a sweep specification and a reduced-parameter file."""
    deep = "[" * 3000 + "]" * 3000
    code = main(["run", "straight", "--duration", "0.01", "--out", str(tmp_path / "o"), "--quiet",
                 "--set", f"belt.width_m={deep}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "nested too deeply" in err, err
    spec = tmp_path / "spec.toml"
    spec.write_text(f"schema_version = 1\nx = {deep}\n")
    code = main(["sweep", str(spec), "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "nested too deeply" in err, err
    from bunker_exudyn.model.reduced import ReducedParametersError
    reduced = tmp_path / "reduced.toml"
    reduced.write_text(f"x = {deep}\n")
    with pytest.raises(ReducedParametersError, match="nested too deeply"):
        load_reduced_parameters(str(reduced))

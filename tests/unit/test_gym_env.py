"""The Gymnasium environment over the reduced model (the full model: tests/integration/test_gym_full.py).

Independent truths: Gymnasium's own checker; a seeded episode is reproducible; the pure-pursuit
policy driven through the environment gives exactly the trajectory of the tracking study
(``studies.tracking.track_path``) on the same model, path and control period.
"""
from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from bunker_exudyn.interfaces.gym_env import FULL_ID, REDUCED_ID, BunkerEnv, TrackingReward, pure_pursuit_policy
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.stepping import ImuNoise
from bunker_exudyn.studies.runs.tracking import PurePursuit, builtin_path, track_path


def _check(env) -> None:
    with warnings.catch_warnings():
        # the physical signals have no hard bounds, so the boxes are (-inf, inf), and the actions are
        # in physical units (gymnasium.wrappers.RescaleAction normalises them): Gymnasium warns
        warnings.filterwarnings("ignore", message=".*infinity.*")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env, skip_render_check=False)


def test_check_env_passes_for_both_action_types():
    for action_type in ("twist", "sprocket"):
        _check(gymnasium.make(REDUCED_ID, action_type=action_type, render_mode="rgb_array").unwrapped)


def test_registered_ids_make_the_environment():
    env = gymnasium.make(REDUCED_ID)
    assert isinstance(env.unwrapped, BunkerEnv) and env.unwrapped.model == "reduced"
    assert FULL_ID in gymnasium.registry
    env.close()


def _episode(seed: int, steps: int = 60, noise: ImuNoise = ImuNoise(gyro_white_rad_per_s=0.01, seed=0)):
    env = BunkerEnv("reduced", imu_noise=noise)
    env.action_space.seed(seed)
    observations, rewards = [env.reset(seed=seed)[0]], []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return observations, rewards


def _stack(observations) -> np.ndarray:
    return np.array([np.concatenate([o[k] for k in sorted(o)]) for o in observations])


def test_a_seeded_random_episode_is_reproducible():
    a, ra = _episode(7)
    b, rb = _episode(7)
    np.testing.assert_array_equal(_stack(a), _stack(b))
    assert ra == rb
    c, _ = _episode(8)
    assert not np.array_equal(_stack(a)[: len(c)], _stack(c)[: len(a)])  # another seed, another episode


def test_pure_pursuit_through_the_env_is_the_tracking_study():
    path, controller, period = builtin_path("lane-change"), PurePursuit(), 0.02
    env = BunkerEnv("reduced", path=path, control_period_s=period, max_cross_track_error_m=5.0)
    policy = pure_pursuit_policy(env, controller)
    obs, info = env.reset(seed=0)
    xy, times, total = [obs["position_m"][:2]], [0.0], 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        xy.append(obs["position_m"][:2])
        times.append(info["time_s"])
        total += reward
        if terminated or truncated:
            break
    assert info["status"] == "path end reached"
    reference = track_path(ReducedSimulation(load_reduced_parameters("linoleum"), path.start_pose()), path, controller,
                           period)
    t_ref, ref_xy = reference.result["time_s"], reference.result["chassis/position_m"][:, :2]
    assert times[-1] == pytest.approx(t_ref[-1], abs=period)  # the same episode length
    on_env_times = np.column_stack([np.interp(times, t_ref, ref_xy[:, i]) for i in range(2)])
    # the policy's action is float32 (the action space's type; V = 0.5 is exact, omega is rounded
    # by about 1e-8 rad/s): the trajectories agree to that rounding (measured 2.4e-10 m)
    np.testing.assert_allclose(np.array(xy), on_env_times, atol=1e-8)
    assert reference.summary["max_cross_track_error_m"] < 0.2
    # the default reward: path progress minus small tracking and effort costs
    assert 0.8 * path.length_m < total <= path.length_m


def test_reward_hook_termination_and_render():
    calls = []

    def reward(previous, current, action, env):
        calls.append(current["time_s"])
        return -current["cross_track_error_m"]

    env = BunkerEnv("reduced", reward=reward, max_cross_track_error_m=0.3, render_mode="rgb_array")
    env.reset(seed=1)
    for _ in range(200):  # drive straight off a lane-change path: terminated when 0.3 m off
        _, r, terminated, truncated, info = env.step(np.array([0.8, -0.6], dtype=np.float32))
        if terminated:
            break
    assert terminated and info["status"] == "off the path" and info["cross_track_error_m"] > 0.3
    assert r == pytest.approx(-info["cross_track_error_m"]) and len(calls) > 1
    frame = env.render()
    assert frame.shape == (384, 512, 3) and frame.dtype == np.uint8 and frame.std() > 5  # not blank
    truncating = BunkerEnv("reduced", max_episode_s=0.1, control_period_s=0.05)
    truncating.reset(seed=0)
    truncating.step(np.zeros(2, dtype=np.float32))
    _, _, terminated, truncated, info = truncating.step(np.zeros(2, dtype=np.float32))
    assert truncated and not terminated and info["status"].startswith("time limit")


def test_reset_options_and_bad_arguments():
    env = BunkerEnv("reduced")
    obs, _ = env.reset(seed=0, options={"start_pose": (1.0, 2.0, 0.5), "path": "figure-eight"})
    np.testing.assert_allclose(obs["position_m"][:2], (1.0, 2.0))
    assert env.path.name == "figure-eight"
    assert TrackingReward().progress_weight == 1.0
    with pytest.raises(ValueError, match="unknown option 'soil'"):
        env.reset(options={"soil": "x"})
    with pytest.raises(ValueError, match="model must be one of"):
        BunkerEnv("tiny")
    with pytest.raises(ValueError, match="control_period_s"):
        BunkerEnv("reduced", control_period_s=0.0)
    with pytest.raises(RuntimeError, match="reset"):
        BunkerEnv("reduced").step(np.zeros(2))
    for bad in ({"start_pose": (1.0, 2.0)}, {"start_pose": (0.0, float("nan"), 0.0)}, {"start_pose": "origin"},
                {"terrain": 3}, {"imu_noise": 0.1}, {"path": 7}):
        with pytest.raises(ValueError, match="BunkerEnv"):
            env.reset(options=bad)
    with pytest.raises(ValueError, match="path must be"):
        BunkerEnv("reduced", path=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="BunkerEnv: terrain"):
        BunkerEnv("reduced", terrain=1.5)


def test_the_environment_leaves_no_settle_cache_folder(tmp_path, monkeypatch):
    """Its own settle cache is made only when a full-model episode needs it, and removed by
    close() or, without close(), when the environment is collected: 525 empty ``bunker_gym_*``
    folders had piled up in /tmp from environments made and dropped (reduced ones, and a
    constructor refusing its path after making the folder)."""
    import gc
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    left = lambda: sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("bunker_gym_"))  # noqa: E731
    env = BunkerEnv(model="reduced")
    env.reset(seed=0)
    env.close()
    with pytest.raises(ValueError):
        BunkerEnv(model="full", path=42)
    assert left() == []
    env = BunkerEnv(model="full")
    folder = env._settle_cache_dir()  # what the first full-model reset makes
    assert folder.is_dir() and left() == [folder.name]
    env.close()
    assert left() == []
    env = BunkerEnv(model="full")
    env._settle_cache_dir()
    del env
    gc.collect()
    assert left() == []
    given = tmp_path / "mine"
    given.mkdir()
    env = BunkerEnv(model="full", settle_cache=given)
    env.close()
    assert given.is_dir()  # a folder the user gave is never removed


def test_any_run_option_reaches_the_full_models_simulation(monkeypatch):
    """``options``: a RunOptions reaches Simulation.create whole, with the episode's start pose
    and the environment's terrain where it names none (the build itself is replaced by a stub;
    the full model's episodes run in tests/integration/test_gym_full.py); the reduced model
    refuses it."""
    from bunker_exudyn.interfaces import gym_env
    from bunker_exudyn.simulation.options import RunOptions
    seen = {}
    monkeypatch.setattr(gym_env.Simulation, "create", classmethod(lambda cls, **kw: seen.update(kw)))
    env = BunkerEnv(model="full", terrain="sandy_loam_paper",
                    options=RunOptions(profile="physical", newton_acceleration=3, elements=40))
    env._make_sim((1.0, 2.0, 0.5), ImuNoise())
    options = seen["options"]
    assert (options.profile, options.newton_acceleration, options.elements) == ("physical", 3, 40)
    assert options.terrain == "sandy_loam_paper" and (options.x_m, options.y_m) == (1.0, 2.0)
    assert options.yaw_deg == pytest.approx(np.degrees(0.5))
    with pytest.raises(ValueError, match="options must be a RunOptions, for the full model only"):
        BunkerEnv(model="reduced", options=RunOptions())

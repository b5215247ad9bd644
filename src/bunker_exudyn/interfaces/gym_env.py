"""A Gymnasium environment over the stepping API: path tracking with the full or the reduced model.

Needs ``gymnasium`` (``pip install 'bunker-exudyn[gym]'``). Importing this module registers

* ``BunkerExudyn/Reduced-v0``: the planar reduced model (:mod:`bunker_exudyn.model.reduced`),
  microseconds per step;
* ``BunkerExudyn/Full-v0``: the full multibody model (about 10 CPU s per simulated s; a reset
  rebuilds the model and restores the settled state from a settle cache, so only the first reset
  of a terrain and start pose settles; docs/controllers.md gives the measured costs).

``gymnasium.make("bunker_exudyn.interfaces.gym_env:BunkerExudyn/Reduced-v0")`` imports and makes
in one call. The task is path tracking (:class:`~bunker_exudyn.studies.runs.tracking.Path2D`, a
built-in path by name or your own): the episode starts at the path's start pose, ends
(``terminated``) when the path's end is reached, the cross-track error exceeds
``max_cross_track_error_m`` or the model diverges, and is ``truncated`` at ``max_episode_s``.

Spaces
------
Action (``action_type``): ``"twist"`` = (V [m/s], omega [rad/s]) mapped by the robot's
controller, or ``"sprocket"`` = (right, left) sprocket speed commands [rad/s]; both bounded by the
command limits of the run options (``RUN_OPTION_FIELDS``), held for ``control_period_s``.

Observation: a ``Dict`` of the :class:`~bunker_exudyn.simulation.stepping.Observation` fields
(float64 arrays): ``imu_specific_force_m_per_s2`` (3), ``imu_angular_rate_rad_per_s`` (3),
``sprocket_speed_rad_per_s`` (2, right, left), ``sprocket_torque_N_m`` (2), ``track_slip`` (2;
0 while a sprocket stands, where slip is undefined) and, with ``ground_truth=True``, ``position_m``
(3), ``rpy_rad`` (3), ``velocity_vehicle_m_per_s`` (3), ``angular_velocity_rad_per_s`` (3).
Physical signals have unbounded boxes (no hard limit exists); ``gymnasium.wrappers.FlattenObservation``
makes it one vector.

Reward: ``reward(previous, current, action, env)`` -> float, a hook; the default
:class:`TrackingReward` pays progress along the path and charges the cross-track error and the
control effort. ``info`` carries ``time_s``, ``cross_track_error_m``, ``path_arc_length_m``,
and ``status``; the raw :class:`Observation` of the last step is ``env.unwrapped.last_observation``.
"""
from __future__ import annotations

import math
import numbers
import shutil
import tempfile
import weakref
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

import gymnasium
import numpy as np
from gymnasium import spaces

from bunker_exudyn.interfaces import MODELS
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.solver import SimulationDiverged
from bunker_exudyn.simulation.stepping import ImuNoise, Observation, Simulation
from bunker_exudyn.simulation.controllers import Path2D, PurePursuit
from bunker_exudyn.studies.runs.tracking import builtin_path, default_time_limit_s, draw_path_view
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK

#: Registered environment ids.
REDUCED_ID, FULL_ID = "BunkerExudyn/Reduced-v0", "BunkerExudyn/Full-v0"
ACTION_TYPES = ("twist", "sprocket")

#: Observation keys always present, and those added by ``ground_truth=True`` (with their sizes).
SENSOR_KEYS = {"imu_specific_force_m_per_s2": 3, "imu_angular_rate_rad_per_s": 3, "sprocket_speed_rad_per_s": 2,
               "sprocket_torque_N_m": 2, "track_slip": 2}
TRUTH_KEYS = {"position_m": 3, "rpy_rad": 3, "velocity_vehicle_m_per_s": 3, "angular_velocity_rad_per_s": 3}


@dataclass(frozen=True)
class TrackingReward:
    """Default reward of a control period: progress_weight x (arc length gained [m])
    - cross_track_weight x e^2 x dt - effort_weight x |a|^2 x dt, with e the cross-track error [m]
    at the end of the period, dt the control period [s] and a the action scaled to [-1, 1].

    Attributes
    ----------
    progress_weight : float
        Reward per metre of path progress. [1/m]
    cross_track_weight : float
        Cost of the squared cross-track error. [1/(m^2 s)]
    effort_weight : float
        Cost of the squared normalised action. [1/s]
    """

    progress_weight: float = 1.0
    cross_track_weight: float = 10.0
    effort_weight: float = 0.01

    def __call__(self, previous: dict, current: dict, action: np.ndarray, env: "BunkerEnv") -> float:
        gained = current["path_arc_length_m"] - previous["path_arc_length_m"]
        scaled = np.asarray(action, dtype=float) / env.action_space.high
        dt = env.control_period_s
        return float(self.progress_weight * gained - self.cross_track_weight * current["cross_track_error_m"] ** 2 * dt
                     - self.effort_weight * float(scaled @ scaled) * dt)


def _option_limit(name: str) -> float:
    return float(RUN_OPTION_FIELDS[name].allowed.hi)


class BunkerEnv(gymnasium.Env):
    """Path tracking with the BUNKER PRO (module docstring: spaces, reward, episode rules).

    Parameters
    ----------
    model : "reduced" or "full"
    terrain : str, optional
        Reduced: a built-in identified parameter set (``linoleum``, ``sandy_loam_paper``) or a
        TOML of ``bunker-exudyn identify``; full: a terrain or soil name or TOML. Default linoleum.
    path : str or Path2D
        A built-in path (``lane-change``, ``figure-eight``) or your own.
    action_type : "twist" or "sprocket"
    control_period_s : float
        How long each action is held. [s]
    ground_truth : bool
        Add the true pose and velocities to the observation.
    reward : callable, optional
        ``reward(previous_info, info, action, env) -> float``; default :class:`TrackingReward`.
    imu_noise : ImuNoise
        IMU error model; its seed is replaced by one drawn from the reset seed.
    max_episode_s : float, optional
        Truncation time. [s] Default: the tracking study's limit at the pure pursuit's speed
        (:func:`~bunker_exudyn.studies.runs.tracking.default_time_limit_s`, 0.5 m/s).
    max_cross_track_error_m : float
        Termination when the vehicle is this far from the path. [m]
    render_mode : "rgb_array" or None
    elements, settle_s, step_s, newton_tolerance, settle_cache :
        Full model only: elements per track, settling time [s], solver step [s], Newton relative
        tolerance (None: the solver's defaults) and the folder of settled states (default: a
        temporary folder removed by :meth:`close`).
    profile : str
        Full model only: the model profile, ``authors`` (default) or ``physical``
        (docs/modelling.md).
    options : RunOptions, optional
        Full model only: any run option of the full model's simulation
        (:class:`~bunker_exudyn.simulation.options.RunOptions`, e.g. ``RunOptions(profile="physical",
        newton_acceleration=3, overrides=("soil.k_phi_N_per_m_n2=1e6",))``); it replaces
        ``elements`` ... ``profile``, its terrain defaults to ``terrain`` and each episode sets the
        start pose.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, model: str = "reduced", terrain: str | None = None, path: str | Path2D = "lane-change",
                 action_type: str = "twist", control_period_s: float = 0.05, ground_truth: bool = True,
                 reward: Callable[[dict, dict, np.ndarray, "BunkerEnv"], float] | None = None,
                 imu_noise: ImuNoise = ImuNoise(), max_episode_s: float | None = None,
                 max_cross_track_error_m: float = 1.0, render_mode: str | None = None,
                 elements: int = DEFAULT_ELEMENTS_PER_TRACK,
                 settle_s: float | None = None, step_s: float | None = None, newton_tolerance: float | None = None,
                 settle_cache: str | Path | None = None, profile: str = DEFAULT_PROFILE,
                 options: RunOptions | None = None) -> None:
        if model not in MODELS:
            raise ValueError(f"BunkerEnv: model must be one of {', '.join(MODELS)} (got {model!r})")
        if action_type not in ACTION_TYPES:
            raise ValueError(f"BunkerEnv: action_type must be one of {', '.join(ACTION_TYPES)} (got {action_type!r})")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"BunkerEnv: render_mode must be 'rgb_array' or None (got {render_mode!r})")
        for name, value in (("control_period_s", control_period_s),
                            ("max_cross_track_error_m", max_cross_track_error_m)):
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"BunkerEnv: {name} must be a finite number > 0 (got {value!r})")
        if terrain is not None and not isinstance(terrain, (str, Path)):
            raise ValueError(f"BunkerEnv: terrain must be a name or a file path (got {type(terrain).__name__})")
        if not isinstance(imu_noise, ImuNoise) or (reward is not None and not callable(reward)):
            raise ValueError("BunkerEnv: imu_noise must be an ImuNoise and reward a callable")
        self.model, self.terrain, self.action_type = model, terrain, action_type
        self.control_period_s, self.ground_truth = float(control_period_s), ground_truth
        self.reward_fn = reward if reward is not None else TrackingReward()
        self.imu_noise, self.render_mode = imu_noise, render_mode
        self.max_cross_track_error_m = float(max_cross_track_error_m)
        if max_episode_s is not None and (isinstance(max_episode_s, bool) or not isinstance(max_episode_s, numbers.Real)
                                          or not (math.isfinite(max_episode_s) and max_episode_s > 0.0)):
            raise ValueError(f"BunkerEnv: max_episode_s must be None or a finite number of seconds > 0 "
                             f"(got {max_episode_s!r:.40})")
        self._max_episode_s = max_episode_s
        if model == "reduced" and profile != DEFAULT_PROFILE:
            raise ValueError(f"BunkerEnv: profile applies to the full model only (the reduced model is identified "
                             f"from authors-profile runs; got profile={profile!r} with model='reduced')")
        try:
            RUN_OPTION_FIELDS["profile"].check(profile)
        except ValueError as exc:
            raise ValueError(f"BunkerEnv: profile {exc}") from None
        if options is not None and (model == "reduced" or not isinstance(options, RunOptions)):
            raise ValueError("BunkerEnv: options must be a RunOptions, for the full model only "
                             f"(got {type(options).__name__} with model={model!r})")
        self._full_options = {"elements": elements, "settle_s": settle_s, "step_s": step_s,
                              "newton_tolerance": newton_tolerance, "profile": profile}
        self._run_options = options
        # the environment's own settle cache: a private folder made when the first full-model
        # episode needs it and removed by close() or, if close() is never called, when the
        # environment is collected (weakref.finalize), so that no folder is left behind
        self._cache_dir: Path | None = None if settle_cache is None else Path(settle_cache)
        self._cache_cleanup: weakref.finalize | None = None
        self.path = self._path(path)
        if action_type == "twist":
            high = np.array([_option_limit("v_m_per_s"), _option_limit("omega_rad_per_s")], dtype=np.float32)
        else:
            high = np.full(2, _option_limit("sprocket_speed_rad_per_s"), dtype=np.float32)
        self.action_space = spaces.Box(-high, high, dtype=np.float32)
        keys = {**SENSOR_KEYS, **(TRUTH_KEYS if ground_truth else {})}
        self.observation_space = spaces.Dict(
            {key: spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64) for key, n in keys.items()})
        self.sim: Simulation | ReducedSimulation | None = None
        self._info: dict = {}
        self.last_observation: Observation | None = None
        self._trajectory: list[np.ndarray] = []

    # -- episode ------------------------------------------------------------------------------
    @staticmethod
    def _path(path: str | Path2D) -> Path2D:
        if isinstance(path, str):
            return builtin_path(path)
        if not isinstance(path, Path2D):
            raise ValueError(f"BunkerEnv: path must be a built-in path name or a Path2D (got {type(path).__name__})")
        return path

    @property
    def max_episode_s(self) -> float:
        """Truncation time of an episode. [s]"""
        if self._max_episode_s is not None:
            return float(self._max_episode_s)
        return default_time_limit_s(self.path, PurePursuit().speed_m_per_s)

    def _make_sim(self, pose: tuple[float, float, float], noise: ImuNoise) -> Simulation | ReducedSimulation:
        if self.model == "reduced":
            return ReducedSimulation(load_reduced_parameters(self.terrain or "linoleum"), pose, imu_noise=noise)
        if self._run_options is not None:
            options = replace(self._run_options, terrain=self._run_options.terrain or self.terrain, x_m=pose[0],
                              y_m=pose[1], yaw_deg=math.degrees(pose[2]))
            return Simulation.create(options=options, imu_noise=noise, settle_cache=SettleCache(self._settle_cache_dir()))
        o = self._full_options
        return Simulation.create(terrain=self.terrain, elements=o["elements"], profile=o["profile"], x_m=pose[0], y_m=pose[1],
                                 yaw_deg=math.degrees(pose[2]), settle_s=o["settle_s"], step_s=o["step_s"],
                                 newton_tolerance=o["newton_tolerance"],
                                 imu_noise=noise, settle_cache=SettleCache(self._settle_cache_dir()))

    def _settle_cache_dir(self) -> Path:
        """The settle cache's folder: the one given, else the environment's own (made now)."""
        if self._cache_dir is None:
            self._cache_dir = Path(tempfile.mkdtemp(prefix="bunker_gym_"))
            self._cache_cleanup = weakref.finalize(self, shutil.rmtree, str(self._cache_dir), ignore_errors=True)
        return self._cache_dir

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """New episode. ``options``: ``terrain``, ``path`` (name or Path2D), ``start_pose`` (x [m],
        y [m], yaw [rad]; default the path's start), ``imu_noise`` (ImuNoise). The IMU noise seed is
        drawn from ``seed`` (same seed, same episode)."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"terrain", "path", "start_pose", "imu_noise"})
        if unknown:
            raise ValueError(f"BunkerEnv.reset: unknown option {unknown[0]!r} (allowed: terrain, path, start_pose, "
                             f"imu_noise)")
        # the options take effect only once the new episode is built: a reset that fails (a bad
        # terrain, path or pose) leaves the environment as it was
        terrain, path, imu_noise = self.terrain, self.path, self.imu_noise
        if "terrain" in options:
            if not isinstance(options["terrain"], (str, Path)):
                raise ValueError("BunkerEnv.reset: option terrain must be a name or a file path")
            terrain = options["terrain"]
        if "path" in options:
            path = self._path(options["path"])
        if "imu_noise" in options:
            if not isinstance(options["imu_noise"], ImuNoise):
                raise ValueError("BunkerEnv.reset: option imu_noise must be an ImuNoise")
            imu_noise = options["imu_noise"]
        try:
            pose = tuple(float(v) for v in options.get("start_pose", path.start_pose()))
        except (TypeError, ValueError):
            pose = ()
        if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
            raise ValueError(f"BunkerEnv.reset: start_pose must be three finite numbers (x [m], y [m], yaw [rad]), "
                             f"got {options.get('start_pose')!r:.80}")
        noise = replace(imu_noise, seed=int(self.np_random.integers(2 ** 31 - 1)))
        previous = self.terrain
        self.terrain = terrain
        try:
            sim = self._make_sim(pose, noise)
        except Exception:
            self.terrain = previous
            raise
        self._close_sim()
        self.sim, self.path, self.imu_noise = sim, path, imu_noise
        observation = self.sim.observe()
        self.last_observation = observation
        self._info = self._tracking_info(observation, 0.0, "running")
        self._trajectory = [observation.position_m[:2].copy()]
        return self._observation(observation), dict(self._info)

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("BunkerEnv.step: call reset() first")
        a = np.clip(np.asarray(action, dtype=float).reshape(2), self.action_space.low, self.action_space.high)
        status = "running"
        try:
            if self.action_type == "twist":
                self.sim.step(self.control_period_s, v_m_per_s=float(a[0]), omega_rad_per_s=float(a[1]))
            else:
                self.sim.step(self.control_period_s, sprocket_rad_per_s=(float(a[0]), float(a[1])))
        except SimulationDiverged as exc:
            status = f"diverged: {exc}"
        observation = self.sim.observe()
        previous = self._info
        info = self._tracking_info(observation, previous["path_arc_length_m"], status)
        reached = info["path_arc_length_m"] >= self.path.length_m - 1e-3
        off_path = info["cross_track_error_m"] > self.max_cross_track_error_m
        if status == "running":
            info["status"] = "path end reached" if reached else ("off the path" if off_path else "running")
        terminated = status != "running" or reached or off_path
        truncated = not terminated and observation.time_s >= self.max_episode_s - 1e-9
        if truncated:
            info["status"] = f"time limit {self.max_episode_s:g} s"
        reward = float(self.reward_fn(previous, info, a, self))
        self._info, self.last_observation = info, observation
        self._trajectory.append(observation.position_m[:2].copy())
        return self._observation(observation), reward, terminated, truncated, dict(info)

    def _tracking_info(self, observation: Observation, s_hint_m: float, status: str) -> dict:
        s, error, _ = self.path.closest(observation.position_m[:2], s_hint_m)
        return {"time_s": observation.time_s, "cross_track_error_m": float(error), "path_arc_length_m": float(s),
                "status": status}

    def _observation(self, observation: Observation) -> dict[str, np.ndarray]:
        out = {}
        for key in self.observation_space.spaces:
            value = np.asarray(getattr(observation, key), dtype=np.float64)
            out[key] = np.nan_to_num(value, nan=0.0) if key == "track_slip" else value.copy()
        return out

    # -- rendering and closing ----------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """An RGB frame (H, W, 3) of the top view: path, trajectory so far, vehicle footprint."""
        if self.render_mode is None or self.sim is None:
            return None
        import matplotlib
        matplotlib.use("Agg")
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        obs = self.last_observation
        fig = Figure(figsize=(6.4, 4.8), dpi=80)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        draw_path_view(ax, self.path, np.array(self._trajectory), pose=(*obs.position_m[:2], obs.yaw_rad))
        error_mm = 1e3 * self._info["cross_track_error_m"]
        ax.set_title(f"{self.model} model  t = {obs.time_s:5.2f} s  e = {error_mm:.0f} mm")
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def _close_sim(self) -> None:
        if isinstance(self.sim, Simulation):
            self.sim.close()
        self.sim = None

    def close(self) -> None:
        self._close_sim()
        if self._cache_cleanup is not None:  # only the folder the environment made itself
            self._cache_cleanup()
            self._cache_cleanup, self._cache_dir = None, None


def pure_pursuit_policy(env: BunkerEnv, controller: PurePursuit = PurePursuit()) -> Callable[[dict], np.ndarray]:
    """The tracking study's pure-pursuit controller as a policy ``observation -> action`` of ``env``
    (``action_type="twist"``, ``ground_truth=True``): the README's tracking as a Gymnasium policy."""
    if env.action_type != "twist" or not env.ground_truth:
        raise ValueError("pure_pursuit_policy: needs action_type='twist' and ground_truth=True")
    state = {"s": 0.0}

    def policy(observation: dict) -> np.ndarray:
        xy = observation["position_m"][:2]
        state["s"], _, _ = env.path.closest(xy, state["s"])
        v, omega = controller.command(env.path, xy, float(observation["rpy_rad"][2]), state["s"])
        return np.array([v, omega], dtype=np.float32)

    return policy


def register() -> None:
    """Register the two environment ids with Gymnasium (done on import; idempotent)."""
    entry = f"{__name__}:BunkerEnv"
    for env_id, model in ((REDUCED_ID, "reduced"), (FULL_ID, "full")):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, kwargs={"model": model})


register()

"""Controller-in-the-loop stepping API: ``observe()`` the vehicle, ``step()`` it with a command.

The same interface drives the full multibody model (:class:`Simulation`) and the reduced model
(:class:`~bunker_exudyn.simulation.reduced_stepping.ReducedSimulation`), so a controller developed
on the reduced model runs unchanged on the full one::

    from bunker_exudyn.simulation.stepping import Simulation
    sim = Simulation.create(terrain="sandy_loam_paper")      # settles, then t = 0
    while sim.time_s < 5.0:
        obs = sim.observe()                                  # IMU, sprockets, pose, slip
        sim.step(0.02, v_m_per_s=0.5, omega_rad_per_s=0.3)   # or sprocket_rad_per_s=(right, left)
    sim.save("out/result.h5")                                # same HDF5 format as a study

The control period is the caller's (``duration_s`` of each step); the solver step stays the
solver's. Commands are held (zero-order hold) over each step and pass through the robot's
first-order speed filter, as recorded inputs do in the studies. Time 0 is the end of settling.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.track_geometry import effective_rolling_radius
from bunker_exudyn.model.vehicle import VehicleModel, sprocket_state
from bunker_exudyn.physics.skid_steer import track_slip
from bunker_exudyn.simulation.commands import ControllerMap, DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.drive_filter import LiveFilteredSpeeds
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.simulation.experiments import Rest
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS, RunOptions
from bunker_exudyn.simulation.recorder import chassis_kinematics
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.solver import SimulationDiverged, SolverSettings
from bunker_exudyn.simulation.study import (
    RunControl, Study, VehicleSession, rest_inputs, shift_status)
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK

#: Shortest hold of a command :meth:`SteppingSimulation.step` takes: the simulation time is kept
#: to 1 ps, and a hold shorter than that rounds to no step at all, which the solver took as a
#: failure that stopped the simulation for good (1 us: a thousandth of the shortest solver step
#: worth taking). [s]
MIN_STEP_S = 1e-6


# ------------------------------------------------------------------------------------------
# IMU error model
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ImuNoise:
    """IMU error model: constant bias + bias random walk + white noise, per axis.

    Attributes
    ----------
    accel_white_m_per_s2 : float
        Standard deviation of the white noise of each accelerometer sample. [m/s^2]
    gyro_white_rad_per_s : float
        Standard deviation of the white noise of each gyroscope sample. [rad/s]
    accel_bias_m_per_s2, gyro_bias_rad_per_s : tuple of 3 floats
        Initial bias (IMU axes = vehicle x, y, z). [m/s^2], [rad/s]
    accel_bias_walk_m_per_s2_per_sqrt_s, gyro_bias_walk_rad_per_s_per_sqrt_s : float
        Bias random walk: the bias changes by N(0, sigma^2 dt) between two observations dt
        apart. [m/s^2/sqrt(s)], [rad/s/sqrt(s)]
    seed : int
        Seed of the noise generator (same seed, same noise). [-]
    """

    accel_white_m_per_s2: float = 0.0
    gyro_white_rad_per_s: float = 0.0
    accel_bias_m_per_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gyro_bias_rad_per_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_bias_walk_m_per_s2_per_sqrt_s: float = 0.0
    gyro_bias_walk_rad_per_s_per_sqrt_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("accel_white_m_per_s2", "gyro_white_rad_per_s", "accel_bias_walk_m_per_s2_per_sqrt_s",
                     "gyro_bias_walk_rad_per_s_per_sqrt_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"ImuNoise: {name} must be finite and >= 0 (got {value!r})")
        for name in ("accel_bias_m_per_s2", "gyro_bias_rad_per_s"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"ImuNoise: {name} must be 3 finite numbers (got {getattr(self, name)!r})")


class ImuErrors:
    """Applies an :class:`ImuNoise` model to true IMU signals, observation by observation."""

    def __init__(self, noise: ImuNoise) -> None:
        self.noise = noise
        self.rng = np.random.default_rng(noise.seed)
        self.accel_bias = np.array(noise.accel_bias_m_per_s2, dtype=float)
        self.gyro_bias = np.array(noise.gyro_bias_rad_per_s, dtype=float)
        self.last_time_s: float | None = None
        self.ideal = noise == ImuNoise(seed=noise.seed)  # no error terms: measurements are the truth

    def measure(self, time_s: float, specific_force: np.ndarray, angular_rate: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Measured (specific force [m/s^2], angular rate [rad/s]) at ``time_s`` [s]."""
        if self.ideal:
            return specific_force, angular_rate
        n = self.noise
        dt = 0.0 if self.last_time_s is None else max(time_s - self.last_time_s, 0.0)
        self.last_time_s = time_s
        if dt > 0.0:
            self.accel_bias += n.accel_bias_walk_m_per_s2_per_sqrt_s * math.sqrt(dt) * self.rng.standard_normal(3)
            self.gyro_bias += n.gyro_bias_walk_rad_per_s_per_sqrt_s * math.sqrt(dt) * self.rng.standard_normal(3)
        a = specific_force + self.accel_bias + n.accel_white_m_per_s2 * self.rng.standard_normal(3)
        w = angular_rate + self.gyro_bias + n.gyro_white_rad_per_s * self.rng.standard_normal(3)
        return a, w


# ------------------------------------------------------------------------------------------
# observation and commands
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Observation:
    """What a controller or estimator sees at one instant (time 0 = end of settling).

    Attributes
    ----------
    time_s : float
        [s]
    imu_specific_force_m_per_s2, imu_angular_rate_rad_per_s : ndarray (3,)
        IMU signals in the IMU (= vehicle) frame, with the IMU error model applied. [m/s^2], [rad/s]
    sprocket_speed_rad_per_s, sprocket_torque_N_m : tuple (right, left)
        Measured sprocket speeds relative to the chassis and chain torques. [rad/s], [N m]
    position_m : ndarray (3,)
        Ground truth: chassis reference point, world. [m]
    rpy_rad : ndarray (3,)
        Ground truth: roll, pitch, yaw. [rad]
    velocity_m_per_s, velocity_vehicle_m_per_s : ndarray (3,)
        Ground truth velocity, world and vehicle frame. [m/s]
    angular_velocity_rad_per_s : ndarray (3,)
        Ground truth angular velocity, world. [rad/s]
    track_slip : tuple (right, left)
        Longitudinal slip 1 - v_track / (r omega_s) of each track, NaN while a sprocket stands
        (:func:`~bunker_exudyn.physics.skid_steer.track_slip`). [-]
    """

    time_s: float
    imu_specific_force_m_per_s2: np.ndarray
    imu_angular_rate_rad_per_s: np.ndarray
    sprocket_speed_rad_per_s: tuple[float, float]
    sprocket_torque_N_m: tuple[float, float]
    position_m: np.ndarray
    rpy_rad: np.ndarray
    velocity_m_per_s: np.ndarray
    velocity_vehicle_m_per_s: np.ndarray
    angular_velocity_rad_per_s: np.ndarray
    track_slip: tuple[float, float]

    @property
    def yaw_rad(self) -> float:
        """Heading. [rad]"""
        return float(self.rpy_rad[2])

    @property
    def forward_speed_m_per_s(self) -> float:
        """Ground-truth forward speed (vehicle x). [m/s]"""
        return float(self.velocity_vehicle_m_per_s[0])

    @property
    def yaw_rate_rad_per_s(self) -> float:
        """Ground-truth yaw rate (world z). [rad/s]"""
        return float(self.angular_velocity_rad_per_s[2])


def _checked(label: str, option: str, value: float) -> float:
    """A command value inside the range its run option declares (RUN_OPTION_FIELDS)."""
    try:
        return RUN_OPTION_FIELDS[option].check(value)
    except ValueError as exc:
        raise ValueError(f"step: {label} {exc}") from None


def sprocket_command(sprocket_rad_per_s: tuple[float, float] | None = None, v_m_per_s: float | None = None,
                     omega_rad_per_s: float | None = None, controller: ControllerMap = DEFAULT_CONTROLLER_MAP
                     ) -> tuple[float, float, float, float]:
    """(right, left) sprocket reference [rad/s] and the (V, omega) command [m/s, rad/s] (NaN for a
    direct sprocket command) from either form of command; ValueError on a bad command.

    (V, omega) maps through the robot's own controller (:class:`ControllerMap`), as the
    commanded profiles of the studies do.
    """
    direct = sprocket_rad_per_s is not None
    if direct == (v_m_per_s is not None or omega_rad_per_s is not None):
        raise ValueError("step: give either sprocket_rad_per_s=(right, left) or v_m_per_s/omega_rad_per_s")
    if direct:
        try:
            right, left = (float(x) for x in sprocket_rad_per_s)
        except (TypeError, ValueError):
            raise ValueError(f"step: sprocket_rad_per_s must be two numbers (right, left), got "
                             f"{sprocket_rad_per_s!r}") from None
        for name, w in (("right", right), ("left", left)):
            _checked(f"{name} sprocket speed", "sprocket_speed_rad_per_s", w)
        return right, left, math.nan, math.nan
    v = _checked("v_m_per_s", "v_m_per_s", 0.0 if v_m_per_s is None else v_m_per_s)
    omega = _checked("omega_rad_per_s", "omega_rad_per_s", 0.0 if omega_rad_per_s is None else omega_rad_per_s)
    right, left = controller.wheel_speeds(v, omega)
    return float(right), float(left), v, omega


@dataclass
class CommandLog:
    """Commands in time order: (t [s], right [rad/s], left [rad/s], V [m/s], omega [rad/s])."""

    rows: list = field(default_factory=list)

    def add(self, t_s: float, right: float, left: float, v: float, omega: float) -> None:
        if self.rows and abs(self.rows[-1][0] - t_s) < 1e-12:
            self.rows[-1] = (t_s, right, left, v, omega)
        else:
            self.rows.append((t_s, right, left, v, omega))

    def channels(self, time_s: np.ndarray) -> dict[str, np.ndarray]:
        """The held command at the sample times ``time_s`` (zero before the first command)."""
        names = ("inputs/command_sprocket_speed_right_rad_per_s", "inputs/command_sprocket_speed_left_rad_per_s",
                 "inputs/command_v_m_per_s", "inputs/command_omega_rad_per_s")
        if not self.rows:
            return {name: np.zeros_like(time_s) for name in names}
        table = np.array(self.rows, dtype=float)
        k = np.searchsorted(table[:, 0], time_s + 1e-12, side="right") - 1
        out = {}
        for j, name in enumerate(names, start=1):
            column = np.where(k >= 0, table[np.clip(k, 0, None), j], 0.0)
            out[name] = column
        return out


class SteppingSimulation:
    """Common part of the stepping API: command checking, time keeping, IMU errors, saving.

    Subclasses implement ``_advance(end_s, right, left)`` (integrate to user time ``end_s`` [s]
    with the held sprocket reference), ``_truth()`` (the noise-free observation) and
    ``result()``.
    """

    name = "closed-loop"

    def __init__(self, imu_noise: ImuNoise = ImuNoise(), controller: ControllerMap = DEFAULT_CONTROLLER_MAP) -> None:
        self.imu = ImuErrors(imu_noise)
        self.imu_noise = imu_noise
        self.controller = controller
        self.commands = CommandLog()
        self.diverged: str | None = None

    @property
    def time_s(self) -> float:
        """Current time (0 = end of settling). [s]"""
        raise NotImplementedError

    def _advance(self, end_s: float, right: float, left: float) -> None:
        raise NotImplementedError

    def _truth(self) -> Observation:
        raise NotImplementedError

    def result(self) -> Result:
        raise NotImplementedError

    def observe(self) -> Observation:
        """The current observation, IMU error model applied."""
        truth = self._truth()
        if self.imu.ideal:
            return truth
        a, w = self.imu.measure(truth.time_s, truth.imu_specific_force_m_per_s2, truth.imu_angular_rate_rad_per_s)
        return replace(truth, imu_specific_force_m_per_s2=a, imu_angular_rate_rad_per_s=w)

    def step(self, duration_s: float, sprocket_rad_per_s: tuple[float, float] | None = None,
             v_m_per_s: float | None = None, omega_rad_per_s: float | None = None) -> None:
        """Hold a command for ``duration_s`` [s] and integrate.

        The command is either the sprocket speeds ``sprocket_rad_per_s = (right, left)`` [rad/s]
        or a forward speed ``v_m_per_s`` [m/s] and yaw rate ``omega_rad_per_s`` [rad/s] (mapped
        like the robot's controller does). Raises ValueError on a bad command and
        :class:`SimulationDiverged` when the model diverges (the data up to then stays
        available through :meth:`result` / :meth:`save`).
        """
        if self.diverged is not None:
            raise SimulationDiverged(self.time_s, f"already stopped: {self.diverged}")
        if isinstance(duration_s, bool) or not (isinstance(duration_s, numbers.Real) and math.isfinite(duration_s)
                                                and MIN_STEP_S <= duration_s <= 3600.0):
            raise ValueError(f"step: duration_s must be in [{MIN_STEP_S:g}, 3600] s (got {duration_s!r:.40})")
        right, left, v, omega = sprocket_command(sprocket_rad_per_s, v_m_per_s, omega_rad_per_s, self.controller)
        t0 = self.time_s
        self.commands.add(t0, right, left, v, omega)
        # round away the drift of summed control periods (0.1 + 0.2 != 0.3) below 1 ps
        self._advance(round(t0 + float(duration_s), 12), right, left)

    def save(self, path: str | Path) -> Path:
        """Write :meth:`result` to ``path`` (HDF5, the study format). Returns the path."""
        return self.result().to_hdf5(path)


# ------------------------------------------------------------------------------------------
# full multibody model
# ------------------------------------------------------------------------------------------
class Simulation(SteppingSimulation):
    """One simulation of an experiment with the full multibody model: run it to its end, or step
    it with a controller in the loop. Every front door uses it (the CLI, sweeps, the validation
    report, the stepping API, Gymnasium, the FMU); the build, settling and run are
    :class:`~bunker_exudyn.simulation.study.VehicleSession`'s, the one orchestration.

    ::

        import bunker_exudyn as bx
        sim = bx.Simulation(bx.StepSteer(v_m_per_s=0.3), bx.ParameterSet.load(profile="physical"),
                            solver=bx.SolverSettings(step_s=1e-3), elements_per_track=80,
                            control=bx.RunControl(max_wall_s=600.0))
        result = sim.run()                  # the experiment's own inputs, to its end

    or, instead of :meth:`run`, ``sim.step(0.02, v_m_per_s=0.5)`` / ``sim.observe()`` (the
    controller drives; the experiment's inputs and duration are not used) and :meth:`result`.
    The vehicle is built and settled when first needed: by :meth:`run`, or by the first
    :meth:`step`, :meth:`observe` or look at :attr:`model` (then with zero input for
    ``settle_s``; time 0 is the end of settling). A simulation is run or stepped, not both.

    Parameters
    ----------
    experiment : experiment or Study
        What the vehicle does (:class:`~bunker_exudyn.simulation.experiments.StepSteer`,
        ``bx.EXPERIMENTS["fig15"]``, ...: anything with ``.study(options, parameters)``), or a
        :class:`Study` made already (then ``parameters`` and ``options`` are not given).
    parameters : ParameterSet, optional
        The vehicle and the terrain with its soil (default: the options' vehicle and terrain,
        else the built-in vehicle on the experiment's default terrain).
    options : RunOptions, optional
        Any run option (pose, settling, solver options, soil memory, ...), as the command line's.
    solver : SolverSettings, optional
        Replaces the solver settings the options give (solver choices only).
    elements_per_track : int, optional
        The belt's discretisation: rigid elements per track (default 80, the paper's).
    control : RunControl, optional
        How the run is watched and kept (progress, wall-time limit, checkpoints, settle cache,
        stop); ``max_wall_s`` and ``settle_cache`` may also be given as keywords.
    imu_noise : ImuNoise
        IMU error model of :meth:`observe`.
    controller : ControllerMap
        Map of (V, omega) commands to sprocket speeds.
    customise : callable, optional
        ``customise(mbs, model)`` adds your own Exudyn items (a payload, a sensor, a load) to the
        assembled vehicle before the solver starts; the system is assembled again after it. The
        vehicle's nodes, bodies and markers are in ``model`` (:class:`VehicleModel`). A customised
        system settles itself (the settle cache, which cannot know your items, is not used).
    """

    def __init__(self, experiment: Study | Any, parameters: ParameterSet | None = None, *,
                 options: RunOptions | None = None, solver: SolverSettings | None = None,
                 elements_per_track: int | None = None, control: RunControl | None = None,
                 imu_noise: ImuNoise = ImuNoise(), controller: ControllerMap = DEFAULT_CONTROLLER_MAP,
                 max_wall_s: float | None = None, settle_cache: SettleCache | None = None,
                 customise: Callable[[Any, VehicleModel], None] | None = None) -> None:
        super().__init__(imu_noise, controller)
        if isinstance(experiment, Study):
            if parameters is not None or options is not None:
                raise TypeError("Simulation: a Study has its parameters and options already; give an experiment "
                                "(e.g. bx.StepSteer()) to set them")
            study = experiment
        elif callable(getattr(experiment, "study", None)):
            study = experiment.study(options or RunOptions(), parameters)
        else:
            raise TypeError(f"Simulation: {experiment!r} is neither an experiment (with .study(options, parameters)) "
                            f"nor a Study")
        if solver is not None:
            study = replace(study, solver=solver)
        if elements_per_track is not None:
            study = replace(study, elements_per_track=elements_per_track)
        given = {name: value for name, value in (("max_wall_s", max_wall_s), ("settle_cache", settle_cache))
                 if value is not None}
        self.study = study
        self.name = study.name
        self.control = replace(control or RunControl(), **given)
        self._customise = customise
        self._settle_s = study.settle_s
        self._session: VehicleSession | None = None
        self._run_result: Result | None = None
        self._closed = False

    # -- run -------------------------------------------------------------------------------
    def run(self) -> Result:
        """Build, settle and run the experiment's own inputs to its end, and return the result
        (never raises on divergence: the result's status says, with everything up to then)."""
        if self._session is not None or self._run_result is not None:
            raise RuntimeError("Simulation.run: this simulation was stepped or run already; create another")
        self._run_result = self.study.run(self.control, customise=self._customise)
        return self._run_result

    # -- stepping --------------------------------------------------------------------------
    def _live(self) -> VehicleSession:
        """The stepped vehicle: built and settled at the first need (controller in the loop)."""
        if self._session is None:
            if self._run_result is not None:
                raise RuntimeError("Simulation: run() has used this simulation; create another to step")
            self.drive = LiveFilteredSpeeds(self.study.params.drive.speed_filter_cutoff_Hz, "controller in the loop")
            # built and settled as Study.run builds and settles (one VehicleSession), so that both
            # take the same steps
            self._session = session = VehicleSession(self.study, self.drive, control=self.control,
                                                     customise=self._customise)
            if not session.settle():
                _, _, status = session.runner.snapshot()
                self.diverged = shift_status(status, self._settle_s)
            if self._settle_s > 0.0 and self.diverged is None:
                self._solve_to(self._settle_s)
            if self.diverged is not None:
                raise SimulationDiverged(self.time_s, f"during settling: {self.diverged}")
        return self._session

    @property
    def model(self) -> VehicleModel:
        """The vehicle's Exudyn items (:class:`VehicleModel`), built and settled at first use."""
        return self._live().model

    @property
    def runner(self):
        """The solver loop of the stepped vehicle (:class:`~bunker_exudyn.simulation.runner.Runner`)."""
        return self._live().runner

    @property
    def rolling_radius_m(self) -> float:
        """The belt's effective rolling radius on the sprocket (the slip's reference). [m]"""
        return effective_rolling_radius(self.study.params, self.model.tracks["left"].layout)

    @property
    def settled_state(self) -> str:
        """How the settled state was reached: ``"computed"``, ``"computed and kept ..."`` or
        ``"restored from ..."`` (a settle cache; the result attribute ``settled_state``)."""
        if self._run_result is not None:
            return self._run_result.attributes["settled_state"]
        return self._live().plan.description

    @property
    def exudyn_system(self):
        """The Exudyn ``MainSystem`` (``mbs``) of the vehicle, for reading any item's output (items
        are added with ``customise``; adding them later needs a new Simulation)."""
        return self._live().mbs

    @property
    def exudyn_container(self):
        """The Exudyn ``SystemContainer`` holding :attr:`exudyn_system` (e.g. for visualisation)."""
        return self._live().container

    @property
    def time_s(self) -> float:
        if self._session is None:
            return 0.0
        # rounded to 1 ps: the solver time minus the settling time carries rounding noise, and a
        # loop `while sim.time_s < 0.3` must not take one step too many
        return round(self._session.runner.time_s - self._settle_s, 12)

    @classmethod
    def create(cls, terrain: str | None = None, params: str | None = None, elements: int = DEFAULT_ELEMENTS_PER_TRACK,
               profile: str = DEFAULT_PROFILE, overrides: list[str] | None = None, x_m: float = 0.0, y_m: float = 0.0, yaw_deg: float = 0.0,
               settle_s: float | None = None, step_s: float | None = None, newton_tolerance: float | None = None,
               record_element_fields: bool = False,
               imu_noise: ImuNoise = ImuNoise(), max_wall_s: float | None = None,
               settle_cache: SettleCache | None = None,
               customise: Callable[[Any, VehicleModel], None] | None = None,
               options: RunOptions | None = None) -> "Simulation":
        """A simulation set up like ``bunker-exudyn run`` would from the same options.

        ``options`` (a :class:`~bunker_exudyn.simulation.options.RunOptions`, any run option:
        e.g. ``RunOptions(newton_acceleration=3, memory_cell_m=0.05)``) replaces the keywords
        that are run options (terrain ... newton_tolerance); its inputs and duration are not used
        (the controller drives).

        ``terrain`` is a built-in terrain or soil name or a TOML path (default linoleum),
        ``params`` a vehicle TOML (default built-in), ``profile`` the model profile
        (``authors`` or ``physical``, as ``--profile``), ``overrides`` ``PATH=VALUE`` strings like
        ``--set`` (applied on top of the profile; ``soil.<field>=value`` sets the terrain's soil),
        ``step_s`` and ``newton_tolerance`` the solver's step [s] and Newton relative tolerance
        (None: the defaults, as the CLI's). Per-element ground fields are not recorded unless
        asked (they dominate the result size and the Python cost of sampling).
        """
        if options is None:
            options = RunOptions(terrain=terrain, params=params, elements=elements,
                                 profile=RUN_OPTION_FIELDS["profile"].check(profile), overrides=tuple(overrides or ()),
                                 x_m=x_m, y_m=y_m, yaw_deg=yaw_deg, settle_s=settle_s, step_s=step_s,
                                 newton_tolerance=newton_tolerance)
        options = replace(options, inputs=None, duration_s=1.0)
        study = replace(Rest(name="closed-loop", description="controller in the loop").study(options),
                        record_element_fields=record_element_fields)
        return cls(study, imu_noise=imu_noise, max_wall_s=max_wall_s, settle_cache=settle_cache, customise=customise)

    def _solve_to(self, solver_end_s: float) -> None:
        if self._closed:
            raise RuntimeError("Simulation: closed (close() was called); create a new one")
        if not self.runner.advance(solver_end_s):
            _, _, status = self.runner.snapshot(solver_end_s)
            self.diverged = shift_status(status, self._settle_s)

    def _advance(self, end_s: float, right: float, left: float) -> None:
        runner = self.runner  # builds and settles the vehicle at its first step (which makes the drive)
        self.drive.set_reference(runner.time_s, right, left)
        self._solve_to(end_s + self._settle_s)
        if self.diverged is not None:
            raise SimulationDiverged(self.time_s, self.diverged)

    def _truth(self) -> Observation:
        mbs = self.exudyn_system
        kin = chassis_kinematics(mbs, self.model)
        rot, omega = kin["rotation"], kin["chassis/angular_velocity_rad_per_s"]
        speeds, torques = {}, {}
        for side, tm in self.model.tracks.items():
            speeds[side], torques[side] = sprocket_state(mbs, tm, rot, omega)
        gauge = self.study.params.chassis.track_gauge_m
        yaw_rate = float(kin["imu/angular_rate_rad_per_s"][2])
        v_x = float(kin["chassis/velocity_vehicle_m_per_s"][0])
        slip = tuple(track_slip(v_x, yaw_rate, y, self.rolling_radius_m, speeds[side])
                     for side, y in (("right", -0.5 * gauge), ("left", 0.5 * gauge)))
        return Observation(
            time_s=self.time_s, imu_specific_force_m_per_s2=kin["imu/specific_force_m_per_s2"],
            imu_angular_rate_rad_per_s=kin["imu/angular_rate_rad_per_s"],
            sprocket_speed_rad_per_s=(speeds["right"], speeds["left"]),
            sprocket_torque_N_m=(torques["right"], torques["left"]), position_m=kin["chassis/position_m"],
            rpy_rad=kin["chassis/rpy_rad"], velocity_m_per_s=kin["chassis/velocity_m_per_s"],
            velocity_vehicle_m_per_s=kin["chassis/velocity_vehicle_m_per_s"],
            angular_velocity_rad_per_s=kin["chassis/angular_velocity_rad_per_s"], track_slip=slip)

    def result(self) -> Result:
        """Everything recorded so far, in the study result format (time 0 = end of settling).

        Status ``completed`` unless the model diverged. The held commands are the channels
        ``inputs/command_*``; the attributes carry the provenance of a study. After :meth:`run`:
        that run's result.
        """
        if self._run_result is not None:
            return self._run_result
        channels, stats, status = self.runner.snapshot(self.runner.time_s)
        status = self.diverged or shift_status(status, self._settle_s)
        study = replace(self.study, inputs=rest_inputs(max(self.time_s, 0.01)), duration_s=max(self.time_s, 0.0))
        result = self._session.result(
            channels, stats, status, keep_settling=self.diverged is not None, study=study,
            extra=lambda kept: self.commands.channels(kept["time_s"]) if "time_s" in kept else {})
        result.attributes.update({"inputs_source": "controller in the loop (stepping API)", "inputs_sha256": "",
                                  "imu_noise": asdict(self.imu_noise), "controller_map": asdict(self.controller)})
        if self._customise is not None:  # the file says the system is not the built-in vehicle alone
            result.attributes["customised_by"] = getattr(self._customise, "__qualname__", repr(self._customise))
        return result

    def close(self) -> None:
        """Release the solver (the recorded data stays available)."""
        if not self._closed:
            self._closed = True
            if self._session is not None:
                self._session.runner.finish(self._session.runner.time_s)


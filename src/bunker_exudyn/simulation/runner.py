"""Solver settings, running, observing and recording a vehicle simulation (Exudyn adapter)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import exudyn as exu
import numpy as np

from bunker_exudyn.model.contact_manager import ContactManager, NonFiniteTerrain, RigidNodeReader
from bunker_exudyn.simulation.energy import EnergyAccount
from bunker_exudyn.model.track_geometry import WHEEL_NAMES
from bunker_exudyn.simulation.drive_filter import FilteredSpeeds
from bunker_exudyn.physics.motor import MotorEnvelope, anti_windup_offset
from bunker_exudyn.simulation.stopping import StopRequest
from bunker_exudyn.physics.element_contact import (
    OUT_PRESSURE, OUT_SHEAR, OUT_SOIL_SINKAGE, OUT_TOTAL_SINKAGE, OUTPUT_COLUMNS, contact_summary,
    track_terrain_fields)
from bunker_exudyn.model.vehicle import FORCE_PATHS, Pose, VehicleBuilder, VehicleModel, sprocket_state

OVT = exu.OutputVariableType


@dataclass(frozen=True)
class SolverSettings:
    """Implicit generalized-alpha settings (see ../shared/reference/exudyn_notes.md).

    Attributes
    ----------
    step_s : float
        Fixed time step (the solver may reduce it adaptively on Newton failure). [s]
    newton_relative_tolerance : float
        Newton relative tolerance. [-]
    spectral_radius : float
        Generalized-alpha spectral radius rho_inf. [-]
    modified_newton : bool
        Reuse the Jacobian across steps while Newton converges.
    jacobian_once_per_step : bool
        Modified Newton with a fresh Jacobian at the start of every step (overrides
        ``modified_newton``): the default, 1.45x cheaper than a Jacobian per iteration.
    max_newton_iterations : int
        Iterations before the step is cut and retried. [-]
    record_interval_s : float
        Sampling interval of the result channels. [s]
    force_path : str
        ``"compiled"``: the belt forces in one compiled Exudyn object with its own sparse
        Jacobian (:mod:`bunker_exudyn.model.compiled_forces`); ``"connectors"``: one Exudyn connector
        per bushing, pair and element with the same laws and Exudyn's numerical Jacobian (the
        slow reference).
    """

    # 2 ms: the compiled path converges at it with the Stribeck velocities of data/vehicles
    # (issue 15, docs/performance.md); the solver halves a step whose Newton fails
    step_s: float = 2e-3
    newton_relative_tolerance: float = 1e-4
    newton_absolute_tolerance: float = 1e-6
    spectral_radius: float = 0.8
    modified_newton: bool = False  # Jacobian kept across steps: measured 1.7x more steps (contacts change every step)
    record_interval_s: float = 0.01
    # measured: Newton that has not converged in 8 iterations is cycling (a period-4 limit cycle
    # of the roller friction near its Stribeck peak), not converging slowly; failing after 8
    # instead of 25 gives bit-identical results at 1.5x less Newton work (bench/README)
    max_newton_iterations: int = 8
    # modified Newton with one fresh Jacobian at the start of every step (Exudyn's
    # modifiedNewtonJacUpdatePerStep) instead of one per iteration; measured on a 2 s commanded
    # step steer (N = 80): 1.45x less CPU, V +0.001 %, yaw rate +0.009 % (bench --reference)
    jacobian_once_per_step: bool = True
    numerical_ode2_jacobian: bool = True
    force_path: str = "compiled"
    # modified Newton recomputes the Jacobian when an iteration reduces the error by less than
    # this factor (Exudyn's modifiedNewtonContractivity; its default 0.5 gave 1.3-1.5 Jacobians
    # per step at h = 2 ms, 0.8 gives 1.15 at 6 % more Newton iterations: 5-10 % less time)
    newton_contractivity: float = 0.8
    # Exudyn's reuse of the sparse LU's symbolic analysis: off, it gained 6 % (measured) and its
    # safety rests on Exudyn noticing pattern changes by the number of nonzeros alone
    reuse_analyzed_pattern: bool = False
    # compiled path: numerical (True) or Exudyn's analytic (False) Jacobians of the suspension
    # springs, chain and stops; the analytic ones give the same steps and 1 ms less per Jacobian
    numerical_connector_jacobian: bool = False
    # settling: after this time the vehicle is nearly at rest and the solver keeps its Jacobian
    # across steps until the settled state is taken (settling.run_settling; measured on the
    # floor: the last 0.3 s of a 0.5 s settling need 6 Jacobians instead of 99, 19 % less CPU
    # for the settling, the settled state within 2e-8 m); 0 keeps one Jacobian per step [s]
    settling_jacobian_reuse_after_s: float = 0.2
    # steps at the reduced size after a step failed before the solver doubles it again
    # (Exudyn's adaptiveStepRecoverySteps; its default 10 spent a third of the steps at half
    # size; 3 needs 13 % less Jacobian and Newton work on the bench cases, docs/performance.md)
    step_recovery_steps: int = 3
    # the energy account of every run (bunker_exudyn.simulation.energy; compiled path): two evaluations of
    # the belt kernels per step, measured ~3 % of the run time; off for the last bit of speed
    energy_account: bool = True

    def __post_init__(self) -> None:
        if self.force_path not in FORCE_PATHS:
            raise ValueError(f"SolverSettings.force_path must be one of {FORCE_PATHS}, got {self.force_path!r}")
        for name, lo, hi in (("step_s", 1e-5, 0.01), ("record_interval_s", 1e-4, 1.0),
                             ("newton_relative_tolerance", 1e-14, 0.1), ("newton_absolute_tolerance", 0.0, 1.0),
                             ("spectral_radius", 0.0, 1.0), ("newton_contractivity", 0.0, 1.0),
                             ("settling_jacobian_reuse_after_s", 0.0, 100.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise ValueError(f"SolverSettings.{name} must be a number in [{lo:g}, {hi:g}], got {value!r}")
        for name in ("max_newton_iterations", "step_recovery_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1000:
                raise ValueError(f"SolverSettings.{name} must be an integer in [1, 1000], got {value!r}")


class SimulationDiverged(RuntimeError):
    """The run stopped before its end; ``time_s`` and the reason are in the message."""

    def __init__(self, time_s: float, reason: str) -> None:
        super().__init__(f"diverged at t = {time_s:.4f} s: {reason}")
        self.time_s = time_s
        self.reason = reason


def rpy_from_matrix(r: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw (z-y-x intrinsic, REP 103) of a rotation matrix. [rad]"""
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def chassis_kinematics(mbs, model: VehicleModel) -> dict[str, np.ndarray]:
    """Chassis pose and motion, and the IMU signals, at the current state.

    Keys (as the result channels): ``chassis/position_m``, ``chassis/rpy_rad`` (roll, pitch,
    yaw), ``chassis/velocity_m_per_s`` and ``chassis/angular_velocity_rad_per_s`` (world),
    ``chassis/velocity_vehicle_m_per_s`` (vehicle frame), ``imu/specific_force_m_per_s2`` and
    ``imu/angular_rate_rad_per_s`` (IMU = vehicle frame, at the IMU point), ``imu/position_m``;
    plus ``rotation`` (vehicle -> world matrix).
    """
    g = np.array([0.0, 0.0, -model.params.environment.gravity_m_per_s2])
    n = model.chassis_node
    pos = np.array(mbs.GetNodeOutput(n, OVT.Position))
    rot = np.array(mbs.GetNodeOutput(n, OVT.RotationMatrix)).reshape(3, 3)
    vel = np.array(mbs.GetNodeOutput(n, OVT.Velocity))
    omega = np.array(mbs.GetNodeOutput(n, OVT.AngularVelocity))
    acc = np.array(mbs.GetNodeOutput(n, OVT.Acceleration))
    alpha = np.array(mbs.GetNodeOutput(n, OVT.AngularAcceleration))
    # IMU at its point, vehicle frame: specific force and angular rate
    r_imu = rot @ model.imu_local_m
    a_imu = acc + np.cross(alpha, r_imu) + np.cross(omega, np.cross(omega, r_imu))
    return {"rotation": rot, "chassis/position_m": pos, "chassis/rpy_rad": np.array(rpy_from_matrix(rot)),
            "chassis/velocity_m_per_s": vel, "chassis/angular_velocity_rad_per_s": omega,
            "chassis/velocity_vehicle_m_per_s": rot.T @ vel,
            "imu/specific_force_m_per_s2": rot.T @ (a_imu - g), "imu/angular_rate_rad_per_s": rot.T @ omega,
            "imu/position_m": pos + r_imu}


@dataclass
class Recorder:
    """Samples the result channels of a running simulation into lists (then arrays)."""

    model: VehicleModel
    drive: FilteredSpeeds
    record_element_fields: bool = True
    channels: dict = field(default_factory=dict)
    energy: EnergyAccount | None = None

    def __post_init__(self) -> None:
        self.readers = {side: RigidNodeReader(self.model.mbs, tm.element_nodes) for side, tm in self.model.tracks.items()}

    def _add(self, name: str, value) -> None:
        self.channels.setdefault(name, []).append(value)

    def sample(self, mbs, t: float) -> None:
        m = self.model
        self._add("time_s", t)
        kin = chassis_kinematics(mbs, m)
        for name in ("chassis/position_m", "chassis/rpy_rad", "chassis/velocity_m_per_s",
                     "chassis/angular_velocity_rad_per_s", "chassis/velocity_vehicle_m_per_s",
                     "imu/specific_force_m_per_s2", "imu/angular_rate_rad_per_s", "imu/position_m"):
            self._add(name, kin[name])
        rot, omega = kin["rotation"], kin["chassis/angular_velocity_rad_per_s"]
        ref = self.drive.speed(t)
        self._add("inputs/sprocket_speed_right_rad_per_s", float(ref[0]))
        self._add("inputs/sprocket_speed_left_rad_per_s", float(ref[1]))
        total_force = np.zeros(3)
        for side, tm in m.tracks.items():
            speed, torque = sprocket_state(mbs, tm, rot, omega)
            self._add(f"{side}/sprocket_speed_rad_per_s", speed)
            self._add(f"{side}/sprocket_torque_N_m", torque)
            forces, fields_ = self._ground(mbs, side, tm)
            total_force += forces.sum(axis=0)
            self._add(f"track_{side}/wheel_position_m",
                      np.array([mbs.GetNodeOutput(tm.wheel_nodes[w], OVT.Position) for w in WHEEL_NAMES]))
            if self.record_element_fields:
                self._add(f"track_{side}/element_ground_force_N", forces)
                for name, values in fields_.items():
                    self._add(f"track_{side}/{name}", values)
        self._add("ground/force_N", total_force)
        self._add("ground/normal_force_N", float(total_force[2]))
        if self.energy is not None:
            for name, value in self.energy.channels().items():
                self._add(name, value)

    def _ground(self, mbs, side: str, tm) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Ground force per element (n, 3) [N] and the per-point and per-element contact fields,
        from the compiled element-terrain law the solve uses (:func:`track_terrain_fields`).

        Per point (n, max points; NaN where an element has fewer points): total and soil
        sinkage [m], pressure and shear stress [Pa], world position (n, max points, 3) [m]
        (the areas are the result attribute ``contact_point_area_m2``). Per element (n,): deepest soil sinkage and
        rubber deflection [m], area-weighted mean pressure and shear stress over the element's
        ground face [Pa], and the mean soil sinkage of the element's grouser tips [m] (NaN without
        a grouser); see :func:`contact_summary`. The paper's Fig. 19 is column 12
        (element 13) of ``element_grouser_sinkage_m``.
        """
        points, tables, gc = tm.points, self.model.terrain_tables, self.model.params.ground_contact
        reader = self.readers[side]
        pos, rot = reader.read(mbs)
        vel, omega = reader.read_velocities(mbs, rot)
        out = np.zeros((len(points.element), OUTPUT_COLUMNS))
        wrench = np.zeros((len(pos), 6))
        track_terrain_fields(pos, rot, vel, omega, points.starts, points.counts, points.reals, points.ints,
                             points.state.anchor_m, points.state.in_contact, tables.surface, points.planes,
                             tables.soils, gc.rubber_damping_Pa_s_per_m,
                             gc.slip_velocity_regularisation_m_per_s, out, wrench)
        n, slot = len(pos), np.arange(len(points.element)) - points.starts[points.element]
        n_pts = int(points.counts.max())

        def per_point(values: np.ndarray) -> np.ndarray:
            grid = np.full((n, n_pts) + values.shape[1:], np.nan)
            grid[points.element, slot] = values
            return grid

        fields_ = {name: per_point(out[:, column]) for name, column in (
            ("point_total_sinkage_m", OUT_TOTAL_SINKAGE), ("point_soil_sinkage_m", OUT_SOIL_SINKAGE),
            ("point_pressure_Pa", OUT_PRESSURE), ("point_shear_stress_Pa", OUT_SHEAR))}
        fields_.update(zip(("element_soil_sinkage_m", "element_rubber_deflection_m", "element_pressure_Pa",
                            "element_shear_stress_Pa", "element_grouser_sinkage_m"), contact_summary(points, out)))
        fields_["point_position_m"] = per_point(points.world(pos, rot))
        return wrench[:, :3], fields_

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.channels.items()}


@dataclass
class RunStatistics:
    """Solver effort of a run; ``step_log`` rows are (t [s], wall [s], step size [s], cumulative
    Newton iterations, cumulative Jacobians) at the start of every step; ``timer_s`` is Exudyn's
    CPU-time split [s] (Jacobian including the Python user functions it calls, factorization,
    right-hand side, Python pre-step work, total); ``cpu_s`` the process CPU time [s]."""

    wall_s: float = 0.0
    cpu_s: float = 0.0
    steps: int = 0
    newton_iterations: int = 0
    jacobians: int = 0
    simulated_s: float = 0.0
    step_log: list = field(default_factory=list)
    timer_s: dict = field(default_factory=dict)
    bogie_stop_misses: int = 0


def configure(settings: SolverSettings, end_s: float, start_s: float = 0.0) -> exu.SimulationSettings:
    """Exudyn SimulationSettings for a run from ``start_s`` to ``end_s``."""
    sim = exu.SimulationSettings()
    ti = sim.timeIntegration
    ti.startTime = start_s
    ti.endTime = end_s
    ti.numberOfSteps = max(1, int(round((end_s - start_s) / settings.step_s)))
    ti.newton.useModifiedNewton = settings.modified_newton
    ti.newton.relativeTolerance = settings.newton_relative_tolerance
    ti.newton.absoluteTolerance = settings.newton_absolute_tolerance
    ti.newton.maxIterations = settings.max_newton_iterations
    if settings.jacobian_once_per_step:
        ti.newton.useModifiedNewton = True
        ti.newton.modifiedNewtonJacUpdatePerStep = True
        ti.newton.maxModifiedNewtonIterations = settings.max_newton_iterations
        ti.newton.modifiedNewtonContractivity = settings.newton_contractivity
    ti.generalizedAlpha.spectralRadius = settings.spectral_radius
    # start from zero accelerations: the initial state is a constructed (near-)equilibrium, and
    # accelerations computed from its residual imbalances ruin the first predictor (measured:
    # the first step failed with them)
    ti.generalizedAlpha.computeInitialAccelerations = False
    # numerical Jacobians for all ODE2 objects: with Exudyn's analytic body/spring Jacobians
    # Newton converged only linearly while the belt circulated (8-13 iterations per step, 3.5
    # Jacobians per step, 60 % of steps cut); with numerical ones it takes 2 (measured,
    # bench/NOTES in the README)
    ti.newton.numericalDifferentiation.forODE2 = settings.numerical_ode2_jacobian
    if settings.force_path == "compiled":
        # the compiled object brings its Jacobian, which Exudyn uses only with forODE2 off; the
        # joints and suspension connectors keep numerical Jacobians
        ti.newton.numericalDifferentiation.forODE2 = False
        ti.newton.numericalDifferentiation.forODE2Connectors = settings.numerical_connector_jacobian
    ti.adaptiveStep = True
    ti.adaptiveStepRecoverySteps = settings.step_recovery_steps
    ti.verboseMode = 0
    sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    sim.linearSolver.reuseAnalyzedPattern = settings.reuse_analyzed_pattern
    sim.solution.file.write = False
    sim.show.computationTime = True  # fills the solver's CPU-time split (RunStatistics.timer_s)
    return sim


class ChainReference:
    """The drive input as the chain connectors' offsets (facts §3.5): rotor angle and speed
    relative to the chassis, divided by the chain ratio, so that the chain torque is
    K (theta_ref - phi) + D (w_ref - w) on the sprocket.

    The implicit solver evaluates a step's equations at its end time, so :meth:`apply` is called
    with each step's end time before the step (and with the start time before the first); a
    sample taken in the pre-step, before :meth:`apply`, therefore reads the torque with the
    reference of its own state's time.
    """

    def __init__(self, model: VehicleModel, drive: FilteredSpeeds) -> None:
        self.chains = (model.tracks["right"].sprocket_chain, model.tracks["left"].sprocket_chain)
        self.drive, self.ratio = drive, model.params.drive.chain_ratio
        d = model.params.drive
        # motor option: the envelope, and how far each reference angle is held behind the
        # command's integral by the anti-windup [rad]
        self.envelope = MotorEnvelope.of(d) if d.source == "motor" else None
        self.stiffness = d.controller_gains()[0]
        self.held_back_rad = [0.0, 0.0]

    def apply(self, mbs, t_s: float, step_s: float = 0.0) -> None:
        """Set the offsets to the reference at time ``t_s`` [s], the end of the coming step of
        size ``step_s`` [s] (with the motor option, the reference angle held back where the
        controller saturates, :func:`anti_windup_offset`, at the rotation predicted for t_s)."""
        speed, angle = self.drive.state(t_s)
        for index, chain in enumerate(self.chains):
            offset, speed_offset = float(angle[index]) / self.ratio, float(speed[index]) / self.ratio
            if self.envelope is not None:
                rotation = float(mbs.GetObjectOutput(chain, OVT.Rotation))
                rate = float(mbs.GetObjectOutput(chain, OVT.AngularVelocityLocal))
                held = anti_windup_offset(offset - self.held_back_rad[index], rotation + rate * step_s, self.stiffness,
                                          self.envelope.sprocket_torque_limit_N_m(rate))
                self.held_back_rad[index] = offset - held
                offset = held
            mbs.SetObjectParameter(chain, "offset", offset)
            mbs.SetObjectParameter(chain, "velocityOffset", speed_offset)


class BogieStops:
    """Switches the bogie stops' connectors off while their angle is within ``margin_rad`` of the
    middle of the free range (their torque is exactly zero there) and on near and beyond the
    limits: the stops then cost no Python callbacks in the Jacobians of normal driving.

    Exact as long as a stop cannot cross the margin within one step (|w| h < margin: 13 rad/s
    at h = 2 ms for the default 1.5 deg); a stop found beyond its limit while it was off is
    counted in ``missed`` (and switched on).
    """

    def __init__(self, model: VehicleModel, margin_rad: float = math.radians(1.5)) -> None:
        self.stops = [k for tm in model.tracks.values() for k in tm.bogie_stops]
        self.limit = math.radians(model.params.suspension.bogie_stop_angle_deg)
        self.margin = margin_rad
        self.active = [True] * len(self.stops)
        self.missed = 0

    def update(self, mbs) -> None:
        for i, stop in enumerate(self.stops):
            angle = abs(float(mbs.GetObjectOutput(stop, OVT.Rotation)))
            want = angle > self.limit - self.margin
            if not self.active[i] and angle > self.limit:
                self.missed += 1
            if want != self.active[i]:
                mbs.SetObjectParameter(stop, "activeConnector", want)
                self.active[i] = want


def state_time(t_step_end_s: float, step_size_s: float) -> float:
    """Time of the state a pre-step function sees. [s]

    Exudyn calls the pre-step function with the END time of the step it is about to compute,
    while the system still holds the state at the step's start (checked in
    tests/unit/test_state_time.py); samples taken there belong to ``t - h``.
    """
    return t_step_end_s - step_size_s


def _stop_reason(mbs, sim: exu.SimulationSettings) -> str:
    """Why the solver stopped without an error of ours: a non-finite state or Newton failure."""
    try:
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        v = np.asarray(mbs.systemData.GetODE2Coordinates_t())
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return "non-finite state (NaN or inf in positions or velocities)"
    except Exception:
        pass
    return (f"Newton did not converge even at the minimum step size "
            f"({sim.timeIntegration.minimumStepSize:g} s)")


def build_model(params, terrain, drive: FilteredSpeeds, elements_per_track: int = 80, pose: Pose = Pose(),
                pretension_N: float | None = None, force_path: str = "compiled"):
    """New SystemContainer + MainSystem with the vehicle assembled and driven by ``drive``
    (``force_path``: see :class:`VehicleBuilder`)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    builder = VehicleBuilder(params, elements_per_track, pretension_N, force_path)
    model = builder.build(mbs, terrain, pose)
    mbs.Assemble()
    ChainReference(model, drive).apply(mbs, 0.0)
    return sc, mbs, model


class Runner:
    """Drives one assembled vehicle through Exudyn's implicit solver, in one go or in chunks.

    ``advance(t)`` integrates to time ``t`` [s] and can be called repeatedly with increasing
    times (the closed-loop stepping API does this once per control period); ``finish()``
    closes the solver and returns (channels, statistics, status, contact manager). Integrating
    in chunks gives the same steps as one solve to the final time (tested).

    ``checkpoint(channels, stats, t)`` is called about every ``checkpoint_every_s`` of wall time
    with the channels recorded so far, so that a run killed mid-way keeps its data up to the
    last checkpoint (see :meth:`Study.run`). ``horizon_s`` is the latest time ``advance`` will
    be asked for (it sets Exudyn's step bookkeeping; the step size stays ``settings.step_s``).
    ``start_s`` is the time of the system's initial state (later than 0 when it was restored
    from a settled state, see :mod:`bunker_exudyn.simulation.settling`). [s]
    """

    def __init__(self, mbs, model: VehicleModel, drive, settings: SolverSettings = SolverSettings(),
                 horizon_s: float = 1e6, progress: Callable[[float, float], None] | None = None,
                 record_element_fields: bool = True, max_wall_s: float | None = None,
                 checkpoint: Callable[[dict, RunStatistics, float], None] | None = None,
                 checkpoint_every_s: float = 30.0, start_s: float = 0.0, stop: StopRequest | None = None) -> None:
        self.mbs, self.model, self.settings = mbs, model, settings
        self.stop, self.stopped = stop, None  # a signal's stop request, and the reason it stopped the run
        self.progress, self.max_wall_s = progress, max_wall_s
        self.checkpoint, self.checkpoint_every_s = checkpoint, checkpoint_every_s
        self.manager = ContactManager(model)
        self.chain = ChainReference(model, drive)
        self.chain.apply(mbs, start_s)
        self.stops = BogieStops(model)
        # the energy books (compiled path: its kernels evaluate the belt's terms)
        compiled = model.compiled_forces is not None
        self.energy = EnergyAccount(model, mbs, self.stops) if compiled and settings.energy_account else None
        self.recorder = Recorder(model, drive, record_element_fields, energy=self.energy)
        self.stats = RunStatistics()
        self.failure: list[str] = []
        self._steps_done = 0
        self._solve_wall_s = 0.0  # wall time inside SolveSteps [s]
        self._t_wall0 = time.perf_counter()
        self._t_cpu0 = time.process_time()
        self._last_checkpoint = time.perf_counter()
        self.solver = exu.MainSolverImplicitSecondOrder()
        mbs.SetPreStepUserFunction(self._pre_step)
        self.sim = configure(settings, horizon_s, start_s)
        # samples on the grid of multiples of the record interval, also when starting later
        self._next_record = math.ceil(start_s / settings.record_interval_s - 1e-9) * settings.record_interval_s
        self.ok = True
        self._finished = False
        try:
            self.solver.InitializeSolver(mbs, self.sim)
        except Exception as exc:
            self._fail(exc)

    @property
    def time_s(self) -> float:
        """Current simulated time. [s]"""
        return float(self.mbs.systemData.GetTime())

    @property
    def running(self) -> bool:
        """True while no failure or stop request has stopped the run."""
        return self.ok and not self.failure and self.stopped is None

    def _fail(self, exc: Exception) -> None:
        # Exudyn raises on Newton failure after step reduction
        self.failure.append(f"solver error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
        self.ok = False

    def _pre_step(self, mbs_, t_step_end: float) -> bool:
        it = self.solver.it
        t = state_time(t_step_end, it.currentStepSize)
        stats = self.stats
        stats.step_log.append((t, time.perf_counter() - self._t_wall0, it.currentStepSize, it.newtonStepsCount,
                               it.newtonJacobiCount))
        if self.energy is not None:
            self.energy.end_of_step(t)
        if t >= self._next_record - 1e-9:
            self.recorder.sample(mbs_, t)
            self._next_record += self.settings.record_interval_s
            if self.progress is not None:
                self.progress(t, time.perf_counter() - self._t_wall0)
            now = time.perf_counter()
            if self.checkpoint is not None and now - self._last_checkpoint >= self.checkpoint_every_s:
                stats.wall_s = now - self._t_wall0
                self.checkpoint(self.recorder.arrays(), stats, t)
                self._last_checkpoint = time.perf_counter()
        if self.stop is not None and self.stop.reason is not None:
            self.stopped = self.stop.reason
            return False
        pos = mbs_.GetNodeOutput(self.model.chassis_node, OVT.Position)
        if not np.all(np.isfinite(pos)) or abs(pos[2]) > 100.0 or np.linalg.norm(pos[:2]) > 1e4:
            self.failure.append(f"chassis left the plausible range (position {np.round(pos, 3).tolist()})")
            return False
        if self.max_wall_s is not None and time.perf_counter() - self._t_wall0 > self.max_wall_s:
            self.failure.append(f"wall-time limit of {self.max_wall_s:.0f} s reached")
            return False
        try:
            self.manager.update(mbs_)
        except NonFiniteTerrain as exc:
            self.failure.append(str(exc))
            return False
        self.stops.update(mbs_)
        if self.energy is not None:
            self.energy.start_of_step()  # the contacts as the coming step sees them
        self.chain.apply(mbs_, t_step_end, it.currentStepSize)  # after the sample, which reads the torque of its own time
        return True

    def restart(self, keep_jacobian: bool = False) -> None:
        """Start a new solve from the current state, as a run restored from a settled state
        starts (:mod:`bunker_exudyn.simulation.settling`): the state becomes the initial state of a freshly
        initialised solver, so the generalized-alpha algorithmic accelerations and the step
        control begin from it as they do after a restore; the recorded channels and the
        statistics go on. ``keep_jacobian``: the new solve keeps its Jacobian across steps
        (plain modified Newton, for a vehicle nearly at rest) instead of one per step. A no-op
        once the run has failed."""
        if not self.running or self._finished:
            return
        mbs, initial = self.mbs, exu.ConfigurationType.Initial
        sd = mbs.systemData
        t = self.time_s
        sd.SetODE2Coordinates(sd.GetODE2Coordinates(), configuration=initial)
        sd.SetODE2Coordinates_t(sd.GetODE2Coordinates_t(), configuration=initial)
        sd.SetODE2Coordinates_tt(sd.GetODE2Coordinates_tt(), configuration=initial)
        sd.SetAECoordinates(sd.GetAECoordinates(), configuration=initial)
        sd.SetDataCoordinates(sd.GetDataCoordinates(), configuration=initial)
        horizon = float(self.sim.timeIntegration.endTime)
        try:
            self.solver.FinalizeSolver(mbs, self.sim)
            self.sim = configure(self.settings, horizon, t)
            if keep_jacobian:
                self.sim.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = False
                self.sim.timeIntegration.newton.useModifiedNewton = True
            self.chain.apply(mbs, t)
            self.solver.InitializeSolver(mbs, self.sim)
        except Exception as exc:
            self._fail(exc)

    def advance(self, end_s: float) -> bool:
        """Integrate to ``end_s`` [s]; False once the run has failed (see :meth:`finish`)."""
        if not self.running or self._finished:
            return False
        self.solver.it.endTime = end_s
        wall0 = time.perf_counter()
        try:
            self.ok = bool(self.solver.SolveSteps(self.mbs, self.sim))
        except Exception as exc:
            self._fail(exc)
        finally:
            # Exudyn's step index restarts at 1 in every SolveSteps call (Newton and Jacobian
            # counts are cumulative)
            self._steps_done += max(int(self.solver.it.currentStepIndex) - 1, 0)
            self._solve_wall_s += time.perf_counter() - wall0
        return self.running

    def snapshot(self, end_s: float | None = None):
        """(channels, statistics, status) so far, without closing the solver.

        status is ``"completed"`` when the run reached ``end_s`` (default: the last time asked
        of :meth:`advance`) without failure, else ``"diverged at t = ... s: reason"``.
        """
        end_s = float(self.solver.it.endTime) if end_s is None else end_s
        stats = self.stats
        stats.wall_s = time.perf_counter() - self._t_wall0
        stats.cpu_s = time.process_time() - self._t_cpu0
        stats.bogie_stop_misses = self.stops.missed
        timer = self.solver.timer
        stats.timer_s = {name: float(getattr(timer, attr)) for name, attr in (
            ("jacobian", "totalJacobian"), ("factorization", "factorization"), ("rhs", "ODE2RHS"),
            ("python_pre_step", "python"), ("total", "total"))}
        if stats.timer_s["total"] <= 0.0:
            # Exudyn times 'total' only inside SolveSystem; with SolveSteps it stays 0 while the
            # parts are filled (checked), so the total is the time spent in SolveSteps -- wall
            # time, like Exudyn's part timers (on shared cores they exceed the CPU time)
            stats.timer_s["total"] = self._solve_wall_s
        t_end = self.time_s
        stats.simulated_s = t_end
        try:
            stats.steps = self._steps_done
            stats.newton_iterations = int(self.solver.it.newtonStepsCount)
            stats.jacobians = int(self.solver.it.newtonJacobiCount)
        except Exception:
            pass
        recorder = self.recorder
        if self.running and t_end >= end_s - 1e-9:
            times = recorder.channels.get("time_s", [])
            if not times or t_end > times[-1] + 1e-12:
                if self.energy is not None:
                    self.energy.end_of_step(t_end)
                recorder.sample(self.mbs, t_end)
                # a later advance must not sample this instant again
                while self._next_record <= t_end + 1e-9:
                    self._next_record += self.settings.record_interval_s
            status = "completed"
        elif self.stopped is not None:
            status = f"{self.stopped} at t = {t_end:.4f} s"
        else:
            reason = self.failure[0] if self.failure else _stop_reason(self.mbs, self.sim)
            status = f"diverged at t = {t_end:.4f} s: {reason}"
        return recorder.arrays(), stats, status

    def finish(self, end_s: float | None = None):
        """Close the solver; return (channels, statistics, status, contact manager), see
        :meth:`snapshot`. On divergence every result up to that time is returned."""
        if not self._finished:
            self._finished = True
            try:
                self.solver.FinalizeSolver(self.mbs, self.sim)
            except Exception as exc:
                self._fail(exc)
        return (*self.snapshot(end_s), self.manager)


def run(sc, mbs, model: VehicleModel, drive: FilteredSpeeds, end_s: float, settings: SolverSettings = SolverSettings(),
        progress: Callable[[float, float], None] | None = None, record_element_fields: bool = True,
        max_wall_s: float | None = None,
        checkpoint: Callable[[dict, RunStatistics, float], None] | None = None,
        checkpoint_every_s: float = 30.0):
    """Integrate to ``end_s`` and return (channels, statistics, status, contact manager).

    See :class:`Runner` (this is one ``advance`` to ``end_s``); status is ``"completed"`` or
    ``"diverged at t = ... s: reason"``; on divergence every result up to that time is returned.
    """
    runner = Runner(mbs, model, drive, settings, end_s, progress, record_element_fields, max_wall_s, checkpoint,
                    checkpoint_every_s)
    runner.advance(end_s)
    return runner.finish(end_s)

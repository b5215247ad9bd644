"""Running a vehicle simulation: building the model, stepping the solver in chunks with the
drive's and the stops' per-step updates, divergence, checkpoints and signals (Exudyn adapter)."""
from __future__ import annotations

import math
import time
from typing import Callable

import exudyn as exu
import numpy as np

from bunker_exudyn.model.contact_manager import ContactManager, NonFiniteTerrain
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK, Pose, VehicleBuilder, VehicleModel
from bunker_exudyn.physics.motor import MotorEnvelope, anti_windup_offset
from bunker_exudyn.simulation.drive_filter import FilteredSpeeds
from bunker_exudyn.simulation.energy import EnergyAccount
from bunker_exudyn.simulation.newton import AndersonAcceleration
from bunker_exudyn.simulation.recorder import OVT, Recorder, RunStatistics
from bunker_exudyn.simulation.solver import SolverSettings, configure, state_time, stop_reason
from bunker_exudyn.simulation.stopping import StopRequest


class ChainReference:
    """The drive input as the chain connectors' offsets (docs/authors_model.md §3.5): rotor angle and speed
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


#: Spin speed of a wheel relative to its carrier over which its bearing drag rises to the full
#: torque (tanh): small against the wheels' spin while driving (10-25 rad/s at 0.86 m/s). [rad/s]
BEARING_DRAG_SPEED_RAD_PER_S = 0.5


def bearing_drag_torque(drag_N_m: float, speed_rad_per_s: float) -> float:
    """Drag torque of a wheel's bearings and seals at the relative spin speed: T0 tanh(w / w_e),
    the SKF seal moment (a constant torque against the spin), smoothed at standstill. Exudyn
    applies +T to the carrier and -T to the wheel. [N m]"""
    return drag_N_m * math.tanh(speed_rad_per_s / BEARING_DRAG_SPEED_RAD_PER_S)


class WheelBearings:
    """Sets the drag torque of every wheel bearing (``TrackModel.bearings``) from the wheel's
    spin at the start of each step, :func:`bearing_drag_torque`. Explicit in time: the torque
    changes with the spin by at most T0 / w_e (0.06 N m s/rad), against the wheels' inertia
    (1e-4 kg m^2 for a road wheel, whose spin follows the belt through friction)."""

    def __init__(self, model: VehicleModel) -> None:
        self.bearings = [entry for tm in model.tracks.values() for entry in tm.bearings.values()]

    def update(self, mbs) -> None:
        for connector, drag in self.bearings:
            speed = float(mbs.GetObjectOutput(connector, OVT.AngularVelocityLocal))
            mbs.SetObjectParameter(connector, "torque", bearing_drag_torque(drag, speed))


def build_model(params, terrain, drive: FilteredSpeeds, elements_per_track: int = DEFAULT_ELEMENTS_PER_TRACK,
                pose: Pose = Pose(),
                pretension_N: float | None = None, force_path: str = "compiled", soil_memory=None):
    """New SystemContainer + MainSystem with the vehicle assembled and driven by ``drive``
    (``force_path``: see :class:`VehicleBuilder`; ``soil_memory``: the ground's
    :class:`~bunker_exudyn.physics.soil_memory.SoilMemory` or None)."""
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    builder = VehicleBuilder(params, elements_per_track, pretension_N, force_path)
    model = builder.build(mbs, terrain, pose, soil_memory)
    mbs.Assemble()
    if model.compiled_forces is not None:  # the hysteretic belt starts relaxed in its built shape
        model.compiled_forces.bind(mbs)
        sd = mbs.systemData
        model.compiled_forces.update_hysteresis(sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t(), reset=True)
    ChainReference(model, drive).apply(mbs, 0.0)
    return container, mbs, model


class Runner:
    """Drives one assembled vehicle through Exudyn's implicit solver, in one go or in chunks.

    ``advance(t)`` integrates to time ``t`` [s] and can be called repeatedly with increasing
    times (the closed-loop stepping API does this once per control period); ``finish()``
    closes the solver and returns (channels, statistics, status, contact manager). Integrating
    in chunks gives the same steps as one solve to the final time (tested).

    ``checkpoint(channels, stats, t)`` is called about every ``checkpoint_every_s`` of wall time
    with the channels recorded so far, so that a run killed mid-way keeps its data up to the
    last checkpoint (see :meth:`~bunker_exudyn.simulation.study.Study.run`). ``horizon_s`` is the latest time ``advance`` will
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
        if stop is not None:
            stop.running = True  # from here a signal stops the solve at its next step
        self.progress, self.max_wall_s = progress, max_wall_s
        self.checkpoint, self.checkpoint_every_s = checkpoint, checkpoint_every_s
        self.manager = ContactManager(model)
        self.chain = ChainReference(model, drive)
        self.chain.apply(mbs, start_s)
        self.stops = BogieStops(model)
        self.bearings = WheelBearings(model)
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
        self.acceleration = None
        self._earlier_restarts = 0  # of the accelerations installed before the current one
        try:
            self.solver.InitializeSolver(mbs, self.sim)
            self._accelerate()
        except Exception as exc:
            self._fail(exc)

    def _accelerate(self) -> None:
        """Install the Anderson acceleration of the Newton iteration the settings ask for (a new
        one at every re-initialisation of the solver; the run's restart count goes on)."""
        if self.acceleration is not None:
            self._earlier_restarts += self.acceleration.restarts
            self.acceleration = None
        if self.settings.newton_acceleration_memory > 0:
            self.acceleration = AndersonAcceleration(self.solver, self.mbs, self.sim,
                                                     self.settings.newton_acceleration_memory)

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
        self.bearings.update(mbs_)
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
            self._accelerate()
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
        stats.shear_touchdowns, stats.shear_resets = self.manager.shear_touchdowns, self.manager.shear_resets
        stats.newton_acceleration_restarts = self._earlier_restarts + (
            0 if self.acceleration is None else self.acceleration.restarts)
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
            reason = self.failure[0] if self.failure else stop_reason(self.mbs, self.sim)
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


def run(container, mbs, model: VehicleModel, drive: FilteredSpeeds, end_s: float, settings: SolverSettings = SolverSettings(),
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

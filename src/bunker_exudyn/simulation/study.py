"""Manoeuvres (studies) of the toolkit: what drives the vehicle, for how long, on which terrain.

A :class:`Study` owns the parameter set, terrain, sprocket-speed input and solver settings and
returns a :class:`~bunker_exudyn.io.results.Result`. Every run starts with a settling phase
(zero input) of ``settle_s`` that is not part of the result: the input is shifted by
``settle_s`` and result time 0 is the end of settling.
"""
from __future__ import annotations

import hashlib
import re
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from bunker_exudyn.io.results import Result, provenance, source_sha256
from bunker_exudyn.jit import kernels_cached
from bunker_exudyn.model.contact_manager import node_planes
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK, Pose
from bunker_exudyn.params.soils import soil_value_fields
from bunker_exudyn.params.vehicle import VehicleParameters
from bunker_exudyn.physics.element_contact import terrain_soils
from bunker_exudyn.physics.soil_memory import MemorySettings, SoilMemory
from bunker_exudyn.schema import InputError, over_memory_budget
from bunker_exudyn.simulation.commands import CommandStep, DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.runner import Runner, build_model
from bunker_exudyn.simulation.settling import SettleCache, plan_settling
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.stopping import StopRequest

#: Settling time before the measured part of every run [s]: long enough for the drop of 0.5 mm
#: and the suspension sag to decay (measured: chassis height within 0.1 mm after 0.3 s).
DEFAULT_SETTLE_S = 0.5
#: Settling time on deformable soil [s]: the soil damping makes the sinking a creep with time
#: constant k_vt / k_tangent (about 0.23 s for the paper's sandy loam; measured sinking rate
#: 2-5 mm/s at 0.5 s), so about 4.5 time constants.
DEFAULT_SETTLE_DEFORMABLE_S = 1.0


def default_settle_s(terrain, pose: Pose = Pose()) -> float:
    """Settling time for a vehicle starting at ``pose`` on ``terrain``. [s]"""
    rigid = terrain.soil_at(pose.x_m, pose.y_m).is_rigid
    return DEFAULT_SETTLE_S if rigid else DEFAULT_SETTLE_DEFORMABLE_S


#: Longest simulated time of one run, settling included (the CLI's limit). [s]
MAX_RUN_S = 3600.0


class StudyError(InputError):
    """A study that cannot run (a value out of its range); the message is one line."""


@dataclass(frozen=True)
class Study:
    """One simulation: vehicle, terrain, input, duration and solver.

    Attributes
    ----------
    name : str
    params : VehicleParameters
    terrain : object
        Terrain (height, gradient, soil_at).
    inputs : SprocketSpeedProfile
        Sprocket speeds over result time (t = 0 is the end of settling). [rad/s]
    duration_s : float
        Simulated time after settling. [s]
    elements_per_track : int
    solver : SolverSettings
    settle_s : float
        Settling time before t = 0 with zero input. [s]
    pose : Pose
        Initial pose.
    description : str
    """

    name: str
    params: VehicleParameters
    terrain: object
    inputs: SprocketSpeedProfile
    duration_s: float
    elements_per_track: int = DEFAULT_ELEMENTS_PER_TRACK
    solver: SolverSettings = SolverSettings()
    settle_s: float = DEFAULT_SETTLE_S
    pose: Pose = Pose()
    pretension_N: float | None = None
    description: str = ""
    record_element_fields: bool = True
    soil_memory: MemorySettings = MemorySettings()

    def __post_init__(self) -> None:
        checks = (("duration_s", self.duration_s, 0.0, MAX_RUN_S, False), ("settle_s", self.settle_s, 0.0, 10.0, True),
                  ("elements_per_track", self.elements_per_track, 20, 1000, True))
        for name, value, lo, hi, closed in checks:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    (lo <= value if closed else lo < value) and value <= hi):
                raise StudyError(f"study {self.name!r}: {name} must be a number in {'[' if closed else '('}{lo:g}, "
                                 f"{hi:g}], got {value!r}")
        if not isinstance(self.elements_per_track, int):
            raise StudyError(f"study {self.name!r}: elements_per_track must be an integer, got {self.elements_per_track!r}")
        if self.settle_s + self.duration_s > MAX_RUN_S:
            raise StudyError(f"study {self.name!r}: settling ({self.settle_s:g} s) and duration ({self.duration_s:g} s) "
                             f"exceed the {MAX_RUN_S:g} s a run may last")
        ground_memory(self.terrain, self.pose, self.soil_memory, self.name, allocate=False)

    def shifted_inputs(self) -> SprocketSpeedProfile:
        """The input on solver time: zero during settling, then the study input."""
        if self.settle_s <= 0.0:
            return self.inputs
        t = np.concatenate([[0.0], self.inputs.time_s + self.settle_s])
        right = np.concatenate([[0.0], self.inputs.right_rad_per_s])
        left = np.concatenate([[0.0], self.inputs.left_rad_per_s])
        if self.inputs.time_s[0] <= 0.0 and (self.inputs.right_rad_per_s[0] or self.inputs.left_rad_per_s[0]):
            # the study input starts moving at t = 0: ramp it in over the last 10 ms of settling
            t[0] = 0.0
            t = np.insert(t, 1, max(self.settle_s - 0.01, 0.5 * self.settle_s))
            right, left = np.insert(right, 1, 0.0), np.insert(left, 1, 0.0)
        return SprocketSpeedProfile(t, right, left, self.inputs.source)

    def run(self, control: RunControl | None = None, customise: Callable | None = None, **control_fields) -> Result:
        """Build a fresh MainSystem, settle, run and return the result (never raises on divergence).

        ``control`` (:class:`RunControl`; its fields may also be given as keywords, which win)
        says how the run is watched and kept: progress, a wall-time limit, checkpoints, the
        settle cache and a stop request. It never changes what the run computes.
        ``customise(mbs, model)`` adds the caller's Exudyn items (:class:`VehicleSession`).
        The front doors run a study through
        :class:`~bunker_exudyn.simulation.stepping.Simulation`, whose :meth:`run` this is.
        """
        control = replace(control or RunControl(), **control_fields)
        drive = self.shifted_inputs().filtered(self.params.drive.speed_filter_cutoff_Hz)
        end_s = self.settle_s + self.duration_s
        session = VehicleSession(self, drive, horizon_s=end_s, control=control, customise=customise)
        # the recorded channels are the memory a long run grows by: refused now, not hours in
        samples = (end_s - session.plan.start_s) / self.solver.record_interval_s + 1.0
        fields_ = " with element fields" if self.record_element_fields else ""
        too_much = over_memory_budget(f"recording {self.duration_s:g} s{fields_} every "
                                      f"{self.solver.record_interval_s:g} s",
                                      samples * session.runner.recorder.bytes_per_sample())
        if too_much is not None:
            raise StudyError(f"{too_much}; or record less (a shorter run, a longer record interval, no element fields)")
        session.settle()
        session.runner.advance(end_s)
        channels, stats, status, _ = session.runner.finish(end_s)
        # a run that stopped early keeps its settling samples too (at negative time): nothing
        # it computed is lost
        return session.result(channels, stats, shift_status(status, self.settle_s), keep_settling=status != "completed")

    def result_attributes(self, model, stats, status: str, build_s: float, settled: str = "computed") -> dict:
        """Result attributes: setup, solver effort, provenance (``settled``: how the settled
        state was reached, see :meth:`run`)."""
        return {
            "study": self.name,
            "description": self.description,
            "status": status,
            "settled_state": settled,
            "wall_time_s": stats.wall_s,
            "cpu_time_s": stats.cpu_s,
            # wall [s], steps, Newton iterations and Jacobians at the end of settling
            "settling_effort": _effort_at(stats.step_log, self.settle_s, stats),
            "solver_time_split_s": stats.timer_s,  # Exudyn's wall-time split (jacobian, factorization, ...) [s]
            "build_time_s": build_s,
            "steps": stats.steps,
            "newton_iterations": stats.newton_iterations,
            "jacobian_evaluations": stats.jacobians,
            # steps in which a bogie stop switched off inside its free range was found beyond its
            # limit (its torque missed for one step; simulate.BogieStops); 0 in every run measured
            "bogie_stop_misses": stats.bogie_stop_misses,
            # belt points touching down / leaving the ground (their shear anchors set / cleared)
            # over the run, settling included; with GroundContact.shear_reset_height_m > 0 a lift
            # between road wheels keeps the anchor
            "shear_touchdowns": stats.shear_touchdowns,
            "shear_resets": stats.shear_resets,
            # Newton iterations whose Anderson history was dropped, the increment having grown
            # (docs/performance.md, the restart safeguard); 0 with the acceleration off
            "newton_acceleration_restarts": stats.newton_acceleration_restarts,
            "settle_s": self.settle_s,
            "duration_s": self.duration_s,
            "elements_per_track": self.elements_per_track,
            "model_profile": self.params.profile,  # bunker_exudyn.params.profiles
            "vehicle_parameters_file": self.params.source_file,
            "vehicle_parameters_sha256": self.params.sha256,
            "vehicle_parameter_overrides": self.params.overrides_json,
            "terrain": terrain_identity(self.terrain)[0],
            "soil": terrain_identity(self.terrain)[1],
            "soil_parameters": soil_parameters(self.terrain),
            "inputs_source": self.inputs.source,
            "inputs_sha256": hashlib.sha256(np.ascontiguousarray(np.stack(
                [self.inputs.time_s, self.inputs.right_rad_per_s, self.inputs.left_rad_per_s])).tobytes()).hexdigest(),
            "solver_settings": asdict(self.solver),
            "initial_pose": asdict(self.pose),
            "belt_pretension_N": model.tracks["left"].layout.pretension_N,
            "total_mass_kg": model.total_mass_kg,
            # per side, per element, per point (order of the point channels) [m^2]
            "contact_point_area_m2": {side: [[pt.area_m2 for pt in pts] for pts in tm.contact_points]
                                      for side, tm in model.tracks.items()},
            "soil_memory": memory_description(model.soil_memory, self.soil_memory),
            # a terrain from a DEM (params.dem): the CRS and origin of the world frame
            **({"terrain_georeference": asdict(self.terrain.georeference)}
               if getattr(self.terrain, "georeference", None) is not None else {}),
            **provenance(),
        }


@dataclass(frozen=True)
class RunControl:
    """How a run is watched and kept, never what it computes (one declaration for every front
    door: :meth:`Study.run`, the stepping API, sweeps, reports, the CLI).

    Attributes
    ----------
    progress : callable, optional
        ``progress(t, wall)``: simulated time from the end of settling [s] and wall time [s];
        a ``phase(line, activity)`` attribute (``cli.common.ProgressPrinter``) is told the phases.
    max_wall_s : float, optional
        Stop (diverged) after this much wall time. [s]
    checkpoint_path : str or Path, optional
        Where the result so far (settling samples included, status ``running: checkpoint at
        t = ... s``) is written atomically about every ``checkpoint_every_s`` of wall time [s],
        so a run that is killed leaves a readable file with its data up to the last checkpoint;
        the caller writes the final result over it.
    settle_cache : SettleCache, optional
        The settled state is restored from it when it holds this study's
        (:func:`~bunker_exudyn.simulation.settling.settle_key`), and kept in it otherwise; the
        result's ``settled_state`` attribute says which.
    stop : StopRequest, optional
        (:func:`~bunker_exudyn.simulation.stopping.stop_on_signals`): a signal stops the run at
        its next step with everything so far (status ``interrupted at t = ...`` or
        ``terminated at t = ...``).
    """

    progress: Callable[[float, float], None] | None = None
    max_wall_s: float | None = None
    checkpoint_path: str | Path | None = None
    checkpoint_every_s: float = 30.0
    settle_cache: SettleCache | None = None
    stop: StopRequest | None = None


class VehicleSession:
    """One vehicle simulation of a study: the model built, settled (or its settled state
    restored) and advanced by a :class:`~bunker_exudyn.simulation.runner.Runner`; the one
    orchestration :meth:`Study.run` and the stepping API's
    :class:`~bunker_exudyn.simulation.stepping.Simulation` share.

    ``drive`` is what turns the sprockets (a filtered input profile, or a live reference the
    controller sets); ``horizon_s`` the solver time the run may reach [s]; ``control`` how it
    is watched and kept (:class:`RunControl`). ``customise(mbs, model)`` adds the caller's
    Exudyn items before the solver starts (the system is assembled again; such a system settles
    itself, without the cache).
    """

    def __init__(self, study: "Study", drive, horizon_s: float = 1e6, control: RunControl = RunControl(),
                 customise: Callable | None = None) -> None:
        self.study = study
        progress, settle_cache = control.progress, control.settle_cache
        # a progress that takes phases (cli.common.ProgressPrinter) is told them: (line, activity)
        phase = getattr(progress, "phase", None) or (lambda line, activity: None)
        first = kernels_cached() is False
        phase(f"building the vehicle: {study.elements_per_track} belt elements per track"
              + ("; a first run of this version of the toolkit compiles its kernels (about a minute)" if first else ""),
              "building the vehicle" + (" and compiling the kernels" if first else ""))
        t0 = time.perf_counter()
        memory = ground_memory(study.terrain, study.pose, study.soil_memory, study.name, study.settle_s)
        self.container, self.mbs, self.model = build_model(study.params, study.terrain, drive, study.elements_per_track,
                                                           study.pose, study.pretension_N, study.solver.force_path,
                                                           memory)
        if customise is not None:
            customise(self.mbs, self.model)
            self.mbs.Assemble()
            settle_cache = None
        self.build_s = time.perf_counter() - t0
        self.plan = plan_settling(study, self.mbs, self.model, settle_cache, source_sha256())
        restored = self.plan.description.startswith("restored")
        phase(f"built in {self.build_s:.1f} s; " + ("settled state restored" if restored
                                                     else f"settling {study.settle_s:g} s"),
              "starting the run" if restored else "settling" + (" (its first steps compile the solver's kernels)"
                                                                   if first else ""))
        self._checkpoint_path = control.checkpoint_path
        self._checkpoint_failure: list[str] = []

        def shifted_progress(t: float, wall: float) -> None:
            if progress is not None:
                progress(t - study.settle_s, wall)

        self.runner = Runner(self.mbs, self.model, drive, study.solver, horizon_s, shifted_progress,
                             study.record_element_fields, control.max_wall_s,
                             self._write_checkpoint if control.checkpoint_path is not None else None,
                             control.checkpoint_every_s, start_s=self.plan.start_s, stop=control.stop)

    def settle(self) -> bool:
        """Settle up to the capture time (or go on from a restored state), as every run does:
        it stops there, kept or not, and continues from there as a restored run does (a new
        solve from that state), so a restored run takes the same steps as one that settled.
        False once the run has failed."""
        return self.plan.run(self.runner, self.mbs, self.model)

    def _write_checkpoint(self, channels: dict, stats, t: float) -> None:
        if self._checkpoint_failure:  # one failed write (warned) stops the checkpoints, never the run
            return
        settle_s = self.study.settle_s
        partial = drop_settling(channels, settle_s, keep_settling=True)
        status = f"running: checkpoint at t = {t - settle_s:.4f} s"
        failure = Result(partial, self.study.result_attributes(self.model, stats, status, self.build_s,
                                                               self.plan.description)).checkpoint(self._checkpoint_path)
        if failure is not None:
            self._checkpoint_failure.append(failure)

    def result(self, channels: dict, stats, status: str, keep_settling: bool, study: "Study | None" = None,
               extra: Callable[[dict], dict] | None = None) -> Result:
        """The result of the recorded ``channels`` (time 0 = the end of settling; the settling
        samples kept at negative time if ``keep_settling``), the channels ``extra(channels)``
        adds and the ground's maps, with ``status`` and the attributes of ``study`` (default the
        session's)."""
        settle_s = self.study.settle_s
        channels = drop_settling(channels, settle_s, keep_settling=keep_settling)
        if extra is not None:
            channels.update(extra(channels))
        channels.update(terrain_maps(self.model, settle_s))
        return Result(channels, (study or self.study).result_attributes(self.model, stats, status, self.build_s,
                                                                        self.plan.description))


def ground_remembers(terrain, settings: MemorySettings) -> bool:
    """True if a run on ``terrain`` with ``settings`` keeps the ground's memory (a soil of the
    terrain has unloading parameters and the memory is on)."""
    return settings.enabled and any(soil.has_memory for soil in terrain_soils(terrain))


def ground_memory(terrain, pose: Pose, settings: MemorySettings, study: str, settle_s: float = 0.0,
                  allocate: bool = True) -> SoilMemory | None:
    """The ground's memory for a run on ``terrain`` from ``pose`` (:mod:`bunker_exudyn.physics.soil_memory`):
    None if no soil of the terrain has unloading parameters (the elastic law) or ``settings``
    turn it off; else a square grid centred on the start, virgin or continuing the ``terrain/*``
    maps of ``settings.initial_state`` (on whose nodes it then lies), with the snapshot times of
    ``settings`` (result time, ``settle_s`` after the solver's start [s]). StudyError (one line)
    for a grid over the memory budget or a state file that does not fit; ``allocate=False``
    makes these checks only (a Study does so when it is made, so that a run never fails on them)."""
    if not ground_remembers(terrain, settings):
        return None
    cell, state, lattice = settings.cell_m, None, None
    if settings.initial_state is not None:
        state = read_terrain_state(settings.initial_state, terrain)
        cell, lattice = state["cell_m"], (state["x_m"][0], state["y_m"][0])
    x0, y0, n = SoilMemory.square(pose.x_m, pose.y_m, settings.extent_m, cell, lattice)
    too_much = over_memory_budget(f"study {study!r}: the soil memory ({settings.extent_m:g} m square, nodes every "
                                  f"{cell:g} m)", SoilMemory.bytes_for(n * n))
    if too_much is not None:
        raise StudyError(f"{too_much}; or a coarser or smaller memory grid")
    try:
        if not allocate:
            if state is not None:
                SoilMemory.placed_maps(state["channels"], x0, y0, cell, n, n, settings.initial_state)
            return None
        memory = SoilMemory.blank(x0, y0, cell, n, n, settings.pass_gap_s)
        if state is not None:
            memory.load_maps(state["channels"], settings.initial_state)
    except ValueError as exc:  # maps that do not fit this run's grid
        raise StudyError(str(exc)) from None
    memory.snapshot_due_s = sorted(settle_s + t for t in settings.snapshot_times_s)
    return memory


def soil_parameters(terrain) -> dict[str, dict[str, float]]:
    """The numbers of the terrain's soils by name (a ``--set soil.<field>=...`` included), the
    result attribute ``soil_parameters``. [units in the field names]"""
    return {soil.name: {name: getattr(soil, name) for name in soil_value_fields()} for soil in terrain_soils(terrain)}


def terrain_identity(terrain) -> tuple[str, str]:
    """(terrain name, soil name) as a result's attributes ``terrain`` and ``soil`` state them."""
    return (getattr(terrain, "name", type(terrain).__name__),
            getattr(getattr(terrain, "soil", None), "name", "various"))


def read_terrain_state(path: str, terrain=None) -> dict:
    """The ``terrain/*`` maps of a result file (:func:`terrain_maps`) with their node spacing;
    StudyError (one line, naming the file) if it is no result, holds no terrain maps, or (with
    ``terrain``) was run on another terrain or soil."""
    try:
        result = Result.from_hdf5(path)
    except (OSError, ValueError) as exc:
        raise StudyError(f"terrain state {path}: cannot read it as a result ({exc})") from None
    names = ("terrain/x_m", "terrain/y_m", "terrain/max_soil_sinkage_m")
    if not all(name in result.channels for name in names) or result.first_invalid_channel() is not None:
        raise StudyError(f"terrain state {path}: holds no terrain maps (terrain/x_m, terrain/y_m, "
                         f"terrain/max_soil_sinkage_m of numbers; written by a run on a soil with memory)")
    if terrain is not None and terrain_identity(terrain) != (result.attributes.get("terrain"),
                                                             result.attributes.get("soil")):
        raise StudyError(f"terrain state {path}: its terrain is {result.attributes.get('terrain')!r} on soil "
                         f"{result.attributes.get('soil')!r}, this run's {terrain_identity(terrain)[0]!r} on soil "
                         f"{terrain_identity(terrain)[1]!r}")
    x, y = (np.asarray(result.channels[n], dtype=float) for n in names[:2])
    if x.ndim != 1 or y.ndim != 1 or x.size < 2 or y.size < 2:
        raise StudyError(f"terrain state {path}: terrain/x_m and terrain/y_m must be 1-D with 2 or more nodes")
    steps = np.concatenate([np.diff(x), np.diff(y)])
    if not (np.all(np.isfinite(steps)) and steps[0] > 0.0 and np.allclose(steps, steps[0], rtol=1e-6)):
        raise StudyError(f"terrain state {path}: terrain/x_m and terrain/y_m must be evenly spaced increasing "
                         f"node positions [m]")
    return {"channels": result.channels, "x_m": x, "y_m": y, "cell_m": float(np.round(steps.mean(), 12))}


def terrain_maps(model, settle_s: float = 0.0) -> dict[str, np.ndarray]:
    """The ground's memory at the end of a run, and at its snapshot times, as result channels
    (none without memory; ``settle_s``: the solver time of result time 0). [s]"""
    memory = model.soil_memory
    if memory is None:
        return {}
    return {**memory.maps(model.terrain_tables.surface, model.terrain_tables.soils, node_planes(model)),
            **memory.snapshot_channels(settle_s)}


def memory_description(memory: SoilMemory | None, settings: MemorySettings) -> dict:
    """The result attribute ``soil_memory``: what the ground remembered, on which grid."""
    if memory is None:
        return {"active": False, "reason": "turned off" if not settings.enabled else
                "no soil of the terrain has unloading parameters (elastic law)"}
    return {"active": True, "cell_m": memory.cell_m, "x0_m": memory.x0_m, "y0_m": memory.y0_m,
            "nodes": list(memory.shape), "pass_gap_s": memory.pass_gap_s,
            "initial_state": settings.initial_state,
            "points_outside_grid": memory.outside_points}


def _effort_at(step_log: list, t_s: float, stats) -> list:
    """[wall s, steps, Newton iterations, Jacobians] when the solver passed ``t_s`` (step log).

    The log has a row per step attempt (a step whose Newton failed is retried from the same
    start time), so the steps done before ``t_s`` are the distinct start times before it.
    """
    starts: set[float] = set()
    for row in step_log:
        if row[0] >= t_s - 1e-9:
            return [float(row[1]), len(starts), int(row[3]), int(row[4])]
        starts.add(row[0])
    return [stats.wall_s, stats.steps, stats.newton_iterations, stats.jacobians]


def shift_status(status: str, settle_s: float) -> str:
    """Express a 'diverged / interrupted / terminated at t = X s' status in result time
    (X - settle_s)."""
    match = re.match(r"^(diverged|interrupted|terminated) at t = ([-+0-9.eE]+) s(.*)$", status, re.S)
    if match is None:
        return status
    word, t_text, rest = match.groups()
    return f"{word} at t = {float(t_text) - settle_s:.4f} s{rest}"


def drop_settling(channels: dict[str, np.ndarray], settle_s: float, keep_settling: bool = False
                   ) -> dict[str, np.ndarray]:
    """Shift result time so that 0 is the end of settling; drop the settling samples unless asked."""
    t = channels.get("time_s")
    if t is None or len(t) == 0:
        return channels
    keep = np.ones_like(t, dtype=bool) if keep_settling else t >= settle_s - 1e-9
    out = {k: v[keep] for k, v in channels.items()}
    out["time_s"] = out["time_s"] - settle_s
    return out


# ------------------------------------------------------------------------------------------
# built-in manoeuvres
# ------------------------------------------------------------------------------------------
def constant_speed_profile(right_rad_per_s: float, left_rad_per_s: float, start_s: float, end_s: float,
                           source: str) -> SprocketSpeedProfile:
    """Zero until ``start_s``, then a step (over 10 ms) to constant sprocket speeds."""
    if start_s <= 0.0:  # moving from t = 0 (the settling phase ramps the input in)
        t = np.array([0.0, max(end_s, 0.01)])
        return SprocketSpeedProfile(t, np.full(2, right_rad_per_s), np.full(2, left_rad_per_s), source)
    t = np.array([0.0, start_s, start_s + 0.01, max(end_s, start_s + 0.02)])
    return SprocketSpeedProfile(t, np.array([0.0, 0.0, right_rad_per_s, right_rad_per_s]),
                                np.array([0.0, 0.0, left_rad_per_s, left_rad_per_s]), source)


def rest_inputs(duration_s: float) -> SprocketSpeedProfile:
    return constant_speed_profile(0.0, 0.0, 0.0, duration_s, "rest: zero sprocket speed")


def straight_inputs(speed_rad_per_s: float, duration_s: float, start_s: float = 0.0) -> SprocketSpeedProfile:
    return constant_speed_profile(speed_rad_per_s, speed_rad_per_s, start_s, duration_s,
                                  f"straight: both sprockets at {speed_rad_per_s:g} rad/s from t = {start_s:g} s")


def step_steer_inputs(v_m_per_s: float, omega_rad_per_s: float, duration_s: float, start_s: float = 1.0,
                      controller=DEFAULT_CONTROLLER_MAP) -> SprocketSpeedProfile:
    """Commanded V and omega steps at ``start_s``, mapped like the robot's controller does."""
    prof = SprocketSpeedProfile.commanded([CommandStep(t_s=start_s, v_m_per_s=v_m_per_s, omega_rad_per_s=omega_rad_per_s)],
                                          controller=controller, dt_s=0.01, end_s=duration_s)
    return replace(prof, source=f"step-steer command V = {v_m_per_s:g} m/s, omega = {omega_rad_per_s:g} rad/s "
                                f"at t = {start_s:g} s (controller map r = {controller.rolling_radius_m:.5f} m, "
                                f"B = {controller.track_width_m:.4f} m)")

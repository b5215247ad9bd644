"""What a user chooses for one run, declared once: the run options with their ranges and units.

:class:`RunOptions` is the scenario as the user states it (vehicle file and overrides, terrain,
start pose, manoeuvre settings, solver step, settling); an experiment
(:mod:`bunker_exudyn.simulation.experiments`, ``studies.registry.make_study`` by name) turns it into
a :class:`~bunker_exudyn.simulation.study.Study`.
The command line, the sweep specification and the stepping API all build a ``RunOptions``:
:data:`RUN_OPTION_FIELDS` is the one table of ranges that ``bunker-exudyn run`` parses with and a
sweep's ``[base]``/``[[vary]]`` options are checked against. ``None`` means "the study's own
default" everywhere.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

from bunker_exudyn.io.recorded_inputs import MAX_ABS_SPROCKET_SPEED_RAD_PER_S
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK, Pose
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, MODEL_PROFILES, load_profile
from bunker_exudyn.physics.soil_memory import MemorySettings
from bunker_exudyn.schema import Range, checked_number
from bunker_exudyn.simulation.commands import MAX_ABS_OMEGA_RAD_PER_S, MAX_ABS_V_M_PER_S
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.solver import SOLVER_RANGES, SolverSettings
from bunker_exudyn.simulation.study import (
    MAX_RUN_S, Study, StudyError, default_settle_s)


@dataclass(frozen=True)
class OptionField:
    """One run option: its kind and allowed range (a :class:`~bunker_exudyn.schema.Range`, unit
    included). ``kind`` is ``float``, ``int``, ``path`` (a file), ``terrain`` (a built-in name
    or a file) or ``choice`` (one of ``choices``). ``help`` is the command line's help text
    (``{range}`` stands for the range), ``metavar`` its value's name there and ``flag`` its flag
    where that is not ``--`` and the name with dashes; ``solver`` names the
    :class:`~bunker_exudyn.simulation.solver.SolverSettings` field the option sets."""

    kind: str
    allowed: Range = Range()
    choices: tuple[str, ...] = ()
    help: str = ""
    metavar: str | None = None
    solver: str | None = None
    flag: str | None = None

    def check(self, value: Any) -> Any:
        """``value`` as the option's type; ValueError (one line) if it is outside the range."""
        if self.kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                shown = value if isinstance(value, str) and len(value) <= 40 else type(value).__name__
                raise ValueError(f"must be one of {', '.join(self.choices)} (got {shown!r})")
            return value
        if self.kind in ("path", "terrain"):
            if isinstance(value, os.PathLike):
                value = os.fspath(value)
            if not isinstance(value, str) or not value.strip() or "\0" in value:
                raise ValueError(f"must be a non-empty string (got {value!r})")
            return value
        return checked_number(value, self.allowed, integer=self.kind == "int")

    def help_text(self) -> str:
        """The help text with the range in place of ``{range}`` (a number's range is appended
        where the text does not place it)."""
        if "{range}" in self.help or self.kind not in ("float", "int"):
            return self.help.replace("{range}", self.allowed.text())
        return f"{self.help}; allowed {self.allowed.text()}"


def option(kind: str, allowed: Range = Range(), default: Any = None, **declaration: Any):
    """A :class:`RunOptions` field declared as a run option (:class:`OptionField`; ``default``
    None keeps the study's own)."""
    return dataclasses.field(default=default, metadata={"option": OptionField(kind, allowed, **declaration)})


_SOLVER = SolverSettings()
_MEMORY = MemorySettings()


#: The range of a snapshot time of the ground's maps (result time). [s]
SNAPSHOT_TIME = Range(0.0, MAX_RUN_S, unit="s")


@dataclass(frozen=True)
class RunOptions:
    """The user's choices for one run; ``None`` keeps the study's default.

    Attributes
    ----------
    params : str or None
        Vehicle parameter TOML (default: the built-in BUNKER PRO).
    profile : str
        Model profile (:data:`~bunker_exudyn.params.profiles.MODEL_PROFILES`): ``authors`` (the
        paper's model, the default) or ``physical`` (docs/modelling.md), applied to the vehicle
        parameters before the overrides.
    overrides : tuple of str
        ``PATH=VALUE`` parameter overrides, as ``--set``: a vehicle parameter path, or
        ``soil.<field>`` for the terrain's soil (every soil of a gridded terrain).
    terrain : str or None
        Built-in terrain or soil name, or a TOML path (default: the study's, else linoleum).
    inputs : str or None
        Recorded sprocket speeds (.mat or .csv); wins over the study's own command.
    duration_s : float or None
        Simulated time after settling (``--duration``). [s]
    elements : int
        Belt elements per track. [-]
    settle_s, step_s : float or None
        Settling time and solver step. [s]
    newton_tolerance : float or None
        Newton relative tolerance (default 1e-4; 1e-6 for drive torque and power that do not
        depend on the step, docs/energy.md). [-]
    newton_acceleration : int or None
        Anderson acceleration of the Newton iteration over this many increments (default 0:
        off; 3 takes 11-16 % less CPU for the same answers, docs/performance.md). [-]
    sprocket_speed_rad_per_s : float or None
        ``straight``: both sprockets (default 10). [rad/s]
    v_m_per_s, omega_rad_per_s : float or None
        ``step-steer``/``pivot-turn`` command (defaults 0.5 or 0 m/s, 1 rad/s). [m/s], [rad/s]
    x_m, y_m, yaw_deg : float or None
        Start pose in the world (default the origin, or the paper's for fig*). [m], [m], [deg]
    lead_in_s : float or None
        fig*: standstill before the first command (default the paper's). [s]
    duration_scale : float or None
        fig*: multiple of the paper's duration (the report's quick suite uses less than 1). [-]
    soil_memory : bool
        False: every soil elastic, even one with unloading parameters.
    terrain_state : str or None
        A result file of an earlier run on the same terrain: the ground starts with its ruts.
    memory_cell_m, memory_extent_m, pass_gap_s : float or None
        The soil memory's node spacing and square side [m], and the time without load that
        separates two passes [s] (defaults of :class:`~bunker_exudyn.physics.soil_memory.MemorySettings`).
    terrain_snapshots_s : tuple of float
        Result times at which the ground's maps are kept too, each in [0, MAX_RUN_S]. [s]
    """

    # every field declared with option() is a run option: its range and help text are here once,
    # and the command line (cli.common.add_run_options), sweeps and the Python keywords read them
    params: str | None = option("path", help="vehicle parameter TOML (default: built-in)")
    profile: str = option("choice", choices=MODEL_PROFILES, default=DEFAULT_PROFILE, help=(
        f"model profile, one of {', '.join(MODEL_PROFILES)} (default {DEFAULT_PROFILE}: the paper's model; physical: "
        f"hysteretic rubber belt, cylinder wheel contact on the continuous belt, pitch-line drive, bearing drag; "
        f"--elements 114 or more for turning to 1 %: docs/modelling.md); --set applies on top of it"))
    overrides: tuple[str, ...] = ()
    terrain: str | None = option("terrain", help="terrain or soil: a built-in name (data/terrains, data/soils) or a "
                                                 "path to a terrain or soil TOML")
    inputs: str | None = option("path", help="recorded sprocket speeds (.mat with t/speed0/speed1, or .csv)")
    duration_s: float | None = option("float", Range(0.0, MAX_RUN_S, lo_open=True, unit="s"), flag="--duration",
                                      help="simulated time after settling [s]")
    elements: int = option("int", Range(20, 1000), default=DEFAULT_ELEMENTS_PER_TRACK,
                           help=f"belt elements per track, {{range}} (default {DEFAULT_ELEMENTS_PER_TRACK})")
    settle_s: float | None = option("float", Range(0.0, 10.0, unit="s"), help="settling time [s]")
    step_s: float | None = option("float", SOLVER_RANGES["step_s"], solver="step_s",
                                  help=f"solver time step {{range}} (default {_SOLVER.step_s:g} s)")
    newton_tolerance: float | None = option(
        "float", SOLVER_RANGES["newton_relative_tolerance"], solver="newton_relative_tolerance",
        help=f"Newton relative tolerance {{range}} (default {_SOLVER.newton_relative_tolerance:g}; 1e-6 makes the "
             f"drive torque and power independent of the step to 1.5 %, at 40-75 % more CPU: docs/energy.md)")
    newton_acceleration: int | None = option(
        "int", SOLVER_RANGES["newton_acceleration_memory"], solver="newton_acceleration_memory", metavar="M",
        help="Anderson acceleration of the Newton iteration over the last M increments, {range} (default 0: off; "
             "3 takes 11-16 % less CPU for the same answers: docs/performance.md)")
    record_interval_s: float | None = option("float", SOLVER_RANGES["record_interval_s"], solver="record_interval_s",
                                             help=f"interval of the recorded samples {{range}} (default "
                                                  f"{_SOLVER.record_interval_s:g} s)")
    sprocket_speed_rad_per_s: float | None = option(
        "float", Range(-MAX_ABS_SPROCKET_SPEED_RAD_PER_S, MAX_ABS_SPROCKET_SPEED_RAD_PER_S, unit="rad/s"),
        help=f"straight: both sprockets [rad/s] (default 10; |W| <= {MAX_ABS_SPROCKET_SPEED_RAD_PER_S:g})")
    v_m_per_s: float | None = option(
        "float", Range(-MAX_ABS_V_M_PER_S, MAX_ABS_V_M_PER_S, unit="m/s"),
        help=f"step-steer, pivot-turn: commanded forward speed [m/s] (defaults 0.5, 0; |V| <= {MAX_ABS_V_M_PER_S:g})")
    omega_rad_per_s: float | None = option(
        "float", Range(-MAX_ABS_OMEGA_RAD_PER_S, MAX_ABS_OMEGA_RAD_PER_S, unit="rad/s"),
        help=f"step-steer, pivot-turn: commanded yaw rate [rad/s] (default 1; |W| <= {MAX_ABS_OMEGA_RAD_PER_S:g})")
    x_m: float | None = option("float", Range(-1e4, 1e4, unit="m"),
                               help="initial world x of the vehicle [m] (default 0; fig*: the paper's)")
    y_m: float | None = option("float", Range(-1e4, 1e4, unit="m"),
                               help="initial world y of the vehicle [m] (default 0; fig*: the paper's)")
    yaw_deg: float | None = option("float", Range(-360.0, 360.0, unit="deg"),
                                   help="initial heading [deg] (default 0; fig*: the paper's)")
    lead_in_s: float | None = option("float", Range(0.0, MAX_RUN_S, unit="s"),
                                     help="fig*: standstill before the first command [s] (default: the paper's, 3-4.6 s)")
    duration_scale: float | None = option("float", Range(0.0, 10.0, lo_open=True),
                                          help="fig*: factor on the study's duration after its first command "
                                               "(default 1 = the paper's)")
    soil_memory: bool = True
    terrain_state: str | None = option("path", metavar="RESULT.h5",
                                       help="soil with memory: start on the ruts a run left (its result file)")
    memory_cell_m: float | None = option("float", Range(0.002, 0.5, unit="m"),
                                         help=f"soil with memory: node spacing of its grid [m] (default {_MEMORY.cell_m:g})")
    memory_extent_m: float | None = option(
        "float", Range(0.5, 2000.0, unit="m"),
        help=f"soil with memory: side of its square grid around the start [m] (default {_MEMORY.extent_m:g})")
    pass_gap_s: float | None = option(
        "float", Range(0.0, 3600.0, unit="s"),
        help=f"soil with memory: time without load that starts a new pass over a node [s] (default {_MEMORY.pass_gap_s:g})")
    terrain_snapshots_s: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for name, spec in RUN_OPTION_FIELDS.items():
            value = getattr(self, name)
            if value is None:
                continue
            try:
                object.__setattr__(self, name, spec.check(value))
            except ValueError as exc:
                raise StudyError(f"run option {name}: {exc}") from None
        object.__setattr__(self, "overrides", tuple(self.overrides or ()))
        times = []
        for value in self.terrain_snapshots_s or ():
            try:
                times.append(checked_number(value, SNAPSHOT_TIME))
            except ValueError as exc:
                raise StudyError(f"run option terrain_snapshots_s: {exc}") from None
        object.__setattr__(self, "terrain_snapshots_s", tuple(times))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> "RunOptions":
        """The options among ``values`` (other keys are ignored; ``set`` is read as ``overrides``)."""
        names = {f.name for f in dataclasses.fields(cls)}
        chosen = {k: v for k, v in values.items() if k in names and v is not None}
        if values.get("set"):
            chosen["overrides"] = tuple(values["set"])
        return cls(**chosen)

    def parameters(self, default_terrain: str | None = None) -> ParameterSet:
        """The vehicle and the terrain of the run: the vehicle file (or the built-in set) with the
        profile, on ``terrain`` (else ``default_terrain``, else the indoor floor), with the
        overrides applied (``soil.<field>`` ones to every soil of the terrain, the others to the
        vehicle; ``path[i]`` one component of a list parameter): :meth:`ParameterSet.load
        <bunker_exudyn.params.parameter_set.ParameterSet.load>`."""
        return ParameterSet.load(self.params, self.profile, self.terrain or default_terrain, self.overrides)

    def solver(self, profile: str | None = None) -> SolverSettings:
        """Solver settings: the defaults, with the profile's (``[solver]`` of its file; ``profile``,
        else the options' own) and the options that name a solver field (``step_s``,
        ``newton_tolerance``, ...) where given."""
        given = {spec.solver: getattr(self, name) for name, spec in RUN_OPTION_FIELDS.items() if spec.solver}
        return SolverSettings(**{**load_profile(profile or self.profile).solver,
                                 **{k: v for k, v in given.items() if v is not None}})

    def memory(self) -> MemorySettings:
        """How the run keeps the ground's memory: the defaults with the given options."""
        given = {"cell_m": self.memory_cell_m, "extent_m": self.memory_extent_m, "pass_gap_s": self.pass_gap_s}
        return MemorySettings(enabled=bool(self.soil_memory), initial_state=self.terrain_state,
                              snapshot_times_s=self.terrain_snapshots_s,
                              **{k: v for k, v in given.items() if v is not None})

    def pose(self, default: Pose = Pose()) -> Pose:
        """Start pose: ``default`` with the given x, y [m] and yaw [deg] in its place."""
        return Pose(x_m=default.x_m if self.x_m is None else self.x_m,
                    y_m=default.y_m if self.y_m is None else self.y_m,
                    yaw_rad=default.yaw_rad if self.yaw_deg is None else math.radians(self.yaw_deg))


#: The run options by field name of :class:`RunOptions`, each declared once there (``option``):
#: ``bunker-exudyn run`` parses with them, a sweep's ``[base]``/``[[vary]]`` options are checked
#: against them. The limits: a run lasts at most MAX_RUN_S; N >= 20 elements close the belt around
#: the wheels; the command limits are those of the recorded-input reader.
RUN_OPTION_FIELDS: Mapping[str, OptionField] = {
    f.name: f.metadata["option"] for f in dataclasses.fields(RunOptions) if "option" in f.metadata}


def study_from_options(name: str, options: RunOptions, inputs: SprocketSpeedProfile, duration_s: float,
                       description: str, terrain: str | None = None, pose: Pose | None = None,
                       parameters: ParameterSet | None = None) -> Study:
    """A Study of ``inputs`` [rad/s] for ``duration_s`` [s] with the pose, soil memory, vehicle,
    terrain, solver and settling of ``options``; ``terrain`` and ``pose`` are the study's own
    defaults. ``parameters`` (a :class:`~bunker_exudyn.params.parameter_set.ParameterSet`)
    replaces the options' vehicle and terrain (its own overrides already applied). The solver
    takes the ``[solver]`` settings of the vehicle's model profile."""
    pose = options.pose() if pose is None else pose
    memory = options.memory()
    parameters = options.parameters(terrain) if parameters is None else parameters
    solver = options.solver(parameters.vehicle.profile)
    settle = default_settle_s(parameters.terrain, pose) if options.settle_s is None else options.settle_s
    return Study(name=name, params=parameters.vehicle, terrain=parameters.terrain, inputs=inputs,
                 duration_s=float(duration_s), elements_per_track=options.elements, solver=solver, settle_s=settle,
                 pose=pose, description=description, soil_memory=memory)

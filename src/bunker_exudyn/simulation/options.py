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
from bunker_exudyn.params.parameter_set import DEFAULT_TERRAIN, ParameterSet, split_values, vehicle_with_values
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, MODEL_PROFILES, load_profile
from bunker_exudyn.params.soils import with_soil_values
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import VehicleParameters, load_vehicle, parse_overrides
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
    or a file) or ``choice`` (one of ``choices``)."""

    kind: str
    allowed: Range = Range()
    choices: tuple[str, ...] = ()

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


#: The run options of ``bunker-exudyn run`` (and of a sweep's ``[base]``), by field name of
#: :class:`RunOptions`. The limits: a run lasts at most MAX_RUN_S; N >= 20 elements close the belt
#: around the wheels; the command limits are those of the recorded-input reader.
RUN_OPTION_FIELDS: Mapping[str, OptionField] = {
    "duration": OptionField("float", Range(0.0, MAX_RUN_S, lo_open=True, unit="s")),
    "elements": OptionField("int", Range(20, 1000)),
    "settle_s": OptionField("float", Range(0.0, 10.0, unit="s")),
    "step_s": OptionField("float", SOLVER_RANGES["step_s"]),
    "newton_tolerance": OptionField("float", SOLVER_RANGES["newton_relative_tolerance"]),
    "newton_acceleration": OptionField("int", SOLVER_RANGES["newton_acceleration_memory"]),
    "v_m_per_s": OptionField("float", Range(-MAX_ABS_V_M_PER_S, MAX_ABS_V_M_PER_S, unit="m/s")),
    "omega_rad_per_s": OptionField("float", Range(-MAX_ABS_OMEGA_RAD_PER_S, MAX_ABS_OMEGA_RAD_PER_S, unit="rad/s")),
    "sprocket_speed_rad_per_s": OptionField("float", Range(-MAX_ABS_SPROCKET_SPEED_RAD_PER_S,
                                                  MAX_ABS_SPROCKET_SPEED_RAD_PER_S, unit="rad/s")),
    "x_m": OptionField("float", Range(-1e4, 1e4, unit="m")),
    "y_m": OptionField("float", Range(-1e4, 1e4, unit="m")),
    "yaw_deg": OptionField("float", Range(-360.0, 360.0, unit="deg")),
    "lead_in_s": OptionField("float", Range(0.0, MAX_RUN_S, unit="s")),
    "duration_scale": OptionField("float", Range(0.0, 10.0, lo_open=True)),
    "terrain": OptionField("terrain"),
    "params": OptionField("path"),
    "inputs": OptionField("path"),
    "terrain_state": OptionField("path"),
    "memory_cell_m": OptionField("float", Range(0.002, 0.5, unit="m")),
    "memory_extent_m": OptionField("float", Range(0.5, 2000.0, unit="m")),
    "pass_gap_s": OptionField("float", Range(0.0, 3600.0, unit="s")),
    "profile": OptionField("choice", choices=MODEL_PROFILES),
}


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
    duration : float or None
        Simulated time after settling. [s]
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

    params: str | None = None
    profile: str = DEFAULT_PROFILE
    overrides: tuple[str, ...] = ()
    terrain: str | None = None
    inputs: str | None = None
    duration: float | None = None
    elements: int = DEFAULT_ELEMENTS_PER_TRACK
    settle_s: float | None = None
    step_s: float | None = None
    newton_tolerance: float | None = None
    newton_acceleration: int | None = None
    sprocket_speed_rad_per_s: float | None = None
    v_m_per_s: float | None = None
    omega_rad_per_s: float | None = None
    x_m: float | None = None
    y_m: float | None = None
    yaw_deg: float | None = None
    lead_in_s: float | None = None
    duration_scale: float | None = None
    soil_memory: bool = True
    terrain_state: str | None = None
    memory_cell_m: float | None = None
    memory_extent_m: float | None = None
    pass_gap_s: float | None = None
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

    def vehicle(self) -> VehicleParameters:
        """The vehicle parameters: the file (or the built-in set) with the profile, then the
        overrides applied (all but the ``soil.<field>`` ones, :meth:`soil_values`; ``path[i]``
        one component of a list parameter)."""
        vehicle, _ = split_values(parse_overrides(list(self.overrides)))
        return vehicle_with_values(load_vehicle(self.params).with_profile(self.profile), vehicle)

    def soil_values(self) -> dict[str, Any]:
        """The ``soil.<field>=value`` overrides as field -> value (SoilError for a field the soil
        does not have): applied to every soil of the terrain (``params.soils.with_soil_values``)."""
        return split_values(parse_overrides(list(self.overrides)))[1]

    def world(self, default: str | None = None):
        """The terrain: ``terrain`` (else ``default``, else the indoor floor) with the soil
        overrides applied."""
        return with_soil_values(load_terrain(self.terrain or default or DEFAULT_TERRAIN), self.soil_values())

    def solver(self) -> SolverSettings:
        """Solver settings: the defaults, with the profile's (``[solver]`` of its file) and
        ``step_s``, ``newton_tolerance`` and ``newton_acceleration`` if given."""
        given = {"step_s": self.step_s, "newton_relative_tolerance": self.newton_tolerance,
                 "newton_acceleration_memory": self.newton_acceleration}
        return SolverSettings(**{**load_profile(self.profile).solver,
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


def study_from_options(name: str, options: RunOptions, inputs: SprocketSpeedProfile, duration_s: float,
                       description: str, terrain: str | None = None, params: VehicleParameters | None = None,
                       pose: Pose | None = None, parameters: ParameterSet | None = None) -> Study:
    """A Study of ``inputs`` [rad/s] for ``duration_s`` [s] with the vehicle, terrain, pose, solver
    and settling of ``options``; ``terrain``, ``params`` and ``pose`` are the study's own defaults.
    ``parameters`` (a :class:`~bunker_exudyn.params.parameter_set.ParameterSet`) replaces the
    options' vehicle and terrain (its own overrides already applied)."""
    if parameters is not None:
        params, world = parameters.vehicle, parameters.terrain
    else:
        params = options.vehicle() if params is None else params
        world = options.world(terrain)
    pose = options.pose() if pose is None else pose
    settle = default_settle_s(world, pose) if options.settle_s is None else options.settle_s
    return Study(name=name, params=params, terrain=world, inputs=inputs, duration_s=float(duration_s),
                 elements_per_track=options.elements, solver=options.solver(), settle_s=settle, pose=pose,
                 description=description, soil_memory=options.memory())

"""Experiments as objects: what a run does with the vehicle, each a small frozen dataclass.

An experiment knows its sprocket-speed inputs and duration (its :class:`Timeline`) and its default
terrain (a manoeuvre starts from the options' pose, a paper case from the paper's); :meth:`Manoeuvre.study` turns it and the user's
:class:`~bunker_exudyn.simulation.options.RunOptions` into a
:class:`~bunker_exudyn.simulation.study.Study`. The built-in manoeuvres are here
(:data:`MANOEUVRES`, by name); the paper's five cases
(:class:`~bunker_exudyn.studies.runs.validation.ValidationCase`) and the identification manoeuvre
(:data:`~bunker_exudyn.studies.runs.identification.IDENTIFICATION`) are experiments of the same kind,
and ``studies.registry.EXPERIMENTS`` is the one name -> experiment table the command line,
sweeps, reports and the Python face read.

Recorded inputs (``RunOptions.inputs``, a .mat or .csv of sprocket speeds) replace a manoeuvre's
own timeline; the paper's cases read them themselves (their lead-in and time base).
"""
from __future__ import annotations

from dataclasses import dataclass

from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.options import RunOptions, study_from_options
from bunker_exudyn.simulation.study import Study, StudyError, rest_inputs, step_steer_inputs, straight_inputs

#: The run options that shape only the paper's timelines (a manoeuvre refuses them rather than
#: ignoring them silently).
PAPER_TIMELINE_OPTIONS = ("lead_in_s", "duration_scale")


@dataclass(frozen=True)
class Timeline:
    """What an experiment commands: the sprocket-speed inputs [rad/s], the simulated time after
    settling [s] and a one-line description."""

    inputs: SprocketSpeedProfile
    duration_s: float
    description: str


def recorded_timeline(options: RunOptions) -> Timeline | None:
    """The timeline of the recorded inputs ``options.inputs`` (their end unless a duration is
    given), or None without recorded inputs."""
    if options.inputs is None:
        return None
    inputs = SprocketSpeedProfile.load(options.inputs)
    return Timeline(inputs, options.duration_s or float(inputs.end_s), f"recorded sprocket speeds from {options.inputs}")


@dataclass(frozen=True)
class Manoeuvre:
    """An experiment on the run options' terrain (default: the indoor floor) from their pose.

    Subclasses define :meth:`own_timeline`; recorded inputs replace it. ``name`` names the run
    (and its result folder's study)."""

    name: str

    #: Default terrain (a built-in name) when the options give none; None: the indoor floor.
    terrain: str | None = None

    def own_timeline(self, options: RunOptions) -> Timeline:
        raise NotImplementedError

    def timeline(self, options: RunOptions) -> Timeline:
        """The recorded inputs' timeline, or the manoeuvre's own."""
        return recorded_timeline(options) or self.own_timeline(options)

    def study(self, options: RunOptions = RunOptions(), parameters: ParameterSet | None = None) -> Study:
        """The study of this manoeuvre with the vehicle, terrain, pose, solver and settling of
        ``options``; ``parameters`` (a ParameterSet) replaces the options' vehicle and terrain."""
        for option in PAPER_TIMELINE_OPTIONS:
            if getattr(options, option) is not None:
                raise StudyError(f"study {self.name!r}: {option} (--{option.replace('_', '-')}) applies to the "
                                 f"paper's studies only; give a duration instead")
        timeline = self.timeline(options)
        return study_from_options(self.name, options, timeline.inputs, timeline.duration_s, timeline.description,
                                  terrain=self.terrain, parameters=parameters)


@dataclass(frozen=True)
class Rest(Manoeuvre):
    """Standing still: both sprockets held at zero speed (also the start of a closed-loop run,
    whose controller then sets the speeds: ``description`` says what drives it)."""

    name: str = "rest"
    duration_s: float = 1.0
    description: str = "standing still on flat ground"

    def own_timeline(self, options: RunOptions) -> Timeline:
        duration = options.duration_s or self.duration_s
        return Timeline(rest_inputs(duration), duration, self.description)


@dataclass(frozen=True)
class Straight(Manoeuvre):
    """Both sprockets at one speed from ``start_s`` (``--sprocket-speed-rad-per-s``)."""

    name: str = "straight"
    sprocket_speed_rad_per_s: float = 10.0
    duration_s: float = 5.0
    start_s: float = 0.2

    def own_timeline(self, options: RunOptions) -> Timeline:
        w = self.sprocket_speed_rad_per_s if options.sprocket_speed_rad_per_s is None else options.sprocket_speed_rad_per_s
        duration = options.duration_s or self.duration_s
        return Timeline(straight_inputs(w, duration, start_s=self.start_s), duration,
                        f"straight driving, both sprockets at {w:g} rad/s")


@dataclass(frozen=True)
class StepSteer(Manoeuvre):
    """Commanded forward speed and yaw rate stepped at ``start_s`` through the robot's controller
    map (``--v-m-per-s``, ``--omega-rad-per-s``); a pivot turn is a step steer at V = 0."""

    name: str = "step-steer"
    v_m_per_s: float = 0.5
    omega_rad_per_s: float = 1.0
    duration_s: float = 10.0
    start_s: float = 1.0

    def own_timeline(self, options: RunOptions) -> Timeline:
        v = self.v_m_per_s if options.v_m_per_s is None else options.v_m_per_s
        om = self.omega_rad_per_s if options.omega_rad_per_s is None else options.omega_rad_per_s
        duration = options.duration_s or self.duration_s
        return Timeline(step_steer_inputs(v, om, duration, start_s=self.start_s), duration,
                        f"{self.name}, commanded V = {v:g} m/s and omega = {om:g} rad/s at t = {self.start_s:g} s")


#: The built-in manoeuvres by name (``bunker-exudyn run NAME``).
MANOEUVRES: dict[str, Manoeuvre] = {m.name: m for m in (
    Rest(), Straight(), StepSteer(), StepSteer(name="pivot-turn", v_m_per_s=0.0))}

"""The paper's five validation experiments (Section 3, Figs. 15-21) as data, and their comparison.

Each :class:`ValidationCase` restates one of the authors' experiment models (docs/authors_model.md §9):
terrain, duration (their ``StopTime``), initial pose (their IMU/VICON point and yaw, converted from
their y-up world to REP 103 here) and the command the operator gave (paper Secs. 3.1.1-3.3), timed
like the recorded files (docs/authors_model.md §10.1: the first non-zero sample). A case is an
experiment (:mod:`bunker_exudyn.simulation.experiments`): :meth:`ValidationCase.study` turns it
into a :class:`~bunker_exudyn.simulation.study.Study` (:func:`case_inputs`, :func:`case_pose`);
every part can be overridden from the command line.

Comparison with measurements: :mod:`bunker_exudyn.studies.analysis.reference`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Union

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.vehicle import Pose
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.params.vehicle import TRACK_SIDES, VehicleParameters, authors_to_vehicle
from bunker_exudyn.simulation.commands import CommandRamp, CommandStep
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.options import RunOptions, study_from_options
from bunker_exudyn.simulation.study import Study, constant_speed_profile
from bunker_exudyn.studies.views import plots
from bunker_exudyn.studies.analysis.reference import (  # noqa: F401  (re-exported: callers use validation.<name>)
    FIG19_ELEMENT_INDEX, GOOD_AGREEMENT_TIC, METRIC_COLUMNS, SIGNALS, STANDARD_GRAVITY_M_PER_S2, UNIT_FACTORS, Signal,
    compare_with_reference, load_reference, write_metrics)



# --------------------------------------------------------------------------------------------
# case definitions
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SprocketStep:
    """Step of both sprocket speeds at ``t_s`` (the authors' Fig. 21 ``Ramp`` blocks of duration 0).

    Parameters
    ----------
    t_s : float
        Time of the step. [s]
    right_rad_per_s, left_rad_per_s : float
        Sprocket speeds after the step, positive = forward. [rad/s]
    """

    t_s: float
    right_rad_per_s: float
    left_rad_per_s: float


Command = Union[CommandStep, CommandRamp, SprocketStep]


@dataclass(frozen=True)
class AuthorsStart:
    """Initial pose as the authors' experiment model sets it (docs/authors_model.md §9).

    Parameters
    ----------
    imu_point_m : tuple of float
        IMU/VICON point ``start`` in the authors' world (x, y up, z right). [m]
    yaw_rad : float
        Initial yaw b about the authors' (up) y axis, counter-clockwise seen from above. [rad]
    """

    imu_point_m: tuple[float, float, float]
    yaw_rad: float


@dataclass(frozen=True)
class ValidationCase:
    """One validation experiment of the paper.

    Parameters
    ----------
    name : str
        Study name (``fig15`` ...). [-]
    title : str
        Manoeuvre as the paper names it. [-]
    paper_ref : str
        Section and figure of the paper. [-]
    terrain : str
        Built-in terrain or soil name (:func:`~bunker_exudyn.params.terrain_files.load_terrain`). [-]
    duration_s : float
        Simulated time after settling, the authors' ``StopTime``. [s]
    start : AuthorsStart
        Initial pose in the authors' frame. [-]
    commands : tuple
        Commanded (V, omega) steps/ramps or direct sprocket steps, in time order. [-]
    recorded_file : str or None
        Name of the authors' recorded input file of this experiment. [-]
    figures : tuple of str
        Figures beyond the six-panel manoeuvre plot: ``"fig19"``, ``"fig21"``. [-]
    paper_tic : dict
        TIC per signal as printed in the paper's figure caption. [-]
    """

    name: str
    title: str
    paper_ref: str
    terrain: str
    duration_s: float
    start: AuthorsStart
    commands: tuple[Command, ...]
    recorded_file: str | None = None
    figures: tuple[str, ...] = ()
    paper_tic: dict[str, float] = field(default_factory=dict)

    def study(self, options: RunOptions = RunOptions(), parameters: ParameterSet | None = None) -> Study:
        """The study of this experiment: the paper's terrain, pose, input and duration unless an
        option overrides them (:func:`case_inputs`, :func:`case_pose`); ``parameters`` (a
        ParameterSet) replaces the options' vehicle and the paper's terrain."""
        parameters = options.parameters(self.terrain) if parameters is None else parameters
        inputs, duration, description = case_inputs(self, options)
        return study_from_options(self.name, options, inputs, duration, description,
                                  pose=case_pose(self, parameters.vehicle, options), parameters=parameters)


#: Fig. 21 sprocket step of the authors' model (docs/authors_model.md §3.6; negated there, positive = forward). [rad/s]
FIG21_SPROCKET_SPEED_RAD_PER_S = 5.72846083117084

# Start points and yaws as the docs/authors_model.md §9 prints them (sums of the authors' offsets kept);
# command times = first non-zero sample of the recorded files (§10.1), durations = StopTime.
VALIDATION_CASES: dict[str, ValidationCase] = {case.name: case for case in (
    ValidationCase(
        name="fig15", title="indoor step steering (V = 0.5 m/s, omega = 1 rad/s steps)",
        paper_ref="Sec. 3.1.1, Fig. 15", terrain="flat_linoleum", duration_s=39.0,
        start=AuthorsStart((5.411049943885385 + 0.012739630961239, 0.45838, 2.581958284866688 + 0.002017940438606),
                           -0.162526466768425),
        commands=(CommandStep(t_s=4.617, v_m_per_s=0.5, omega_rad_per_s=1.0),),
        recorded_file="Fig_15_speeds.mat",
        paper_tic={"yaw": 0.004, "vx": 0.039, "vy": 0.046, "linear_velocity": 0.028, "angular_velocity": 0.037}),
    # the recorded ramp (docs/authors_model.md §10.2): V step at 3.2 s, right-left difference growing
    # linearly to its plateau at about 16 s, i.e. omega 0 -> 1 rad/s in about 13 s
    ValidationCase(
        name="fig16", title="indoor ramp steering (V = 1 m/s step, omega ramp 0 -> 1 rad/s in 13 s)",
        paper_ref="Sec. 3.1.2, Fig. 16", terrain="flat_linoleum", duration_s=39.0,
        start=AuthorsStart((3.94715324412153 + 0.0127822495536560, 0.45838, 3.70264060014460 + 0.000298805176950356),
                           -0.0237739431485454 + 4.47493047320627e-06),
        commands=(CommandRamp(t0_s=3.2, t1_s=16.2, v0_m_per_s=1.0, v1_m_per_s=1.0,
                              omega0_rad_per_s=0.0, omega1_rad_per_s=1.0),),
        recorded_file="Fig_16_speeds.mat",
        paper_tic={"yaw": 0.005, "vx": 0.060, "vy": 0.048, "linear_velocity": 0.021, "angular_velocity": 0.044}),
    ValidationCase(
        name="fig18", title="outdoor pivot turn (V = 0, omega = 1 rad/s step)",
        paper_ref="Sec. 3.2.1, Figs. 18 and 19", terrain="sandy_loam_paper", duration_s=38.5,
        start=AuthorsStart((-0.00838931800339814, 0.45838, -0.00527926685977642), 2.58039403953889),
        commands=(CommandStep(t_s=3.878, v_m_per_s=0.0, omega_rad_per_s=1.0),),
        recorded_file="Fig_18_speeds.mat", figures=("fig19",),
        paper_tic={"yaw": 0.012, "vx": 0.756, "vy": 0.740, "linear_velocity": 0.424, "angular_velocity": 0.037}),
    ValidationCase(
        name="fig20", title="outdoor step steering (V = 0.5 m/s, omega = 1 rad/s steps)",
        paper_ref="Sec. 3.2.2, Fig. 20", terrain="sandy_loam_paper", duration_s=37.5,
        start=AuthorsStart((-0.00903874225186615 + 0.000928943489953018, 0.45838,
                            -0.00496296610164084 + 0.000491427617430023), 2.73916727742618 - 0.1),
        commands=(CommandStep(t_s=3.918, v_m_per_s=0.5, omega_rad_per_s=1.0),),
        recorded_file="Fig_20_speeds.mat", figures=("fig19",),
        paper_tic={"yaw": 0.012, "vx": 0.216, "vy": 0.212, "linear_velocity": 0.068, "angular_velocity": 0.080}),
    ValidationCase(
        name="fig21", title="climbing a 0.153 m step on concrete (both sprockets stepped, about 0.5 m/s)",
        paper_ref="Sec. 3.3, Fig. 21", terrain="step_0153_concrete", duration_s=12.0,
        start=AuthorsStart((-1.0601, 0.45838, 0.0), 0.0),
        commands=(SprocketStep(t_s=3.0, right_rad_per_s=FIG21_SPROCKET_SPEED_RAD_PER_S,
                               left_rad_per_s=FIG21_SPROCKET_SPEED_RAD_PER_S),),
        figures=("fig21",),
        paper_tic={"pitch_rate": 0.229, "pitch": 0.101, "longitudinal_acceleration": 0.374}),
)}
CASE_NAMES: tuple[str, ...] = tuple(VALIDATION_CASES)


def first_command_s(case: ValidationCase) -> float:
    """Time of the first command of ``case`` (the end of its standstill). [s]"""
    return min(_command_start_s(c) for c in case.commands)


def _command_start_s(command: Command) -> float:
    return command.t0_s if isinstance(command, CommandRamp) else command.t_s


def _shifted(command: Command, dt_s: float) -> Command:
    """The command moved by ``dt_s`` in time. [s]"""
    if isinstance(command, CommandRamp):
        return replace(command, t0_s=command.t0_s + dt_s, t1_s=command.t1_s + dt_s)
    return replace(command, t_s=command.t_s + dt_s)


def case_timeline(case: ValidationCase, lead_in_s: float | None = None, duration_scale: float = 1.0,
                  duration_s: float | None = None) -> tuple[tuple[Command, ...], float]:
    """Commands and duration of ``case`` with the overrides of ``run``/``validate`` applied.

    Parameters
    ----------
    case : ValidationCase
    lead_in_s : float, optional
        Standstill before the first command; default the paper's (3-4.6 s). All commands move
        with it, the duration too. [s]
    duration_scale : float
        Factor on the part of the duration after the first command (the manoeuvre itself is not
        compressed: a fig16 run with a factor below 1 stops during or soon after its ramp). [-]
    duration_s : float, optional
        Explicit duration; wins over ``duration_scale``. [s]

    Returns
    -------
    tuple
        (commands, duration [s]).
    """
    first = first_command_s(case)
    lead = first if lead_in_s is None else float(lead_in_s)
    commands = tuple(_shifted(c, lead - first) for c in case.commands)
    if duration_s is None:
        duration_s = lead + duration_scale * (case.duration_s - first)
    return commands, float(duration_s)


def commanded_profile(commands: tuple[Command, ...], duration_s: float) -> SprocketSpeedProfile:
    """Sprocket speeds of the commands: (V, omega) through the robot's controller map
    (:data:`~bunker_exudyn.simulation.commands.DEFAULT_CONTROLLER_MAP`), or direct sprocket steps (10 ms ramp).

    Parameters
    ----------
    commands : tuple
        All :class:`SprocketStep`, or all CommandStep/CommandRamp. [-]
    duration_s : float
        Last sample of the profile. [s]

    Returns
    -------
    SprocketSpeedProfile
    """
    steps = [c for c in commands if isinstance(c, SprocketStep)]
    if steps:
        if len(steps) != len(commands) or len(steps) > 1:
            raise ValueError("commanded_profile: one SprocketStep and no other command is supported")
        s = steps[0]
        return constant_speed_profile(s.right_rad_per_s, s.left_rad_per_s, s.t_s, duration_s,
                                      f"sprocket step to right {s.right_rad_per_s:.6g} / left "
                                      f"{s.left_rad_per_s:.6g} rad/s at t = {s.t_s:g} s")
    prof = SprocketSpeedProfile.commanded(list(commands), dt_s=0.01, end_s=max(duration_s, 0.02))
    return replace(prof, source=f"{prof.source}: {describe_commands(commands)}")


def describe_commands(commands: tuple[Command, ...]) -> str:
    """One-line description of the commands, e.g. ``V = 0.5 m/s, omega = 1 rad/s at t = 4.617 s``."""
    parts = []
    for c in commands:
        if isinstance(c, CommandStep):
            parts.append(f"V = {c.v_m_per_s:g} m/s, omega = {c.omega_rad_per_s:g} rad/s at t = {c.t_s:g} s")
        elif isinstance(c, CommandRamp):
            v = (f"V = {c.v0_m_per_s:g} m/s" if c.v0_m_per_s == c.v1_m_per_s
                 else f"V {c.v0_m_per_s:g} -> {c.v1_m_per_s:g} m/s")
            parts.append(f"{v}, omega {c.omega0_rad_per_s:g} -> {c.omega1_rad_per_s:g} rad/s "
                         f"over t = {c.t0_s:g}-{c.t1_s:g} s")
        else:
            parts.append(f"both sprockets to {c.right_rad_per_s:.6g} / {c.left_rad_per_s:.6g} rad/s at t = {c.t_s:g} s")
    return "; ".join(parts)


def case_inputs(case: ValidationCase, options: RunOptions) -> tuple[SprocketSpeedProfile, float, str]:
    """Input, duration and description of ``case`` from the run options.

    Reads ``inputs`` (recorded file, wins over the command), ``duration``, ``duration_scale`` and
    ``lead_in_s`` (the latter only shifts the commanded profile).

    Returns
    -------
    tuple
        (profile, duration [s], description).
    """
    duration = options.duration_s
    scale = options.duration_scale or 1.0
    head = f"{case.title} (paper {case.paper_ref})"
    inputs_path = options.inputs
    if inputs_path is not None:
        profile = SprocketSpeedProfile.load(inputs_path)
        _, duration = case_timeline(case, None, scale, duration)
        return profile, duration, f"{head}; recorded sprocket speeds from {inputs_path}"
    commands, duration = case_timeline(case, options.lead_in_s, scale, duration)
    return commanded_profile(commands, duration), duration, f"{head}; commanded {describe_commands(commands)}"


def authors_start_to_pose(start: AuthorsStart, params: VehicleParameters) -> Pose:
    """Pose of the vehicle origin V (REP 103 world) from the authors' IMU start point and yaw.

    The authors' world is (x, y up, z right) like their chassis frame, so the single conversion
    :func:`~bunker_exudyn.params.vehicle.authors_to_vehicle` (with no lateral offset) maps a world point
    to REP 103 (x, y left, z up); their yaw b about the up axis is counter-clockwise seen from
    above, i.e. our yaw. V lies ``imu`` behind/below the IMU point in the vehicle frame.

    Parameters
    ----------
    start : AuthorsStart
    params : VehicleParameters
        For the IMU position in the chassis. [-]

    Returns
    -------
    Pose
        x, y of V [m] and yaw [rad].
    """
    imu_world = authors_to_vehicle(start.imu_point_m, 0.0)
    imu_vehicle = authors_to_vehicle(params.chassis.imu_position_m, 0.5 * params.chassis.track_gauge_m)
    c, s = math.cos(start.yaw_rad), math.sin(start.yaw_rad)
    return Pose(x_m=float(imu_world[0] - (c * imu_vehicle[0] - s * imu_vehicle[1])),
                y_m=float(imu_world[1] - (s * imu_vehicle[0] + c * imu_vehicle[1])),
                yaw_rad=float(start.yaw_rad))


def case_pose(case: ValidationCase, params: VehicleParameters, options: RunOptions) -> Pose:
    """Initial pose of ``case``; ``x_m``, ``y_m`` [m] and ``yaw_deg`` [deg] of ``options`` override it."""
    return options.pose(authors_start_to_pose(case.start, params))


# --------------------------------------------------------------------------------------------
# summaries and figures
# --------------------------------------------------------------------------------------------
def _nanmax_channel(result: Result, names: tuple[str, ...]) -> float | None:
    values = [np.nanmax(result[n]) for n in names if n in result.channels and np.isfinite(result[n]).any()]
    return float(max(values)) if values else None


def step_climb_summary(result: Result, terrain) -> dict:
    """Fig. 21 key numbers: peak nose-up pitch, final pitch, height gain, on top, deepest penetration.

    Parameters
    ----------
    result : Result
    terrain : StepTerrain
        The step (edge ``edge_x_m`` [m], height ``height_m`` [m]).

    Returns
    -------
    dict
        Pitch in deg (REP 103: nose-up is negative, reported as a positive nose-up angle), height
        gain of the CoM [m], ``ends_on_top`` (every contact point beyond the edge and the CoM
        within 20 % of the step height of its climbed height), the largest depth of a contact
        point inside the step, its distance to the nearest surface point [m]
        (:func:`penetration_depth`; a point that passed through the step face would be up to the
        step height deep) and the largest vertical sinkage [m]. The authors' contact law
        measures sinkage vertically (docs/authors_model.md §7), so a point a fraction of a
        millimetre into the face's steep tanh transition (slope up to H a / 2 = 765) already has
        a vertical sinkage of centimetres while it is only micrometres inside the surface.
    """
    edge_x_m, step_height_m = float(terrain.edge_x_m), float(terrain.height_m)
    pitch_deg = np.degrees(result["chassis/rpy_rad"][:, 1])
    z = result["chassis/position_m"][:, 2]
    gain = float(z[-1] - z[0])
    points = [result[n][-1, ..., 0] for n in ("track_left/point_position_m", "track_right/point_position_m")
              if n in result.channels]
    beyond = bool(points) and all(np.nanmin(p) > edge_x_m for p in points)
    return {
        "peak_nose_up_pitch_deg": round(float(-pitch_deg.min()), 3),
        "final_pitch_deg": round(float(pitch_deg[-1]), 3),
        "com_height_gain_m": round(gain, 4),
        "ends_on_top": bool(beyond and abs(gain - step_height_m) < 0.2 * step_height_m),
        "max_contact_penetration_m": _max_normal_penetration(result, terrain),
        "max_vertical_sinkage_m": _nanmax_channel(result, ("track_left/point_total_sinkage_m",
                                                           "track_right/point_total_sinkage_m")),
    }


#: Reach of the search for the nearest surface point of a contact point below the step [m]:
#: beyond the deepest penetration the bound of the full-length tier allows (10 mm) and the rubber's
#: thickness, so that the nearest point is always found; and its resolution [m], well below the
#: step face's width (80 % of its rise within +-0.11 mm at a = 1e4 1/m).
DEPTH_SEARCH_REACH_M = 0.03
DEPTH_SEARCH_STEP_M = 2.5e-5


def penetration_depth(terrain, x_m: np.ndarray, z_m: np.ndarray) -> np.ndarray:
    """How deep the points (x, z) lie inside a surface that varies along x only (the step): the
    distance to the nearest surface point (x', z(x')), searched within
    :data:`DEPTH_SEARCH_REACH_M` on a :data:`DEPTH_SEARCH_STEP_M` lattice and refined by the
    parabola through the best three [m] (0 for points above the surface). Vertical sinkage is
    only the way out straight up: just past the step's edge a point 5 mm below the plateau is
    a fraction of a millimetre behind the face, and the tangent plane at the point (s / sqrt(1 +
    |grad z|^2), nearly flat there) does not see the face either."""
    x, z = np.asarray(x_m, dtype=float), np.asarray(z_m, dtype=float)
    depth = np.zeros(x.shape)
    below = terrain.heights(x, np.zeros_like(x)) - z > 0.0
    offsets = np.arange(-DEPTH_SEARCH_REACH_M, DEPTH_SEARCH_REACH_M + 0.5 * DEPTH_SEARCH_STEP_M, DEPTH_SEARCH_STEP_M)
    index = np.flatnonzero(below)
    for chunk in np.array_split(index, max(1, len(index) // 2000)):
        if chunk.size == 0:
            continue
        xs = x[chunk, None] + offsets[None, :]
        d2 = (xs - x[chunk, None]) ** 2 + (terrain.heights(xs, np.zeros_like(xs)) - z[chunk, None]) ** 2
        k = np.clip(np.argmin(d2, axis=1), 1, len(offsets) - 2)
        rows = np.arange(chunk.size)
        lo, mid, hi = d2[rows, k - 1], d2[rows, k], d2[rows, k + 1]
        curvature = lo - 2.0 * mid + hi
        # the parabola's minimum through the three samples (never above the best sample)
        refined = np.where(curvature > 0.0, mid - 0.125 * (hi - lo) ** 2 / np.where(curvature > 0.0, curvature, 1.0), mid)
        depth[chunk] = np.sqrt(np.maximum(np.minimum(refined, mid), 0.0))
    return depth


def _max_normal_penetration(result: Result, terrain) -> float | None:
    """Largest depth of any contact point inside the step (:func:`penetration_depth`, the
    distance to the nearest surface point) [m]; None without point channels."""
    deepest = None
    for side in TRACK_SIDES:
        names = (f"track_{side}/point_total_sinkage_m", f"track_{side}/point_position_m")
        if not all(n in result.channels for n in names):
            continue
        sinkage, position = result[names[0]], result[names[1]]
        # the nearest surface point is never farther than straight up: only the points whose
        # vertical sinkage could hold the deepest need the search
        touching = np.isfinite(sinkage) & (sinkage > 0.0)
        if not touching.any():
            continue
        vertical = sinkage[touching]
        x, z = position[..., 0][touching], position[..., 2][touching]
        candidates = vertical >= min(0.5e-3, float(vertical.max()))
        depth = penetration_depth(terrain, x[candidates], z[candidates])
        deepest = max(float(depth.max()), deepest or 0.0)
    return deepest


def spiral_radii(result: Result, times_s: tuple[float, ...]) -> list[float | None]:
    """Instantaneous radius of the path V / omega at the given times (fig16: shrinks as omega ramps). [m]"""
    t = result["time_s"]
    v = result["chassis/velocity_vehicle_m_per_s"][:, 0]
    w = result["chassis/angular_velocity_rad_per_s"][:, 2]
    out: list[float | None] = []
    for tq in times_s:
        m = np.abs(t - tq) <= 0.25
        wq = float(np.mean(w[m])) if m.any() else 0.0
        out.append(round(float(np.mean(v[m])) / wq, 4) if m.any() and abs(wq) > 1e-3 else None)
    return out


def summary_extras(case: ValidationCase, terrain, result: Result) -> dict:
    """Case-specific numbers added to the run summary (``done when`` criteria of the issue)."""
    out: dict = {"paper": case.paper_ref}
    if len(result["time_s"]) < 2:
        return out
    if "fig21" in case.figures:
        out.update(step_climb_summary(result, terrain))
    if case.name == "fig16":
        times = tuple(float(t) for t in (6.0, 9.0, 12.0, 15.0, 18.0) if t <= result["time_s"][-1])
        out["path_radius_at_s"] = dict(zip((f"{t:g}" for t in times), spiral_radii(result, times)))
    return out


def write_case_figures(case: ValidationCase, terrain, result: Result, out_dir: str | Path, title: str,
                       rolling_radius_m: float, track_width_m: float,
                       figure_format: plots.FigureFormat = plots.FigureFormat()) -> list[Path]:
    """The case's figures beyond the six-panel plot: Fig. 19 (grouser sinkage) and Fig. 21 (step;
    its side view needs the ``terrain``, without which it is left out)."""
    paths = []
    if "fig19" in case.figures:
        path = plots.plot_grouser_sinkage(result, out_dir, title, FIG19_ELEMENT_INDEX, figure_format)
        paths += [path] if path is not None else []
    if "fig21" in case.figures and terrain is not None:
        paths.append(plots.plot_step_climb(result, out_dir, title, terrain, rolling_radius_m, track_width_m,
                                           STANDARD_GRAVITY_M_PER_S2, figure_format))
    return paths

"""The named studies (``bunker-exudyn run NAME``): how each is built from the run options,
summarised and written out."""
from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
from bunker_exudyn.params.parameter_set import ParameterSet
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics.skid_steer import no_slip_kinematics
from bunker_exudyn.simulation.commands import DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.energy import energy_summary
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.experiments import MANOEUVRES
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.study import Study
from bunker_exudyn.studies.runs import identification, validation
from bunker_exudyn.studies.views import plots
from bunker_exudyn.studies.analysis.agreement import ReferenceData
from bunker_exudyn.studies.analysis.locomotion import locomotion_summary
from bunker_exudyn.io.safe_files import write_text_atomic
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK

#: Every named experiment (``bunker-exudyn run NAME``, a sweep's ``study``, ``bx.make_study``): the
#: built-in manoeuvres, the identification manoeuvre and the paper's five cases. Each builds its
#: study from the run options (``.study(options)``; :mod:`bunker_exudyn.simulation.experiments`).
EXPERIMENTS: dict = {**MANOEUVRES, identification.IDENTIFICATION.name: identification.IDENTIFICATION,
                     **validation.VALIDATION_CASES}
STUDY_NAMES = tuple(EXPERIMENTS)


def make_study(name: str, options: RunOptions = RunOptions(), parameters: ParameterSet | None = None) -> Study:
    """Build the study ``name`` (one of :data:`STUDY_NAMES`) from the user's run options.

    The paper's validation studies (``fig15`` ... ``fig21``) are defined in
    :mod:`~bunker_exudyn.studies.runs.validation`; their terrain, pose, input and duration are the
    paper's unless an option overrides them. The others are the manoeuvres of
    :mod:`~bunker_exudyn.simulation.experiments` and the identification manoeuvre.
    ``parameters`` (a :class:`~bunker_exudyn.params.parameter_set.ParameterSet`) replaces the
    options' vehicle and terrain.
    """
    experiment = EXPERIMENTS.get(name)
    if experiment is None:
        raise ValueError(f"unknown study {name!r} (one of {', '.join(STUDY_NAMES)})")
    return experiment.study(options, parameters)


def steady_window(result: Result, fraction: float = 0.3) -> np.ndarray:
    """Mask of the last ``fraction`` of the run (the steady part of a constant-input manoeuvre)."""
    t = result["time_s"]
    return t >= t[-1] - fraction * (t[-1] - t[0])


def summarise(study: Study, result: Result) -> dict:
    """Key numbers of a run: steady speed and yaw rate against the no-slip kinematic values, plus
    the case-specific numbers of a validation study (:func:`validation.summary_extras`)."""
    out = _steady_summary(study, result)
    case = validation.VALIDATION_CASES.get(study.name)
    return out if case is None else {**out, **validation.summary_extras(case, study.terrain, result)}


def _steady_summary(study: Study, result: Result) -> dict:
    """Steady speed and yaw rate of the last 30 % against the no-slip kinematic values."""
    layout = layout_track(study.params, study.elements_per_track, study.pretension_N)
    r_model = effective_rolling_radius(study.params, layout)
    gauge = study.params.chassis.track_gauge_m
    out = {"study": study.name, "status": result.status, "wall_time_s": round(float(result.attributes["wall_time_s"]), 2),
           "simulated_s": float(result["time_s"][-1]) if len(result["time_s"]) else -study.settle_s,
           "model_profile": study.params.profile, "elements_per_track": study.elements_per_track, "belt_pretension_N": round(layout.pretension_N, 1),
           "model_rolling_radius_m": round(r_model, 6)}
    if len(result["time_s"]) < 2 or result["time_s"][-1] <= 0.0:
        return out  # stopped before the measured part began
    m = steady_window(result)
    if m.sum() < 2:
        return out
    v = result["chassis/velocity_vehicle_m_per_s"][m, 0]
    w = result["chassis/angular_velocity_rad_per_s"][m, 2]
    wr = result["inputs/sprocket_speed_right_rad_per_s"][m]
    wl = result["inputs/sprocket_speed_left_rad_per_s"][m]
    v_kin, w_kin = no_slip_kinematics(wr.mean(), wl.mean(), r_model, gauge)
    weight = result.attributes["total_mass_kg"] * study.params.environment.gravity_m_per_s2
    out.update({
        "steady_window_s": [round(float(result["time_s"][m][0]), 3), round(float(result["time_s"][m][-1]), 3)],
        "steady_forward_speed_m_per_s": round(float(v.mean()), 5),
        "steady_yaw_rate_rad_per_s": round(float(w.mean()), 5),
        "no_slip_forward_speed_m_per_s": round(float(v_kin), 5),
        "no_slip_yaw_rate_rad_per_s": round(float(w_kin), 5),
        "no_slip_basis": f"r = {r_model:.5f} m (model belt on sprocket), B = {gauge} m (track gauge)",
        "mean_ground_reaction_over_weight": round(float(result["ground/normal_force_N"][m].mean() / weight), 5),
        "sprocket_speed_left_rad_per_s": round(float(result["left/sprocket_speed_rad_per_s"][m].mean()), 4),
        "sprocket_speed_right_rad_per_s": round(float(result["right/sprocket_speed_rad_per_s"][m].mean()), 4),
    })
    out["locomotion"] = _rounded(locomotion_summary(result, m, gauge, r_model))
    if "energy/drive_work_J" in result.channels:
        out["energy_steady_window"] = _rounded(energy_summary(result.channels, m, weight))
    warnings = steadiness_warnings(study.inputs, float(result["time_s"][-1]), float(result["time_s"][m][0]))
    if warnings:
        out["warnings"] = warnings
    return out


def steadiness_warnings(inputs: SprocketSpeedProfile, end_s: float, window_start_s: float,
                        change_fraction: float = 0.02) -> list[str]:
    """Why the 'steady' numbers of a run may not be steady: it ended before the manoeuvre's
    first command (the numbers are a parked robot's), or its steady window starts before the
    command's last change larger than ``change_fraction`` of the largest command. [s]"""
    speeds = np.column_stack([inputs.right_rad_per_s, inputs.left_rad_per_s])
    scale = float(np.abs(speeds).max())
    if scale == 0.0:
        return []
    t = np.asarray(inputs.time_s)
    first = float(t[np.argmax(np.abs(speeds).max(axis=1) > 0.0)])
    if end_s < first:
        return [f"the run ended at t = {end_s:.3f} s, before the manoeuvre's first command at t = {first:.3f} s: "
                f"the steady values are those of the robot at rest"]
    jumps = np.flatnonzero(np.abs(np.diff(speeds, axis=0)).max(axis=1) > change_fraction * scale)
    last_change = float(t[jumps[-1] + 1]) if len(jumps) else first
    if window_start_s < last_change:
        return [f"the steady window starts at t = {window_start_s:.3f} s, before the command's last change at "
                f"t = {last_change:.3f} s: the steady values include the transient"]
    return []


def _rounded(value, digits: int = 5):
    """``value`` with its floats rounded to ``digits`` significant digits (lists and dicts too)."""
    if isinstance(value, dict):
        return {k: _rounded(v, digits) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v, digits) for v in value]
    return float(f"{value:.{digits}g}") if isinstance(value, float) else value


def write_outputs(study: Study, result: Result, summary: dict, out_dir: str | Path,
                  reference: tuple[Path, ReferenceData] | None = None) -> None:
    """result.h5, summary.json, the PNG plots and, with a reference, metrics.json/csv into ``out_dir``.

    Parameters
    ----------
    reference : (path, ReferenceData), optional
        Measured signals (:func:`validation.load_reference`) to compare with (TIC, paper eq. 6).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.attributes["summary"] = json.dumps(summary)
    result.to_hdf5(out / "result.h5")
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2))
    case = validation.VALIDATION_CASES.get(study.name)
    if reference is not None:
        rows = validation.compare_with_reference(result, reference[1], case.paper_tic if case else None)
        validation.write_metrics(rows, reference[0], out)
    make_figures(result, out, study.name, study.description, str(result.attributes.get("terrain", "")), study.params,
                 summary.get("model_rolling_radius_m", DEFAULT_CONTROLLER_MAP.rolling_radius_m), study.terrain)


#: What the drive figure (power, slip, sinkage) reads; every full-model run records them.
DRIVE_FIGURE_CHANNELS = ("right/sprocket_torque_N_m", "left/sprocket_torque_N_m", "right/sprocket_speed_rad_per_s",
                         "left/sprocket_speed_rad_per_s", "imu/angular_rate_rad_per_s",
                         "chassis/velocity_vehicle_m_per_s", "chassis/position_m")


def make_figures(result: Result, out_dir: str | Path, name: str, description: str, terrain_name: str,
                 params, rolling_radius_m: float, terrain=None,
                 figure_format: plots.FigureFormat = plots.FigureFormat()) -> list[Path]:
    """Every figure a study makes of its result (the run's output and ``bunker-exudyn plot``):
    the six manoeuvre panels with the no-slip prediction and the command, the ground reaction
    against the weight, the sprocket speeds, the drive power, slip and sinkage, and a validation case's own figures (``terrain``: needed by
    Fig. 21's side view). Titles name the study and the terrain. Returns the files written."""
    if len(result["time_s"]) < 2:
        return []
    out = Path(out_dir)
    title = textwrap.fill(f"{name} on {terrain_name}: {description}", 120)
    gauge = params.chassis.track_gauge_m
    weight = float(result.attributes["total_mass_kg"]) * params.environment.gravity_m_per_s2
    files = [plots.plot_manoeuvre(result, out, title, rolling_radius_m, gauge, figure_format),
             plots.plot_ground_reaction(result, out, weight, figure_format, title),
             plots.plot_sprocket_speeds(result, out, figure_format, title)]
    if all(name in result.channels for name in DRIVE_FIGURE_CHANNELS):
        files.append(plots.plot_drive(result, out, title, rolling_radius_m, gauge, figure_format))
    ruts = plots.plot_ruts(result, out, figure_format)
    files += [ruts] if ruts is not None else []
    case = validation.VALIDATION_CASES.get(name)
    if case is not None:
        files += validation.write_case_figures(case, terrain, result, out, title, rolling_radius_m, gauge, figure_format)
    return files


def params_of(result: Result):
    """The vehicle parameters a result was run with: its parameter file (the built-in set if the
    file is gone) with its model profile (``authors`` for results older than the profiles) and its
    recorded overrides (which include the profile's)."""
    a = result.attributes
    params_file = a.get("vehicle_parameters_file")
    params = load_vehicle(params_file if params_file and Path(str(params_file)).is_file() else None)
    params = params.with_profile(str(a.get("model_profile", DEFAULT_PROFILE)))
    overrides = json.loads(a["vehicle_parameter_overrides"]) if a.get("vehicle_parameter_overrides") else {}
    return params.replace_values(overrides)


def terrain_of(result: Result):
    """The library terrain a result names, or None (a terrain given by a function, a moved file)."""
    try:
        return load_terrain(str(result.attributes.get("terrain", "")))
    except TerrainError:
        return None


def figures_from_attributes(result: Result, out_dir: str | Path,
                            figure_format: plots.FigureFormat = plots.FigureFormat()) -> list[Path]:
    """:func:`make_figures` of a result read from its file alone (its attributes name the study,
    terrain, parameter file and overrides; the stepping API's files included) into
    ``out_dir``."""
    a = result.attributes
    params, terrain = params_of(result), terrain_of(result)
    summary = json.loads(a["summary"]) if isinstance(a.get("summary"), str) else {}
    radius = summary.get("model_rolling_radius_m")
    if radius is None:
        radius = effective_rolling_radius(params, layout_track(params, int(a.get("elements_per_track", DEFAULT_ELEMENTS_PER_TRACK))))
    terrain_name = str(a.get("terrain", "unknown terrain"))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return make_figures(result, out, str(a.get("study", "run")), str(a.get("description", "")), terrain_name, params,
                        float(radius), terrain, figure_format)

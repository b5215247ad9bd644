"""Identification of the reduced model from runs of the full model (``bunker-exudyn identify``).

The identification manoeuvre is a sequence of commanded (V, omega) steps that covers forward
speeds 0-0.8 m/s, yaw rates -1.2 to 1.2 rad/s, straight driving and two pivot turns. It shares no
segment with the validation inputs (fig15/fig20: V = 0.5, omega = 1; fig18: V = 0, omega = 1),
so the validation of the identified model on those inputs is out of sample.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.reduced import ReducedParameters
from bunker_exudyn.simulation.commands import CommandStep
from bunker_exudyn.simulation.experiments import Manoeuvre, Timeline
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.reduced_stepping import simulate_profile
from bunker_exudyn.studies.analysis.agreement import compare_signals, lowpass, theil_inequality_coefficient

#: (start [s], V [m/s], omega [rad/s]) of the identification manoeuvre, result time.
IDENTIFICATION_STEPS: tuple[tuple[float, float, float], ...] = (
    (0.5, 0.5, 0.0),
    (2.5, 0.5, 0.5),
    (4.5, 0.8, -0.4),
    (6.5, 0.2, -1.0),
    (8.5, 0.0, 0.6),
    (10.5, 0.3, 1.2),
    (12.5, 0.65, -0.8),
    (14.5, 0.0, -1.2),
)
#: Prefix of ``inputs_source`` of an identification run; the JSON steps follow it.
_STEPS_SOURCE_PREFIX = "identification steps "
#: Duration of the identification manoeuvre after settling [s].
IDENTIFICATION_DURATION_S = 18.0


def identification_commands(steps: tuple[tuple[float, float, float], ...] = IDENTIFICATION_STEPS) -> list[CommandStep]:
    """The identification manoeuvre (or the given (t [s], V [m/s], omega [rad/s]) steps) as command
    steps (result time)."""
    return [CommandStep(t_s=t, v_m_per_s=v, omega_rad_per_s=w) for t, v, w in steps]


# ------------------------------------------------------------------------------------------
# fitting the reduced model to full-model runs
# ------------------------------------------------------------------------------------------

#: Coefficients fitted by :func:`fit_reduced_model`, with their bounds (physical ranges). The
#: contact length L is not among them: forward speed and yaw rate barely tell L from the lateral
#: resistance factor k_lat (both set the turning-resistance moment; measured: with L fixed at
#: 0.6, 0.7 or 0.8 m the fit TICs change by < 0.004). With L free, the fit on the sandy loam ran
#: to the 2 m bound with k_lat = 0.12, and the too weak lateral force of that model doubled the
#: closed-loop lane-change error (24 mm RMS against the full model's 8.8 mm; 10.8 mm with L
#: fixed; measured, see the issue-8 note). L is therefore fixed at :data:`CONTACT_LENGTH_M`.
FREE_PARAMETERS: dict[str, tuple[float, float]] = {
    "yaw_inertia_kg_m2": (2.0, 100.0),
    "friction_coefficient": (0.05, 2.0),
    "slip_speed_scale_m_per_s": (1e-3, 1.0),
    "lateral_resistance_factor": (0.05, 5.0),
    "rolling_resistance_coefficient": (0.0, 0.3),
    "reverse_traction_factor": (0.2, 5.0),
}
#: Window [s] and floor (fraction of the run's RMS) of :func:`residual_scale`.
RESIDUAL_WINDOW_S = 2.0
RESIDUAL_FLOOR_FRACTION = 0.1
#: Cutoff [Hz] of the low-passed comparison in :func:`compare`: below the full model's
#: grouser-passing ripple (5.9 Hz in the fig18 pivot turn: belt at 0.35 m/s, 5.86 cm pitch)
#: and above the vehicle's yaw and speed response (time constants 0.1-0.3 s).
COMPARISON_LOWPASS_HZ = 2.0
#: The compared signals: (name, result channel, column) -- forward speed (vehicle x) and yaw rate.
SIGNALS = (("forward_speed_m_per_s", "chassis/velocity_vehicle_m_per_s", 0),
           ("yaw_rate_rad_per_s", "chassis/angular_velocity_rad_per_s", 2))


#: Effective track contact length L of the reduced model [m]: the lower belt run on flat ground
#: (outermost road-wheel axles 0.33 m apart, plus the belt wrapped under the outer road wheels
#: and pressed down toward idler and sprocket); the rigid-floor fit with L free gave 0.58 m.
CONTACT_LENGTH_M = 0.6


def initial_parameters(mass_kg: float, rolling_radius_m: float, track_gauge_m: float, terrain: str,
                       gravity_m_per_s2: float = 9.81, speed_filter_cutoff_Hz: float = 50.0,
                       contact_length_m: float = CONTACT_LENGTH_M) -> ReducedParameters:
    """Starting point of the fit: the full model's mass, rolling radius, gauge and filter, the
    contact length L (kept); generic guesses (I_z = 20 kg m^2, mu = 0.8, s_0 = 5 cm/s, k_lat = 1,
    f_r = 0.02) for the rest."""
    return ReducedParameters(mass_kg=mass_kg, yaw_inertia_kg_m2=20.0, rolling_radius_m=rolling_radius_m,
                             track_gauge_m=track_gauge_m, contact_length_m=contact_length_m, friction_coefficient=0.8,
                             slip_speed_scale_m_per_s=0.05, lateral_resistance_factor=1.0,
                             rolling_resistance_coefficient=0.02, gravity_m_per_s2=gravity_m_per_s2,
                             speed_filter_cutoff_Hz=speed_filter_cutoff_Hz, terrain=terrain)


def recorded_profile(result: Result) -> SprocketSpeedProfile:
    """The sprocket-speed input of a full-model run (channels ``inputs/sprocket_speed_*``, the
    filtered reference at the samples, t >= 0). Filtering it again in the reduced model adds one
    filter lag, 3.2 ms, negligible against the 10 ms samples."""
    t = np.asarray(result["time_s"], dtype=float)
    keep = t >= 0.0
    t = t[keep]
    return SprocketSpeedProfile(t, result["inputs/sprocket_speed_right_rad_per_s"][keep],
                                result["inputs/sprocket_speed_left_rad_per_s"][keep],
                                f"recorded input of {result.attributes.get('study', 'a run')}")


def run_reduced_on(params: ReducedParameters, full: Result, profile: SprocketSpeedProfile | None = None) -> Result:
    """The reduced model on the input of the full-model run ``full`` (``profile`` if given, else
    :func:`recorded_profile`), from rest at its start, to the run's end."""
    profile = recorded_profile(full) if profile is None else profile
    return simulate_profile(params, profile, float(full["time_s"][-1]))


def run_input(full: Result) -> SprocketSpeedProfile:
    """The exact input of a run of the identification manoeuvre (its unfiltered commanded profile,
    rebuilt from the steps the run recorded in ``inputs_source``, so runs of an older manoeuvre
    stay usable), else the recorded one (:func:`recorded_profile`)."""
    source = str(full.attributes.get("inputs_source", ""))
    if full.attributes.get("study") == "identification" and source.startswith(_STEPS_SOURCE_PREFIX):
        steps = tuple(tuple(float(x) for x in step) for step in json.loads(source[len(_STEPS_SOURCE_PREFIX):]))
        return identification_profile(steps, end_s=max(float(full["time_s"][-1]), steps[-1][0]))
    return recorded_profile(full)


def compare(reduced: Result, full: Result, lowpass_Hz: float = COMPARISON_LOWPASS_HZ) -> dict[str, dict]:
    """Reduced against full model, for the forward speed and the yaw rate on the full run's
    samples (t >= 0): TIC (paper eq. 6), RMSE, max error and correlation of the raw signals;
    ``tic_lowpass``, the TIC of both signals low-passed at ``lowpass_Hz`` (:func:`lowpass`);
    and ``tic_lowpassed_full``, the raw TIC of the full signal's own low-passed version against
    it: the score of a model that reproduced the full model exactly below the cutoff and had
    nothing above it. In a steady segment that is the share of the full model's fast ripple
    (grouser and element passing, 5-12 Hz), which a model without grousers cannot follow: for
    such a model it is close to a lower bound of the raw TIC (fig18 forward speed: 0.18). In
    step responses it is no bound (the filter also smooths the steps)."""
    t_full = np.asarray(full["time_s"], dtype=float)
    keep = t_full >= 0.0
    out = {}
    for name, channel, column in SIGNALS:
        t, y_full = t_full[keep], full[channel][keep, column]
        c = compare_signals(reduced["time_s"], reduced[channel][:, column], t, y_full, name)
        grid, slow_full = lowpass(t, y_full, lowpass_Hz)
        _, slow_reduced = lowpass(t, np.interp(t, reduced["time_s"], reduced[channel][:, column]), lowpass_Hz)
        out[name] = {"tic": c.tic, "rmse": c.rmse, "max_abs_error": c.max_abs_error, "correlation": c.correlation,
                     "full_rms": float(np.sqrt(np.mean(y_full ** 2))),
                     "tic_lowpass": theil_inequality_coefficient(slow_reduced, slow_full),
                     "tic_lowpassed_full": theil_inequality_coefficient(slow_full, np.interp(grid, t, y_full))}
    return out


def residual_scale(t_s: np.ndarray, y: np.ndarray, window_s: float = RESIDUAL_WINDOW_S,
                   floor_fraction: float = RESIDUAL_FLOOR_FRACTION) -> np.ndarray:
    """Weight divisor of the fit residuals at each sample: the RMS of ``y`` over a centred window
    of ``window_s`` [s], at least ``floor_fraction`` of the RMS over the whole run (and 1e-3 in
    the units of ``y``). A relative error measure: without it, the fit ignores the few cm/s of
    backward drift of a pivot turn next to the 0.5-0.8 m/s of the driving segments."""
    y = np.asarray(y, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    cumulative = np.concatenate([[0.0], np.cumsum(y ** 2)])
    lo = np.searchsorted(t_s, t_s - 0.5 * window_s, side="left")
    hi = np.searchsorted(t_s, t_s + 0.5 * window_s, side="right")
    local = np.sqrt((cumulative[hi] - cumulative[lo]) / np.maximum(hi - lo, 1))
    floor = max(floor_fraction * float(np.sqrt(np.mean(y ** 2))), 1e-3)
    return np.maximum(local, floor)


@dataclass(frozen=True)
class Identification:
    """Outcome of :func:`fit_reduced_model`: the parameters and the fit on the identification runs."""

    params: ReducedParameters
    fit: dict  # per run: compare() of the identified model
    cost: float
    evaluations: int
    wall_s: float


def fit_reduced_model(full_runs: list[Result], initial: ReducedParameters,
                      free: dict[str, tuple[float, float]] = FREE_PARAMETERS,
                      profiles: list[SprocketSpeedProfile] | None = None) -> Identification:
    """Least-squares fit of the free coefficients to the forward speed and yaw rate of the runs.

    ``profiles`` are the runs' inputs (default :func:`run_input` of each run).

    Residuals: reduced minus full model at the full model's samples, divided by
    :func:`residual_scale` of the full signal (its local RMS, so speeds and yaw rates, and slow
    and fast segments such as the small backward drift of a pivot turn, weigh alike). Bounded
    trust-region reflective solver (scipy.optimize.least_squares).
    """
    from scipy.optimize import least_squares
    if not full_runs:
        raise ValueError("fit_reduced_model: no identification runs")
    names = list(free)
    profiles = [run_input(full) for full in full_runs] if profiles is None else profiles
    prepared = []
    for full, profile in zip(full_runs, profiles):
        t = np.asarray(full["time_s"], dtype=float)
        keep = t >= 0.0
        targets = [(full[ch][keep, col], residual_scale(t[keep], full[ch][keep, col])) for _, ch, col in SIGNALS]
        prepared.append((full, profile, t[keep], targets))

    def residuals(x: np.ndarray) -> np.ndarray:
        params = replace(initial, **dict(zip(names, map(float, x))))
        parts = []
        for full, profile, t, targets in prepared:
            reduced = run_reduced_on(params, full, profile)
            for (_, ch, col), (target, scale) in zip(SIGNALS, targets):
                parts.append((np.interp(t, reduced["time_s"], reduced[ch][:, col]) - target) / scale)
        return np.concatenate(parts)

    lo = [free[n][0] for n in names]
    hi = [free[n][1] for n in names]
    x0 = np.clip([getattr(initial, n) for n in names], lo, hi)
    t0 = time.perf_counter()
    solution = least_squares(residuals, x0, bounds=(lo, hi), x_scale="jac", diff_step=1e-4, ftol=1e-10, xtol=1e-10)
    wall = time.perf_counter() - t0
    params = replace(initial, **dict(zip(names, map(float, solution.x))))
    fit = {str(full.attributes.get("study", f"run {i}")): compare(run_reduced_on(params, full, profile), full)
           for i, (full, profile) in enumerate(zip(full_runs, profiles))}
    return Identification(params, fit, float(solution.cost), int(solution.nfev), wall)


def validate_reduced_model(params: ReducedParameters, full_runs: list[Result]) -> list[dict]:
    """Reduced against full model on runs not used for the fit; per run the metrics of
    :func:`compare` and the measured speed ratio (full-model wall time of the run over the
    reduced model's wall time on the same input, both in this process where possible). The
    timing follows one untimed warm-up run: the first call in a process pays about 0.3 s of
    imports and first-use set-up (measured), which is not a cost per simulation."""
    rows = []
    if full_runs:
        run_reduced_on(params, full_runs[0])  # warm-up, untimed
    for full in full_runs:
        t0 = time.perf_counter()
        reduced = run_reduced_on(params, full)
        wall_reduced = time.perf_counter() - t0
        simulated = float(reduced["time_s"][-1])
        wall_full = float(full.attributes.get("wall_time_s", math.nan))
        rows.append({"run": str(full.attributes.get("study", "?")), "simulated_s": simulated,
                     "full_wall_s": wall_full, "reduced_wall_s": wall_reduced,
                     "reduced_times_faster_than_real_time": simulated / wall_reduced,
                     "speed_ratio_full_over_reduced": wall_full / wall_reduced,
                     "metrics": compare(reduced, full)})
    return rows


def write_identification(ident: Identification, path: str | Path, runs: list[str]) -> Path:
    """The identified parameters as TOML, with the fit quality in the header and ``source``."""
    tics = "; ".join(f"{run}: TIC V {m['forward_speed_m_per_s']['tic']:.3f}, yaw rate {m['yaw_rate_rad_per_s']['tic']:.3f}"
                     for run, m in ident.fit.items())
    params = replace(ident.params, source=f"identified from {', '.join(runs)} ({tics})")
    header = (f"Reduced skid-steer model of the BUNKER PRO identified by `bunker-exudyn identify`\n"
              f"terrain: {params.terrain}\nfit: {tics}\n"
              f"least squares: cost {ident.cost:.4g}, {ident.evaluations} evaluations, {ident.wall_s:.1f} s")
    return params.to_toml(path, header)


def identification_profile(steps: tuple[tuple[float, float, float], ...] = IDENTIFICATION_STEPS,
                           end_s: float | None = None) -> SprocketSpeedProfile:
    """The identification manoeuvre (or the given steps, see :func:`identification_commands`) as
    sprocket speeds (the robot's controller map, 10 ms) up to ``end_s`` (default
    :data:`IDENTIFICATION_DURATION_S`) [s]."""
    end_s = IDENTIFICATION_DURATION_S if end_s is None else end_s
    profile = SprocketSpeedProfile.commanded(identification_commands(steps), dt_s=0.01, end_s=end_s)
    return replace(profile, source=_STEPS_SOURCE_PREFIX + json.dumps(steps))


@dataclass(frozen=True)
class IdentificationRun(Manoeuvre):
    """The identification manoeuvre as an experiment (``bunker-exudyn run identification``): the
    command steps of :func:`identification_profile` over :data:`IDENTIFICATION_DURATION_S`."""

    name: str = "identification"

    def own_timeline(self, options: RunOptions) -> Timeline:
        return Timeline(identification_profile(), options.duration_s or IDENTIFICATION_DURATION_S,
                        "identification manoeuvre of the reduced model (command steps, studies/runs/identification.py)")


#: The identification experiment of the registry.
IDENTIFICATION = IdentificationRun()

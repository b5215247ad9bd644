"""Run metrics of a sweep point: small functions ``f(study, result, **options)`` with a unit, in one
registry (:func:`default_metrics`); the compaction assessment plugs in as ``compaction``.
"""
from __future__ import annotations

import dataclasses
import inspect
import json
import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.schema import one_line
from bunker_exudyn.simulation.energy import energy_summary
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.analysis.compaction import GroundMemory, compaction_metrics
from bunker_exudyn.studies.analysis.locomotion import deepest_sinkages, steady_slip, travel
from bunker_exudyn.studies.runs.registry import steady_window

if TYPE_CHECKING:  # h5py is imported only where results are read
    from bunker_exudyn.io.results import Result


class MetricUnavailable(ValueError):
    """A metric cannot be computed from this run (the message says why); recorded as NaN."""


@dataclasses.dataclass(frozen=True)
class Metric:
    """One quantity extracted from a finished run.

    Attributes
    ----------
    name : str
        Name used in the specification's ``metrics`` list. [-]
    unit : str
        Unit suffix of the table column (``"rad_per_s"``; ``""`` for dimensionless). [-]
    function : callable
        ``function(study, result, **options) -> float | Mapping[str, float]``; a module-level
        function (it is pickled to the workers). [unit]
    description : str
        One line for the reader of the table. [-]
    options : tuple of str or None
        Keyword options the function accepts (``[metric_options.NAME]``); None: not checked
        when the specification is read. [-]
    """

    name: str
    unit: str
    function: Callable[..., Any]
    description: str = ""
    options: tuple[str, ...] | None = ()

    @property
    def column(self) -> str:
        """Table column: the name with its unit, e.g. ``steady_yaw_rate_rad_per_s``. [-]"""
        return f"{self.name}_{self.unit}" if self.unit else self.name


class MetricRegistry:
    """Metrics by name; extensible with :meth:`register`."""

    def __init__(self, metrics: Sequence[Metric] = ()) -> None:
        self._metrics: dict[str, Metric] = {}
        for metric in metrics:
            self.register(metric)

    def register(self, metric: Metric) -> None:
        """Add ``metric`` (ValueError if its name is taken)."""
        if metric.name in self._metrics:
            raise ValueError(f"metric {metric.name!r} is already registered")
        self._metrics[metric.name] = metric

    def names(self) -> tuple[str, ...]:
        """Registered names, in registration order. [-]"""
        return tuple(self._metrics)

    def __contains__(self, name: object) -> bool:
        return name in self._metrics

    def __getitem__(self, name: str) -> Metric:
        return self._metrics[name]


def _steady(result: Result) -> np.ndarray:
    """Mask of the steady window (the last 30 % of the run, as in the run summary); >= 2 samples."""
    if len(result["time_s"]) < 2:
        raise MetricUnavailable("fewer than 2 samples")
    mask = steady_window(result)
    if np.count_nonzero(mask) < 2:
        raise MetricUnavailable("fewer than 2 samples in the steady window")
    return mask


def _channel(result: Result, name: str) -> np.ndarray:
    """A result channel, or MetricUnavailable naming it."""
    if name not in result.channels:
        raise MetricUnavailable(f"the result has no channel '{name}'")
    return np.asarray(result[name], dtype=float)


def _attribute(result: Result, name: str) -> Any:
    """A result attribute, JSON-decoded if it was stored as JSON text (HDF5); None if absent."""
    value = result.attributes.get(name)
    if isinstance(value, str) and value[:1] in "[{":
        return json.loads(value)
    return value


def steady_forward_speed(study: Any, result: Result) -> float:
    """Mean forward speed (vehicle x) of the centre of mass over the steady window. [m/s]"""
    return float(np.mean(_channel(result, "chassis/velocity_vehicle_m_per_s")[_steady(result), 0]))


def steady_yaw_rate(study: Any, result: Result) -> float:
    """Mean yaw rate (world z, counter-clockwise positive) over the steady window. [rad/s]"""
    return float(np.mean(_channel(result, "chassis/angular_velocity_rad_per_s")[_steady(result), 2]))


def turning_radius(study: Any, result: Result) -> float:
    """Steady turning radius R = V / omega of the centre of mass, positive turning left. [m]

    NaN (unavailable) when |omega| < 1e-6 rad/s (a straight line).
    """
    omega = steady_yaw_rate(study, result)
    if abs(omega) < 1e-6:
        raise MetricUnavailable(f"steady yaw rate {omega:.2e} rad/s is ~0 (straight line)")
    return steady_forward_speed(study, result) / omega


def _rolling_radius_m(study: Any, result: Result) -> float:
    """No-slip rolling radius of the model belt on the sprocket (as in the run summary). [m]

    Read from the result's ``summary`` attribute when present (written by the run's output
    path), else computed from the belt layout (a static solve, about 2 s).
    """
    summary = _attribute(result, "summary") or {}
    if "model_rolling_radius_m" in summary:
        return float(summary["model_rolling_radius_m"])
    layout = layout_track(study.params, study.elements_per_track, study.pretension_N)
    return effective_rolling_radius(study.params, layout)


def _steady_slip(study: Any, result: Result, side: str) -> float:
    """Longitudinal slip of one track over the steady window
    (:func:`~bunker_exudyn.studies.analysis.locomotion.steady_slip`, with the no-slip rolling radius of the
    model belt). Positive: driving slip; negative: skid. Unavailable when |r omega_s| < 1 mm/s. [-]

    Parameters
    ----------
    side : str
        ``"left"`` or ``"right"``. [-]
    """
    for name in ("chassis/velocity_vehicle_m_per_s", "imu/angular_rate_rad_per_s", f"{side}/sprocket_speed_rad_per_s"):
        _channel(result, name)
    slip = steady_slip(result, _steady(result), side, study.params.chassis.track_gauge_m, _rolling_radius_m(study, result))
    if not math.isfinite(slip):
        raise MetricUnavailable(f"{side} sprocket not turning (|r omega| below 1 mm/s)")
    return slip


def lateral_drift(study: Any, result: Result) -> float:
    """Chassis displacement across its initial heading over the run, left positive
    (:func:`~bunker_exudyn.studies.analysis.locomotion.travel`; a side slope's downhill drift). [m]"""
    _channel(result, "chassis/rpy_rad")
    return travel(result)["lateral_drift_m"]


def heading_change(study: Any, result: Result) -> float:
    """Change of the chassis' yaw over the run, counter-clockwise positive (unwrapped). [deg]"""
    _channel(result, "chassis/rpy_rad")
    return travel(result)["heading_change_deg"]


def chassis_height_change(study: Any, result: Result) -> float:
    """Mean chassis height over the steady window less its height at t = 0 (negative: it sank after
    settling; meaningful on level ground). [m]"""
    z = _channel(result, "chassis/position_m")[:, 2]
    return float(np.mean(z[_steady(result)]) - z[0])


def deepest_grouser_tip_sinkage(study: Any, result: Result) -> float:
    """Deepest soil sinkage of a grouser tip of either track over the whole run
    (``element_grouser_sinkage_m``; ``max_sinkage`` is the deepest contact point of any kind). [m]"""
    _track_channels(result, "element_grouser_sinkage_m")
    return deepest_sinkages(result)["deepest_grouser_tip_sinkage_m"]


def drive_power_by_side(study: Any, result: Result) -> Mapping[str, float]:
    """Mean and peak drive power of each sprocket and of both together over the steady window, all
    from the same 10 ms samples of ``energy/drive_power_W`` (the peak of the total is that of the
    summed series, not the sum of the peaks). [W]"""
    power = _channel(result, "energy/drive_power_W")[_steady(result)]
    total = power.sum(axis=1)
    out = {}
    for label, series in (("right", power[:, 0]), ("left", power[:, 1]), ("total", total)):
        out[f"mean_{label}_W"] = float(np.mean(series))
        out[f"peak_{label}_W"] = float(series[np.argmax(np.abs(series))])
    return out


def _energy(study: Any, result: Result) -> dict:
    """:func:`bunker_exudyn.simulation.energy.energy_summary` of the steady window."""
    if "energy/drive_work_J" not in result.channels:
        raise MetricUnavailable("the result has no energy account (compiled force path only)")
    weight = float(_attribute(result, "total_mass_kg")) * study.params.environment.gravity_m_per_s2
    return energy_summary(result.channels, _steady(result), weight)


def energy_per_metre(study: Any, result: Result) -> float:
    """Drive work of both sprockets per metre driven, steady window. [J/m]"""
    return float(_energy(study, result)["energy_per_metre_J_per_m"])


def cost_of_transport(study: Any, result: Result) -> float:
    """Drive work / (weight x distance), steady window (the motion-resistance coefficient). [-]"""
    return float(_energy(study, result)["cost_of_transport"])


def mean_drive_power(study: Any, result: Result) -> float:
    """Mean drive power of both sprockets together, steady window. [W]"""
    return float(_energy(study, result)["mean_drive_power_W"]["total"])


def peak_drive_power(study: Any, result: Result) -> float:
    """Largest |drive power| of both sprockets together over the steady window, on the basis of
    ``mean_drive_power`` (the summed series; until issue 35 the larger sprocket's alone, which
    could lie below the mean of both). [W]"""
    return abs(drive_power_by_side(study, result)["peak_total_W"])


def slip_left(study: Any, result: Result) -> float:
    """Slip of the left track, see :func:`_steady_slip`. [-]"""
    return _steady_slip(study, result, "left")


def slip_right(study: Any, result: Result) -> float:
    """Slip of the right track, see :func:`_steady_slip`. [-]"""
    return _steady_slip(study, result, "right")


def _track_channels(result: Result, name: str) -> list[np.ndarray]:
    """``track_left/NAME`` and ``track_right/NAME`` (both required). [unit of the channel]"""
    return [_channel(result, f"track_{side}/{name}") for side in TRACK_SIDES]


def peak_ground_pressure(study: Any, result: Result) -> float:
    """Largest contact-point ground pressure under either track over the whole run. [Pa]"""
    return float(max(np.nanmax(p, initial=0.0) for p in _track_channels(result, "point_pressure_Pa")))


def mean_ground_pressure(study: Any, result: Result) -> float:
    """Mean ground pressure over the loaded contact area, averaged over the steady window. [Pa]

    Per sample: sum(p A) / sum(A) over the contact points of both tracks with p > 0 (areas from
    the result attribute ``contact_point_area_m2``; equal areas if it is missing), then the mean
    over the samples of the steady window.
    """
    mask = _steady(result)
    areas = _attribute(result, "contact_point_area_m2") or {}
    force = np.zeros(np.count_nonzero(mask))
    area = np.zeros_like(force)
    for side, pressure in zip(TRACK_SIDES, _track_channels(result, "point_pressure_Pa")):
        p = np.nan_to_num(pressure[mask])  # (samples, elements, points); NaN = no such point
        a = np.ones(p.shape[1:])
        if side in areas:
            a = np.zeros(p.shape[1:])
            for i, element in enumerate(areas[side]):
                a[i, :len(element)] = element
        loaded = p > 0.0
        force += np.sum(np.where(loaded, p * a, 0.0), axis=(1, 2))
        area += np.sum(np.where(loaded, a, 0.0), axis=(1, 2))
    if not np.any(area > 0.0):
        raise MetricUnavailable("no loaded contact point in the steady window")
    return float(np.mean(force[area > 0.0] / area[area > 0.0]))


def max_sinkage(study: Any, result: Result) -> float:
    """Deepest soil sinkage of any belt element of either track over the whole run (0 on rigid floors). [m]"""
    return float(max(np.nanmax(z, initial=0.0) for z in _track_channels(result, "element_soil_sinkage_m")))


def permanent_rut(study: Any, result: Result) -> Mapping[str, float]:
    """The ground's memory of a run on a soil with memory (:class:`~bunker_exudyn.studies.analysis.compaction.GroundMemory`):
    deepest and mean permanent rut over the loaded nodes, most passes, the area passed once and at
    least twice; MetricUnavailable on an elastic soil. [m], [-], [m^2]"""
    ground = GroundMemory.of(result)
    if ground is None:
        raise MetricUnavailable("the run kept no ground memory (elastic soil: no permanent rut)")
    return ground.metrics()


def imu_peak_acceleration(study: Any, result: Result) -> float:
    """Largest magnitude of the IMU's acceleration (specific force plus gravity) over the run. [m/s^2]

    a = f + R^T g with f the recorded specific force (vehicle frame) and R^T g = -g (-sin p,
    cos p sin r, cos p cos r) the gravity in the vehicle frame from roll r and pitch p; 0 at rest.
    """
    f = _channel(result, "imu/specific_force_m_per_s2")
    rpy = _channel(result, "chassis/rpy_rad")
    roll, pitch = rpy[:, 0], rpy[:, 1]
    g = study.params.environment.gravity_m_per_s2
    gravity = -g * np.stack([-np.sin(pitch), np.cos(pitch) * np.sin(roll), np.cos(pitch) * np.cos(roll)], axis=1)
    return float(np.max(np.linalg.norm(f + gravity, axis=1)))


def sprocket_energy(study: Any, result: Result) -> float:
    """Energy drawn at both sprockets, sum over sides of int T omega dt over the run. [J]

    Uses the recorded chain torque on each sprocket ``{left,right}/sprocket_torque_N_m`` and the
    sprocket speed relative to the chassis (trapezoidal rule over the 10 ms samples); a result
    written before the torque was recorded gives NaN with a note.
    """
    t = _channel(result, "time_s")
    power = sum(_channel(result, f"{side}/sprocket_torque_N_m") * _channel(result, f"{side}/sprocket_speed_rad_per_s")
                for side in TRACK_SIDES)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def compaction(study: Any, result: Result, **options: Any) -> Mapping[str, float]:
    """Soil-compaction metrics of ``bunker_exudyn.studies.analysis.compaction.compaction_metrics``. [units of its keys]"""
    return compaction_metrics(result, **options)


def _compaction_metric() -> Metric | None:
    """The ``compaction`` metric if the compaction module is installed, else None."""
    try:
        from bunker_exudyn.studies.analysis.compaction import compaction_metrics
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.startswith("bunker_exudyn.studies.analysis.compaction"):
            return None
        raise
    names = tuple(inspect.signature(compaction_metrics).parameters)[1:]
    accepts_any = any(p.kind is p.VAR_KEYWORD for p in inspect.signature(compaction_metrics).parameters.values())
    return Metric("compaction", "", compaction, "soil compaction assessment (dict of values)",
                  None if accepts_any else names)


#: The metrics of the drive's energy: at the default Newton tolerance their steady values carry
#: Newton's error (straight driving: 7.7 % more drive power at h = 2 ms than at 1 ms; docs/energy.md).
ENERGY_METRICS = frozenset({"sprocket_energy", "energy_per_metre", "cost_of_transport", "mean_drive_power",
                            "peak_drive_power"})

#: The Newton tolerance at which the energy metrics do not depend on the step (1.5 %, docs/energy.md). [-]
ENERGY_NEWTON_TOLERANCE = 1e-6


def energy_accuracy_warning(metric_names: Sequence[str], base: Mapping[str, Any],
                            points: Sequence[Mapping[str, Any]]) -> str | None:
    """One line if energy metrics are asked for while some point runs with a looser Newton
    tolerance than :data:`ENERGY_NEWTON_TOLERANCE` (each point's solver settings as its study gets
    them, :meth:`RunOptions.solver` of the base with the point's options); None otherwise."""
    asked = sorted(ENERGY_METRICS.intersection(metric_names))
    if not asked:
        return None
    loose = sum(RunOptions.from_mapping({**base, **point}).solver().newton_relative_tolerance > ENERGY_NEWTON_TOLERANCE
                for point in points)
    if not loose:
        return None
    return (f"warning: {loose} of {len(points)} points compute {', '.join(asked)} at a Newton tolerance above "
            f"{ENERGY_NEWTON_TOLERANCE:g}; their drive power depends on the step by up to about 8 % there: set "
            f"newton_tolerance = {ENERGY_NEWTON_TOLERANCE:g} in [base] (docs/energy.md)")


def default_metrics() -> MetricRegistry:
    """A new registry of the built-in metrics (plus ``compaction`` when available)."""
    registry = MetricRegistry([
        Metric("steady_forward_speed", "m_per_s", steady_forward_speed, "mean forward speed, steady window"),
        Metric("steady_yaw_rate", "rad_per_s", steady_yaw_rate, "mean yaw rate, steady window"),
        Metric("turning_radius", "m", turning_radius, "V / omega, steady window"),
        Metric("slip_left", "", slip_left, "left track slip 1 - v_track / (r omega_s), steady window"),
        Metric("slip_right", "", slip_right, "right track slip 1 - v_track / (r omega_s), steady window"),
        Metric("peak_ground_pressure", "Pa", peak_ground_pressure, "largest contact-point pressure, whole run"),
        Metric("mean_ground_pressure", "Pa", mean_ground_pressure, "load / loaded area, steady window"),
        Metric("max_sinkage", "m", max_sinkage, "deepest contact-point soil sinkage (grouser tips included), whole run"),
        Metric("permanent_rut", "", permanent_rut, "soil with memory: permanent rut, passes (dict of values)"),
        Metric("sprocket_energy", "J", sprocket_energy, "int T omega dt at both sprockets"),
        Metric("energy_per_metre", "J_per_m", energy_per_metre, "drive work per metre, steady window"),
        Metric("cost_of_transport", "", cost_of_transport, "drive work / (weight x distance), steady window"),
        Metric("mean_drive_power", "W", mean_drive_power, "mean drive power, both sprockets, steady window"),
        Metric("peak_drive_power", "W", peak_drive_power, "largest |drive power| of both sprockets together, steady window"),
        Metric("imu_peak_acceleration", "m_per_s2", imu_peak_acceleration, "largest |a| at the IMU, whole run"),
        Metric("drive_power_by_side", "", drive_power_by_side,
               "mean and peak drive power of each sprocket and of both, steady window (dict of values)"),
        Metric("lateral_drift", "m", lateral_drift, "displacement across the initial heading, left positive, whole run"),
        Metric("heading_change", "deg", heading_change, "yaw change over the run"),
        Metric("chassis_height_change", "m", chassis_height_change, "chassis height, steady window less t = 0"),
        Metric("deepest_grouser_tip_sinkage", "m", deepest_grouser_tip_sinkage,
               "deepest grouser-tip soil sinkage, whole run"),
    ])
    plugin = _compaction_metric()
    if plugin is not None:
        registry.register(plugin)
    return registry


def evaluate_metrics(metrics: Sequence[Metric], study: Any, result: Result,
                     options: Mapping[str, Mapping[str, Any]] | None = None
                     ) -> tuple[dict[str, float], dict[str, str]]:
    """Compute ``metrics`` of one run; a metric that fails gives NaN and a note.

    Returns
    -------
    values : dict
        Column -> value (NaN where unavailable). [units of the columns]
    notes : dict
        Metric name -> why it is NaN. [-]
    """
    values: dict[str, float] = {}
    notes: dict[str, str] = {}
    for metric in metrics:
        try:
            out = metric.function(study, result, **dict((options or {}).get(metric.name, {})))
        except MetricUnavailable as exc:
            values[metric.column], notes[metric.name] = math.nan, f"unavailable: {exc}"
            continue
        except Exception as exc:  # a metric's bug must not lose the run
            values[metric.column], notes[metric.name] = math.nan, f"error: {one_line(exc)}"
            continue
        if isinstance(out, Mapping):
            values.update({f"{metric.column}.{key}": float(value) for key, value in out.items()})
        else:
            values[metric.column] = float(out)
    return values, notes

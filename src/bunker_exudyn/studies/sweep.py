"""Design studies: parameter sweeps of independent runs, their metrics, and a sensitivity ranking.

A sweep specification (TOML) names a base study, what varies, how it is sampled and which
metrics are extracted from every run. Each point is one independent run (its own Exudyn system,
its own ``DIR/points/NNNN/result.h5`` written by the normal ``bunker-exudyn run`` output path),
executed through a :class:`concurrent.futures.Executor`: local worker processes by default, a
Dask distributed cluster when a scheduler address is given. An append-only ledger
(``DIR/ledger.jsonl``) makes an interrupted sweep resume with the same command.

Specification (``schema_version = 1``)
--------------------------------------
::

    schema_version = 1
    description = "grouser height against soil stiffness"     # optional
    metrics = ["steady_yaw_rate", "slip_left", "slip_right"]   # names of the metric registry

    [base]                     # the study and its overrides, names as in `bunker-exudyn run`
    study = "step-steer"       # rest | straight | step-steer | pivot-turn
    duration = 3.0             # [s]; also: elements, settle_s, step_s, terrain, params, inputs,
    terrain = "sandy_loam_paper"  #   v_m_per_s, omega_rad_per_s, sprocket_speed_rad_per_s,
                               #   x_m, y_m, yaw_deg, max_wall_s (per point), and the Study field
                               #   pretension_N (belt pretension) [N]

    [sampling]                 # optional; default method "grid"
    method = "grid"            # grid | zip | latin-hypercube | sobol
    samples = 16               # latin-hypercube, sobol only (sobol: a power of 2)
    seed = 1                   # latin-hypercube, sobol (default 0): same seed, same points

    [[vary]]                   # one table per varied quantity
    path = "belt.grouser_height_m"     # what varies, see below
    values = [0.010, 0.0125, 0.015]    # either a list of values ...

    [[vary]]
    path = "soil.k_phi_N_per_m_n2"
    range = [0.5e6, 1.5e6]     # ... or a range [lo, hi]
    count = 3                  # grid / zip: number of levels over the range, ends included
    scale = "linear"           # optional: linear | log (levels or samples evenly in log)

    [metric_options.compaction]   # optional keyword arguments of a metric (if it takes any)
    xi = 5

``path`` is one of

* a dotted path into the vehicle parameter set (``bunker_exudyn.params.vehicle``), e.g.
  ``belt.grouser_height_m``, ``suspension.road_arm_spring.damping_N_s_per_m``,
  ``chassis.mass_kg``; one component of a list value with ``[i]``, e.g.
  ``chassis.centre_of_mass_m[0]`` (authors' frame, x forward);
* ``soil.<field>``: a numeric field of the terrain's soil (:class:`Soil`, e.g.
  ``soil.k_phi_N_per_m_n2``, ``soil.cohesion_Pa``); on a gridded terrain every soil of it;
* a study option of ``[base]`` (``terrain``, ``elements``, ``duration``, ``v_m_per_s``, ...,
  ``pretension_N``); text options (``terrain``, ``params``, ``inputs``) take ``values`` only.

Integer quantities (``elements``, ``belt.grouser_count``) are rounded: grid levels to the
nearest integer, Latin-hypercube and Sobol samples uniformly over the integers lo..hi. A
``values`` list in a Latin-hypercube or Sobol sweep is sampled as a category (each value an equal
share of [0, 1)). ``grid`` is the full factorial product (the first ``[[vary]]`` varies slowest);
``zip`` pairs the i-th levels of all entries (equal counts). Relative file names (``params``,
``inputs``, a terrain file) are relative to the specification file. Every problem is a one-line
:class:`SweepError` naming the file, the field and what is allowed.

Metrics
-------
:func:`default_metrics` returns a :class:`MetricRegistry`; each :class:`Metric` is a small
function ``f(study, result, **options) -> float | dict[str, float]`` with a unit, computed in the
worker right after its run (for completed runs only; a diverged or failed point has no metrics).
A metric that cannot be computed from a run returns NaN with the reason in the record
(:class:`MetricUnavailable`). A dict-valued metric gives one column per key
(``name.key``). Other modules plug in by :meth:`MetricRegistry.register`; the soil-compaction
module (``bunker_exudyn.studies.compaction.compaction_metrics``) is registered as
``compaction`` when it is installed.

Outputs of ``DIR``
------------------
``spec.toml`` (copy of the specification), ``ledger.jsonl`` (append-only: a header with the
specification hash, then one ``running`` record per dispatched point and one ``finished`` record
per finished point: parameters, metrics, status ``completed`` / ``diverged at t = ... s: ...`` /
``error: ...``, wall time), ``points/NNNN/`` (``result.h5``, ``summary.json``, plots),
``sweep.csv`` and ``sweep.jsonl`` (one row per point, ``pandas.read_csv`` /
``pandas.read_json(lines=True)``), and, once every point has finished,
``metrics_vs_parameters.png``, ``sensitivity.csv`` and ``sensitivity.png``; ``settled/``
holds the settled states the points share (points with the same vehicle, elements, terrain,
pose and settling settle once; see :mod:`bunker_exudyn.simulation.settling`).

Sensitivity ranking: Spearman rank correlation rho between each numeric varied quantity and each
metric over the completed points (monotone, scale-free, robust to outliers; >= 3 points needed,
NaN otherwise); within each metric the quantities are ranked by |rho|. Text quantities
(terrain names) have no order and are not ranked. For a full grid of independent quantities
rho measures each main effect; it does not see interactions.

Resuming: a point whose last ledger record is ``finished`` is not rerun; any other (running when
the sweep stopped, or never dispatched) is. Point folders are written to a temporary folder and
moved into place, tables through a temporary file and ``os.replace``, ledger lines with one
``write`` plus ``fsync`` (a torn last line from a power cut is dropped on reading). A resume with
a changed specification is refused unless ``restart=True`` (``--restart``), which discards the
previous results.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime
import difflib
import hashlib
import inspect
import itertools
import json
import math
import multiprocessing
import os
import re
import shutil
import socket
import time
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any, get_type_hints

import numpy as np

from bunker_exudyn.simulation.energy import energy_summary
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.simulation.options import DEFAULT_INDOOR_SOIL, RUN_OPTION_FIELDS, OptionField, RunOptions, is_number
from bunker_exudyn.params.vehicle import ParameterError, VehicleParameters, load_vehicle
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.params.soils import Soil, SoilError
from bunker_exudyn.params.terrain import TerrainError, load_terrain
from bunker_exudyn.schema import InputError, is_bare_name, one_line, suggestion

if TYPE_CHECKING:  # h5py is imported only where results are read
    from bunker_exudyn.io.results import Result

SCHEMA_VERSION = 1
METHODS = ("grid", "zip", "latin-hypercube", "sobol")
SCALES = ("linear", "log")
#: Largest number of points a specification may generate (guards against a typo in a count).
MAX_POINTS = 100_000
LEDGER_NAME = "ledger.jsonl"
POINTS_DIR = "points"


class SweepError(InputError):
    """Invalid sweep specification or sweep folder (one line naming file, field and what is allowed)."""


class MetricUnavailable(ValueError):
    """A metric cannot be computed from this run (the message says why); recorded as NaN."""


# ============================================================================================
# metrics
# ============================================================================================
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
    from bunker_exudyn.studies.registry import steady_window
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
    from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
    layout = layout_track(study.params, study.elements_per_track, study.pretension_N)
    return effective_rolling_radius(study.params, layout)


def track_slip(study: Any, result: Result, side: str) -> float:
    """Longitudinal slip i = 1 - v_track / (r omega_s) of one track over the steady window. [-]

    ``omega_s`` is the measured sprocket speed relative to the chassis, ``r`` the no-slip rolling
    radius of the model belt on the sprocket, ``v_track = v_x - omega_z y`` the ground speed of the
    track's centre line (y = +-gauge/2, left positive; v_x and omega_z in the vehicle frame, the
    centre of mass taken on the centre plane). Both speeds are averaged before the ratio.
    Positive: driving slip; negative: skid. Unavailable when |r omega_s| < 1 mm/s.

    Parameters
    ----------
    side : str
        ``"left"`` or ``"right"``. [-]
    """
    mask = _steady(result)
    y_track = (0.5 if side == "left" else -0.5) * study.params.chassis.track_gauge_m
    v_x = _channel(result, "chassis/velocity_vehicle_m_per_s")[mask, 0]
    omega_z = _channel(result, "imu/angular_rate_rad_per_s")[mask, 2]
    theoretical = _rolling_radius_m(study, result) * float(np.mean(_channel(result, f"{side}/sprocket_speed_rad_per_s")[mask]))
    if abs(theoretical) < 1e-3:
        raise MetricUnavailable(f"{side} sprocket not turning (r omega = {theoretical:.1e} m/s)")
    return 1.0 - float(np.mean(v_x - omega_z * y_track)) / theoretical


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
    return float(sum(_energy(study, result)["mean_drive_power_W"]))


def peak_drive_power(study: Any, result: Result) -> float:
    """Largest |drive power| of either sprocket over the steady window. [W]"""
    return float(max(_energy(study, result)["peak_drive_power_W"]))


def slip_left(study: Any, result: Result) -> float:
    """Slip of the left track, see :func:`track_slip`. [-]"""
    return track_slip(study, result, "left")


def slip_right(study: Any, result: Result) -> float:
    """Slip of the right track, see :func:`track_slip`. [-]"""
    return track_slip(study, result, "right")


def _track_channels(result: Result, name: str) -> list[np.ndarray]:
    """``track_left/NAME`` and ``track_right/NAME`` (both required). [unit of the channel]"""
    return [_channel(result, f"track_{side}/{name}") for side in ("left", "right")]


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
    for side, pressure in zip(("left", "right"), _track_channels(result, "point_pressure_Pa")):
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
                for side in ("left", "right"))
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def compaction(study: Any, result: Result, **options: Any) -> Mapping[str, float]:
    """Soil-compaction metrics of ``bunker_exudyn.studies.compaction.compaction_metrics``. [units of its keys]"""
    from bunker_exudyn.studies.compaction import compaction_metrics
    return compaction_metrics(result, **options)


def _compaction_metric() -> Metric | None:
    """The ``compaction`` metric if the compaction module is installed, else None."""
    try:
        from bunker_exudyn.studies.compaction import compaction_metrics
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.startswith("bunker_exudyn.studies.compaction"):
            return None
        raise
    names = tuple(inspect.signature(compaction_metrics).parameters)[1:]
    accepts_any = any(p.kind is p.VAR_KEYWORD for p in inspect.signature(compaction_metrics).parameters.values())
    return Metric("compaction", "", compaction, "soil compaction assessment (dict of values)",
                  None if accepts_any else names)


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
        Metric("max_sinkage", "m", max_sinkage, "deepest element soil sinkage, whole run"),
        Metric("sprocket_energy", "J", sprocket_energy, "int T omega dt at both sprockets"),
        Metric("energy_per_metre", "J_per_m", energy_per_metre, "drive work per metre, steady window"),
        Metric("cost_of_transport", "", cost_of_transport, "drive work / (weight x distance), steady window"),
        Metric("mean_drive_power", "W", mean_drive_power, "mean drive power, both sprockets, steady window"),
        Metric("peak_drive_power", "W", peak_drive_power, "largest |drive power| of a sprocket, steady window"),
        Metric("imu_peak_acceleration", "m_per_s2", imu_peak_acceleration, "largest |a| at the IMU, whole run"),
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


# ============================================================================================
# specification
# ============================================================================================
#: Study options of ``[base]`` and ``[[vary]]``: the run options of ``bunker-exudyn run`` (their one
#: declaration, :data:`~bunker_exudyn.simulation.options.RUN_OPTION_FIELDS`), plus the sweep's own
#: max_wall_s and the Study field pretension_N.
STUDY_OPTIONS: Mapping[str, OptionField] = {
    **{name: RUN_OPTION_FIELDS[name] for name in (
        "duration", "elements", "settle_s", "step_s", "v_m_per_s", "omega_rad_per_s", "sprocket_speed_rad_per_s",
        "x_m", "y_m", "yaw_deg", "terrain", "params", "inputs")},
    "max_wall_s": OptionField("float", 0.0, lo_open=True, unit="s"),
    "pretension_N": OptionField("float", 0.0, lo_open=True, unit="N"),
}
_TOP_KEYS = ("schema_version", "description", "metrics", "base", "sampling", "vary", "metric_options")
_SAMPLING_KEYS = ("method", "samples", "seed")
_VARY_KEYS = ("path", "values", "range", "count", "scale")
_INDEXED = re.compile(r"^(?P<path>[A-Za-z0-9_.]+)\[(?P<index>\d+)\]$")
_SOIL_FIELDS = tuple(f.name for f in dataclasses.fields(Soil) if get_type_hints(Soil)[f.name] is float)


def _fail(file: str, field: str, message: str) -> SweepError:
    return SweepError(f"{file}: {field}: {message}".replace("\n", " "))


def _check_keys(table: Mapping[str, Any], allowed: Sequence[str], file: str, where: str) -> None:
    for key in table:
        if key not in allowed:
            raise _fail(file, f"{where}{key}", "unknown key" + suggestion(key, allowed))


def check_option(name: str, value: Any) -> Any:
    """Validate a study option's value as ``bunker-exudyn run`` would; ValueError says what is allowed.

    Parameters
    ----------
    name : str
        Option name (a key of :data:`STUDY_OPTIONS`). [-]
    value : Any
        Value. [unit of the option]

    Returns
    -------
    Any
        The value (int for integer options, float for numeric ones). [unit of the option]
    """
    return STUDY_OPTIONS[name].check(value)


def vehicle_parameter_paths(params: VehicleParameters) -> dict[str, bool]:
    """Every numeric parameter path of a parameter set (list components as ``path[i]``).

    Returns
    -------
    dict
        Dotted path -> True for an integer parameter. [-]
    """
    out: dict[str, bool] = {}

    def walk(obj: Any, prefix: str) -> None:
        hints = get_type_hints(type(obj))
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            elif isinstance(value, tuple):
                out.update({f"{prefix}{f.name}[{i}]": False for i in range(len(value))})
            elif is_number(value):
                out[prefix + f.name] = hints[f.name] is int

    walk(params, "")
    return out


def apply_vehicle_overrides(params: VehicleParameters, overrides: Mapping[str, Any]) -> VehicleParameters:
    """Parameter set with dotted-path overrides (``path[i]`` replaces one list component).

    Raises
    ------
    ParameterError
        Unknown path or a value outside the parameter's range (one line).
    """
    for path, value in overrides.items():
        match = _INDEXED.match(path)
        if match is None:
            params = params.replace_values({path: value})
            continue
        current = params
        for part in match["path"].split("."):
            current = getattr(current, part, None)
        index = int(match["index"])
        if not isinstance(current, tuple) or index >= len(current):
            raise ParameterError(f"override '{path}': not a component of a list parameter")
        components = list(current)
        components[index] = value
        params = params.replace_values({match["path"]: components})
    return params


def apply_soil_overrides(terrain: Any, overrides: Mapping[str, float]) -> Any:
    """Terrain whose soil (every soil of a gridded terrain) has the given field values.

    Parameters
    ----------
    terrain : terrain object
        A terrain of :mod:`bunker_exudyn.params.terrain`.
    overrides : Mapping
        Soil field -> value, e.g. ``{"k_phi_N_per_m_n2": 1e6}``. [units of the fields]

    Raises
    ------
    SoilError
        A value outside the soil's allowed range (one line).
    """
    if not overrides:
        return terrain

    def vary(soil: Soil) -> Soil:
        return dataclasses.replace(soil, **overrides)

    if hasattr(terrain, "soils"):
        return dataclasses.replace(terrain, soils=tuple(vary(s) for s in terrain.soils),
                                   default_soil=vary(terrain.default_soil))
    return dataclasses.replace(terrain, soil=vary(terrain.soil))


@dataclasses.dataclass(frozen=True)
class Variable:
    """One varied quantity of a sweep.

    Attributes
    ----------
    path : str
        Study option, ``soil.<field>`` or vehicle parameter path. [-]
    target : str
        ``"option"``, ``"soil"`` or ``"vehicle"``. [-]
    values : tuple or None
        Explicit values. [unit of the quantity]
    bounds : tuple of float or None
        Range (lo, hi). [unit of the quantity]
    count : int or None
        Grid / zip levels over the range. [-]
    scale : str
        ``"linear"`` or ``"log"``. [-]
    integer : bool
        Integer quantity (levels and samples rounded). [-]
    """

    path: str
    target: str
    values: tuple | None = None
    bounds: tuple[float, float] | None = None
    count: int | None = None
    scale: str = "linear"
    integer: bool = False

    def levels(self) -> tuple:
        """Values of a grid or zip sweep. [unit of the quantity]"""
        if self.values is not None:
            return self.values
        lo, hi = self.bounds
        x = np.geomspace(lo, hi, self.count) if self.scale == "log" else np.linspace(lo, hi, self.count)
        return tuple(int(v) for v in np.round(x)) if self.integer else tuple(float(v) for v in x)

    def at(self, u: np.ndarray) -> list:
        """Values at unit-cube coordinates ``u`` in [0, 1) (Latin hypercube, Sobol). [unit of the quantity]"""
        u = np.asarray(u, dtype=float)
        if self.values is not None:
            k = len(self.values)
            return [self.values[i] for i in np.minimum((u * k).astype(int), k - 1)]
        lo, hi = self.bounds
        if self.integer:  # uniform over the integers lo..hi
            return [int(v) for v in np.minimum(np.floor(lo + u * (hi - lo + 1)), hi)]
        if self.scale == "log":
            return [float(v) for v in np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))]
        return [float(v) for v in lo + u * (hi - lo)]


def unit_samples(method: str, dimensions: int, samples: int, seed: int) -> np.ndarray:
    """Points in the unit cube [0, 1)^d from ``scipy.stats.qmc``.

    Parameters
    ----------
    method : str
        ``"latin-hypercube"`` (one sample in each of ``samples`` equal strata of every
        dimension) or ``"sobol"`` (scrambled, ``samples`` a power of 2). [-]
    dimensions, samples, seed : int
        Dimension d, number of points, seed of the scrambling / permutations. [-]

    Returns
    -------
    ndarray
        (samples, dimensions). [-]
    """
    from scipy.stats import qmc
    engine_type = qmc.LatinHypercube if method == "latin-hypercube" else qmc.Sobol
    try:  # SciPy >= 1.15 names the seed `rng`
        engine = engine_type(d=dimensions, rng=seed)
    except TypeError:
        engine = engine_type(d=dimensions, seed=seed)
    if method == "sobol":
        return engine.random_base2(int(round(math.log2(samples))))
    return engine.random(samples)


def sample_points(variables: Sequence[Variable], method: str, samples: int | None = None,
                  seed: int = 0) -> list[dict[str, Any]]:
    """The points of a sweep: one dict path -> value each (see the module docstring).

    Parameters
    ----------
    variables : sequence of Variable
    method : str
        One of :data:`METHODS`. [-]
    samples : int or None
        Number of points for latin-hypercube and sobol. [-]
    seed : int
        Seed for latin-hypercube and sobol. [-]
    """
    paths = [v.path for v in variables]
    if method == "grid":
        rows = itertools.product(*(v.levels() for v in variables))
    elif method == "zip":
        rows = zip(*(v.levels() for v in variables))
    else:
        u = unit_samples(method, len(variables), samples, seed)
        rows = zip(*(v.at(u[:, j]) for j, v in enumerate(variables)))
    return [dict(zip(paths, row)) for row in rows]


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification and its points.

    Attributes
    ----------
    file : str
        Specification file. [-]
    text : str
        Its content (copied to the sweep folder). [-]
    base : dict
        Study name (key ``study``) and options, file names resolved. [units of the options]
    variables : tuple of Variable
    method : str
    samples : int or None
    seed : int
    metrics : tuple of Metric
    metric_options : dict
        Metric name -> keyword options. [-]
    points : tuple of dict
        Path -> value of every point. [units of the quantities]
    sha256 : str
        Hash of everything that determines the results (base, points, metrics, input files). [-]
    """

    file: str
    text: str
    base: Mapping[str, Any]
    variables: tuple[Variable, ...]
    method: str
    samples: int | None
    seed: int
    metrics: tuple[Metric, ...]
    metric_options: Mapping[str, Mapping[str, Any]]
    points: tuple[Mapping[str, Any], ...]
    sha256: str


class _Context:
    """What the validation of one specification needs: file name, folder, base study and its data."""

    def __init__(self, file: str, folder: Path) -> None:
        self.file, self.folder = file, folder
        self.params: VehicleParameters | None = None
        self.terrain: Any = None
        self.parameter_paths: dict[str, bool] = {}

    def resolve(self, name: str, value: str) -> str:
        """File-name options relative to the specification folder (bare terrain names kept)."""
        if STUDY_OPTIONS[name].kind == "path" or (STUDY_OPTIONS[name].kind == "terrain" and not is_bare_name(value)):
            return str((self.folder / value).resolve())
        return value

    def check_value(self, var: Variable, value: Any, field: str) -> None:
        """Refuse a value the run would refuse (one line naming the field)."""
        try:
            if var.target == "vehicle":
                apply_vehicle_overrides(self.params, {var.path: value})
            elif var.target == "soil":
                apply_soil_overrides(self.terrain, {var.path[len("soil."):]: value})
            else:
                check_option(var.path, value)
                _load_option_file(var.path, value)
        except (ValueError, ParameterError, SoilError, TerrainError, InputError) as exc:
            raise _fail(self.file, field, f"value {value!r}: {one_line(exc)}") from None


def _load_option_file(name: str, value: Any) -> None:
    """Load the file or terrain a text option names (raises the loader's one-line error)."""
    if name == "terrain":
        load_terrain(value)
    elif name == "params":
        load_vehicle(value)
    elif name == "inputs":
        SprocketSpeedProfile.load(value)


def _parse_base(table: Any, ctx: _Context) -> dict[str, Any]:
    from bunker_exudyn.studies.registry import STUDY_NAMES
    if not isinstance(table, Mapping):
        raise _fail(ctx.file, "base", "must be a table [base] with study = ... and its options")
    _check_keys(table, ("study",) + tuple(STUDY_OPTIONS), ctx.file, "[base] ")
    if table.get("study") not in STUDY_NAMES:
        raise _fail(ctx.file, "[base] study", f"must be one of {', '.join(STUDY_NAMES)} (got {table.get('study')!r})")
    base: dict[str, Any] = {"study": table["study"]}
    for name, value in table.items():
        if name == "study":
            continue
        try:
            base[name] = check_option(name, value)
            if isinstance(value, str):
                base[name] = ctx.resolve(name, value)
                _load_option_file(name, base[name])
        except (ValueError, ParameterError, SoilError, TerrainError, InputError) as exc:
            raise _fail(ctx.file, f"[base] {name}", one_line(exc)) from None
    ctx.params = load_vehicle(base.get("params"))
    ctx.terrain = load_terrain(base.get("terrain") or DEFAULT_INDOOR_SOIL)
    ctx.parameter_paths = vehicle_parameter_paths(ctx.params)
    return base


def _classify(path: Any, ctx: _Context, field: str) -> tuple[str, bool, bool]:
    """(target, integer, numeric) of a vary path, or a SweepError with a suggestion."""
    if not isinstance(path, str) or not path:
        raise _fail(ctx.file, field, f"must be a string: a parameter path, soil.<field> or a study option (got {path!r})")
    if path in STUDY_OPTIONS:
        kind = STUDY_OPTIONS[path].kind
        return "option", kind == "int", kind in ("int", "float")
    if path.startswith("soil.") and path[5:] in _SOIL_FIELDS:
        return "soil", False, True
    if path in ctx.parameter_paths:
        return "vehicle", ctx.parameter_paths[path], True
    if f"{path}[0]" in ctx.parameter_paths:
        raise _fail(ctx.file, field, f"'{path}' is a list; vary one component, e.g. '{path}[0]'")
    allowed = list(STUDY_OPTIONS) + [f"soil.{f}" for f in _SOIL_FIELDS] + list(ctx.parameter_paths)
    close = difflib.get_close_matches(path, allowed, n=1, cutoff=0.6)
    hint = (f"did you mean '{close[0]}'?" if close else
            "allowed: a vehicle parameter path such as 'belt.grouser_height_m', soil.<field> "
            f"({', '.join(_SOIL_FIELDS)}) or a study option ({', '.join(STUDY_OPTIONS)})")
    raise _fail(ctx.file, field, f"unknown path '{path}' ({hint})")


def _parse_values(raw: Any, integer: bool, numeric: bool, field: str, ctx: _Context) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise _fail(ctx.file, field, f"must be a non-empty list (got {raw!r})")
    for value in raw:
        ok = (is_number(value) and (not integer or isinstance(value, int))) if numeric else isinstance(value, str)
        if not ok:
            what = "integers" if integer else "finite numbers" if numeric else "strings"
            raise _fail(ctx.file, field, f"must be a list of {what} (got {value!r})")
    if len(set(raw)) != len(raw):
        raise _fail(ctx.file, field, f"has repeated values {raw!r}")
    return tuple(raw)


def _parse_range(raw: Any, scale: str, integer: bool, field: str, ctx: _Context) -> tuple[float, float]:
    if not (isinstance(raw, list) and len(raw) == 2 and all(is_number(v) for v in raw) and raw[0] < raw[1]):
        raise _fail(ctx.file, field, f"must be [lo, hi] of two finite numbers with lo < hi (got {raw!r})")
    if integer and not all(isinstance(v, int) for v in raw):
        raise _fail(ctx.file, field, f"must be [lo, hi] of integers for an integer quantity (got {raw!r})")
    if scale == "log" and raw[0] <= 0.0:
        raise _fail(ctx.file, field, f"must have lo > 0 with scale = \"log\" (got {raw!r})")
    return raw[0], raw[1]


def _parse_variable(entry: Any, number: int, method: str, ctx: _Context) -> Variable:
    where = f"[[vary]] #{number} "
    if not isinstance(entry, Mapping):
        raise _fail(ctx.file, where.strip(), "must be a table with path = ... and values or range")
    _check_keys(entry, _VARY_KEYS, ctx.file, where)
    target, integer, numeric = _classify(entry.get("path"), ctx, where + "path")
    path = entry["path"]
    scale = entry.get("scale", "linear")
    if scale not in SCALES:
        raise _fail(ctx.file, where + "scale", f"must be one of {', '.join(SCALES)} (got {scale!r})")
    if ("values" in entry) == ("range" in entry):
        raise _fail(ctx.file, where.strip(), "give exactly one of 'values' or 'range'")
    qmc = method in ("latin-hypercube", "sobol")
    if "values" in entry:
        for key in ("count", "scale"):
            if key in entry:
                raise _fail(ctx.file, where + key, "goes with 'range', not with 'values'")
        values = _parse_values(entry["values"], integer, numeric, where + "values", ctx)
        if not numeric:  # file names relative to the specification
            values = tuple(ctx.resolve(path, v) for v in values)
        var = Variable(path, target, values=values, integer=integer)
        candidates = var.values
    else:
        if not numeric:
            raise _fail(ctx.file, where + "range", f"'{path}' is text; give values = [...]")
        bounds = _parse_range(entry["range"], scale, integer, where + "range", ctx)
        count = entry.get("count")
        if qmc and count is not None:
            raise _fail(ctx.file, where + "count", f"not used by method '{method}' (the sampling sets the points)")
        if not qmc and (isinstance(count, bool) or not isinstance(count, int) or not 2 <= count <= MAX_POINTS):
            raise _fail(ctx.file, where + "count", f"must be an integer >= 2 (at most {MAX_POINTS}) with a range in "
                                                   f"a '{method}' sweep (got {count!r})")
        var = Variable(path, target, bounds=bounds, count=count, scale=scale, integer=integer)
        if not qmc and len(set(var.levels())) < count:
            raise _fail(ctx.file, where + "count", f"{count} integer levels do not fit in {list(bounds)}")
        candidates = bounds
    for value in candidates:
        ctx.check_value(var, value, where + ("values" if var.values is not None else "range"))
    return var


def _parse_sampling(table: Any, file: str) -> tuple[str, int | None, int]:
    if table is None:
        table = {}
    if not isinstance(table, Mapping):
        raise _fail(file, "sampling", "must be a table [sampling]")
    _check_keys(table, _SAMPLING_KEYS, file, "[sampling] ")
    method = table.get("method", "grid")
    if method not in METHODS:
        raise _fail(file, "[sampling] method", f"unknown method {method!r}" + suggestion(str(method), METHODS))
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(file, "[sampling] seed", f"must be an integer >= 0 (got {seed!r})")
    samples = table.get("samples")
    if method in ("grid", "zip"):
        if samples is not None:
            raise _fail(file, "[sampling] samples", f"not used by method '{method}' (the values set the points)")
        return method, None, seed
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_POINTS:
        raise _fail(file, "[sampling] samples", f"must be an integer in [1, {MAX_POINTS}] for method '{method}' (got {samples!r})")
    if method == "sobol" and samples & (samples - 1):
        raise _fail(file, "[sampling] samples", f"must be a power of 2 for method 'sobol' (got {samples}; "
                                                f"e.g. {1 << (samples.bit_length() - 1)} or {1 << samples.bit_length()})")
    return method, samples, seed


def _parse_metrics(raw: Any, options: Any, registry: MetricRegistry, file: str
                   ) -> tuple[tuple[Metric, ...], dict[str, dict[str, Any]]]:
    if not isinstance(raw, list) or not raw or not all(isinstance(m, str) for m in raw):
        raise _fail(file, "metrics", f"must be a non-empty list of metric names (allowed: {', '.join(registry.names())})")
    for name in raw:
        if name not in registry:
            raise _fail(file, "metrics", f"unknown metric '{name}'" + suggestion(name, registry.names()))
    if len(set(raw)) != len(raw):
        raise _fail(file, "metrics", f"has repeated names {raw!r}")
    metrics = tuple(registry[name] for name in raw)
    options = {} if options is None else options
    if not isinstance(options, Mapping):
        raise _fail(file, "metric_options", "must be a table of tables [metric_options.NAME]")
    checked: dict[str, dict[str, Any]] = {}
    for name, table in options.items():
        if name not in raw:
            raise _fail(file, f"metric_options.{name}", "names no metric of 'metrics'" + suggestion(name, raw))
        allowed = registry[name].options
        if not isinstance(table, Mapping):
            raise _fail(file, f"metric_options.{name}", "must be a table of keyword = value")
        if allowed is not None:
            _check_keys(table, allowed or ("(none)",), file, f"metric_options.{name}.")
        checked[name] = dict(table)
    return metrics, checked


def _file_hashes(base: Mapping[str, Any], variables: Sequence[Variable]) -> dict[str, str]:
    """sha256 of every existing file a base option or varied value names. [-]"""
    names = [v for k, v in base.items() if k in STUDY_OPTIONS and isinstance(v, str)]
    names += [v for var in variables if var.values for v in var.values if isinstance(v, str)]
    return {n: hashlib.sha256(Path(n).read_bytes()).hexdigest() for n in sorted(set(names)) if Path(n).is_file()}


def load_spec(path: str | os.PathLike[str], metrics: MetricRegistry | None = None) -> SweepSpec:
    """Read and fully validate a sweep specification (module docstring); generate its points.

    Parameters
    ----------
    path : str or PathLike
        TOML file. [-]
    metrics : MetricRegistry or None
        Registry the ``metrics`` names refer to (default :func:`default_metrics`). [-]

    Raises
    ------
    SweepError
        One line naming the file, the field and what is allowed.
    """
    p = Path(path)
    file = str(path)
    try:
        text = p.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except OSError as exc:
        raise _fail(file, "file", f"cannot read the sweep specification ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise _fail(file, "file", f"not valid TOML ({exc})") from None
    _check_keys(data, _TOP_KEYS, file, "")
    if data.get("schema_version") != SCHEMA_VERSION or isinstance(data.get("schema_version"), bool):
        raise _fail(file, "schema_version", f"must be {SCHEMA_VERSION} (got {data.get('schema_version')!r})")
    if not isinstance(data.get("description", ""), str):
        raise _fail(file, "description", "must be a string")
    ctx = _Context(file, p.resolve().parent)
    try:
        base = _parse_base(data.get("base"), ctx)
    except (ParameterError, TerrainError) as exc:
        raise _fail(file, "[base]", one_line(exc)) from None
    method, samples, seed = _parse_sampling(data.get("sampling"), file)
    entries = data.get("vary")
    if not isinstance(entries, list) or not entries:
        raise _fail(file, "vary", "needs at least one [[vary]] table with path = ... and values or range")
    variables = tuple(_parse_variable(e, k, method, ctx) for k, e in enumerate(entries, start=1))
    seen: set[str] = set()
    for k, var in enumerate(variables, start=1):
        if var.path in seen or (var.path in STUDY_OPTIONS and var.path in base):
            raise _fail(file, f"[[vary]] #{k} path", f"'{var.path}' is already set (in [base] or an earlier [[vary]])")
        seen.add(var.path)
    if method == "zip" and len({len(v.levels()) for v in variables}) > 1:
        raise _fail(file, "vary", f"method 'zip' needs the same number of levels in every [[vary]] "
                                  f"(got {[len(v.levels()) for v in variables]})")
    if samples is not None:
        n_points = samples
    elif method == "grid":
        n_points = math.prod(len(v.levels()) for v in variables)
    else:
        n_points = len(variables[0].levels())
    if n_points > MAX_POINTS:
        raise _fail(file, "vary", f"{n_points} points; at most {MAX_POINTS}")
    metric_list, metric_options = _parse_metrics(data.get("metrics"), data.get("metric_options"),
                                                 metrics or default_metrics(), file)
    points = tuple(sample_points(variables, method, samples, seed))
    identity = {"schema_version": SCHEMA_VERSION, "base": base, "points": points, "method": method,
                "metrics": [m.name for m in metric_list], "metric_options": metric_options,
                "files": _file_hashes(base, variables)}
    sha = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()
    return SweepSpec(file, text, base, variables, method, samples, seed, metric_list, metric_options, points, sha)


# ============================================================================================
# one point
# ============================================================================================
def build_point_study(base: Mapping[str, Any], values: Mapping[str, Any]) -> Any:
    """The Study of one point: the base study with the point's options, parameters and soil.

    Parameters
    ----------
    base : Mapping
        ``study`` and base options (:attr:`SweepSpec.base`). [units of the options]
    values : Mapping
        Path -> value of the point. [units of the quantities]

    Returns
    -------
    Study
    """
    from bunker_exudyn.studies.registry import make_study
    options = {k: v for k, v in base.items() if k in STUDY_OPTIONS}
    options.update({k: v for k, v in values.items() if k in STUDY_OPTIONS})
    study = make_study(base["study"], RunOptions.from_mapping(options))
    vehicle = {k: v for k, v in values.items() if k not in STUDY_OPTIONS and not k.startswith("soil.")}
    soil = {k[len("soil."):]: v for k, v in values.items() if k.startswith("soil.")}
    changes: dict[str, Any] = {"params": apply_vehicle_overrides(study.params, vehicle),
                               "terrain": apply_soil_overrides(study.terrain, soil)}
    if options.get("pretension_N") is not None:
        changes["pretension_N"] = options["pretension_N"]
    return dataclasses.replace(study, **changes)


@dataclasses.dataclass(frozen=True)
class PointTask:
    """Everything a worker needs to run one point (picklable).

    Attributes
    ----------
    index : int
        Point number. [-]
    base : Mapping
        :attr:`SweepSpec.base`. [units of the options]
    values : Mapping
        Path -> value of the point. [units of the quantities]
    metrics : tuple of Metric
    metric_options : Mapping
    out_dir : str
        The point's folder (``DIR/points/NNNN``). [-]
    """

    index: int
    base: Mapping[str, Any]
    values: Mapping[str, Any]
    metrics: tuple[Metric, ...]
    metric_options: Mapping[str, Mapping[str, Any]]
    out_dir: str


#: Wall-time interval [s] between checkpoints of a running sweep point.
CHECKPOINT_EVERY_S = 30.0
#: Sub-folder of a sweep folder with the settled states its points share (bunker_exudyn.simulation.settling). [-]
SETTLED_DIR = "settled"


def _publish_folder(partial: Path, final: Path) -> None:
    """Move a completely written folder into place (a reader sees the old or the new one, never half)."""
    old = final.with_name(f".{final.name}.old-{os.getpid()}")
    if final.exists():
        os.replace(final, old)
    os.replace(partial, final)
    shutil.rmtree(old, ignore_errors=True)


def run_point(task: PointTask) -> dict[str, Any]:
    """Run one point (in a worker): build, run, write its folder, compute its metrics.

    Never raises on a failing run: the status says ``completed``, ``diverged at t = ... s: ...``
    or ``error: <type>: <message>``.

    Returns
    -------
    dict
        ``status``, ``metrics`` (column -> value), ``metric_notes``, ``wall_time_s`` [s],
        ``result`` (file, relative to the sweep folder), ``host``, ``pid``.
    """
    from bunker_exudyn.studies.registry import summarise, write_outputs
    t0 = time.perf_counter()
    final = Path(task.out_dir)
    metrics: dict[str, float] = {}
    notes: dict[str, str] = {}
    try:
        study = build_point_study(task.base, task.values)
        # The point is written into a partial folder, published when complete. While it runs, the
        # result so far is checkpointed there (about every 30 s of wall time), so a killed worker
        # leaves a readable result.h5 behind; a resumed sweep reruns the point and replaces it.
        partial = final.with_name(f".{final.name}.partial-{os.getpid()}")
        for stale in final.parent.glob(f".{final.name}.partial-*"):
            shutil.rmtree(stale, ignore_errors=True)
        partial.mkdir(parents=True)
        # points with the same vehicle, elements, terrain, pose and settling share one settling
        # (DIR/settled, see bunker_exudyn.simulation.settling): a sweep over the manoeuvre settles once
        result = study.run(progress=None, max_wall_s=task.base.get("max_wall_s"), checkpoint_path=partial / "result.h5",
                           checkpoint_every_s=CHECKPOINT_EVERY_S,
                           settle_cache=SettleCache(final.parent.parent / SETTLED_DIR))
        result.attributes["sweep_point"] = json.dumps({"point": task.index, "parameters": dict(task.values)})
        summary = summarise(study, result)
        write_outputs(study, result, summary, partial)
        _publish_folder(partial, final)
        status = result.status
        if result.completed:
            metrics, notes = evaluate_metrics(task.metrics, study, result, task.metric_options)
    except Exception as exc:  # recorded, the sweep goes on
        status = f"error: {type(exc).__name__}: {one_line(exc)}"
    return {"status": status, "metrics": metrics, "metric_notes": notes,
            "wall_time_s": round(time.perf_counter() - t0, 3),
            "result": f"{final.parent.name}/{final.name}/result.h5" if (final / "result.h5").is_file() else None,
            "host": socket.gethostname(), "pid": os.getpid()}


# ============================================================================================
# ledger, executors, the sweep loop
# ============================================================================================
def _json_safe(value: Any) -> Any:
    """NaN and inf -> None (strict JSON), recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


class Ledger:
    """Append-only JSON-lines record of a sweep; one ``write`` + ``fsync`` per line.

    Parameters
    ----------
    path : Path
        ``DIR/ledger.jsonl``. [-]
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def _complete_lines(self) -> bytes:
        """The file up to its last newline (a torn last line from a power cut is not a record)."""
        data = self.path.read_bytes() if self.path.is_file() else b""
        return data[:data.rfind(b"\n") + 1]

    def repair(self) -> None:
        """Cut a torn last line off the file, so that the next append starts a new line."""
        good = self._complete_lines()
        if self.path.is_file() and self.path.stat().st_size != len(good):
            with open(self.path, "r+b") as f:
                f.truncate(len(good))

    def records(self) -> list[dict[str, Any]]:
        """All complete records (read only)."""
        out = []
        for number, line in enumerate(self._complete_lines().decode("utf-8").splitlines(), start=1):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                raise SweepError(f"{self.path}: line {number}: not a JSON record (the ledger was edited?)") from None
        return out

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as one line, durably."""
        line = (json.dumps(_json_safe(dict(record)), allow_nan=False) + "\n").encode("utf-8")
        new = not self.path.exists()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)
        if new:
            _fsync_folder(self.path.parent)


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


class SerialExecutor(Executor):
    """Runs each submitted call at once in the calling process (``--workers 0``, tests).

    An ``Exception`` goes into the future; a ``BaseException`` such as KeyboardInterrupt
    propagates, as a Ctrl-C in the calling process would.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:
            future.set_exception(exc)
        return future


@contextlib.contextmanager
def open_executor(workers: int | None = 1, scheduler: str | None = None) -> Iterator[tuple[Executor, int]]:
    """The executor of a sweep and how many points to keep in flight.

    Parameters
    ----------
    workers : int or None
        Local worker processes (0: in this process; None: 1). With ``scheduler``: the most
        points in flight (None: the cluster's thread count). [-]
    scheduler : str or None
        Dask scheduler address (``tcp://host:8786``): run on that cluster through
        ``Client.get_executor()``; the sweep folder must be on a file system the workers share.

    Yields
    ------
    (Executor, int)
    """
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise SweepError("--scheduler: dask.distributed is not installed (install it with: "
                             "pip install 'dask[distributed]')") from None
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"--scheduler: cannot connect to {scheduler} ({one_line(exc)})") from None
        try:
            slots = workers or max(1, sum(client.nthreads().values()))
            executor = client.get_executor()
            yield executor, slots
            executor.shutdown(wait=True)
        finally:
            client.close()
        return
    if workers == 0:
        yield SerialExecutor(), 1
        return
    executor = ProcessPoolExecutor(max_workers=workers or 1, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield executor, workers or 1
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


@dataclasses.dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands after a point has finished.

    Attributes
    ----------
    done, failed, remaining, total : int
        Completed points, diverged or failed points, points still to run, all points. [-]
    elapsed_s : float
        Wall time of this session. [s]
    eta_s : float
        Estimated wall time left (this session's rate), NaN before the first point. [s]
    point : int
        The point that just finished. [-]
    status : str
    point_wall_s : float
        Its wall time. [s]
    """

    done: int
    failed: int
    remaining: int
    total: int
    elapsed_s: float
    eta_s: float
    point: int
    status: str
    point_wall_s: float


def format_progress(p: SweepProgress) -> str:
    """One progress line, e.g. ``point 0003 completed (12.3 s) | 4 done, 0 failed, 5 remaining, ~1 min left``."""
    left = "?" if not math.isfinite(p.eta_s) else f"{p.eta_s:.0f} s" if p.eta_s < 120 else f"{p.eta_s / 60:.0f} min"
    return (f"  point {p.point:04d} {p.status[:70]} ({p.point_wall_s:.1f} s) | {p.done} done, {p.failed} failed, "
            f"{p.remaining} remaining, ~{left} left")


@dataclasses.dataclass(frozen=True)
class SweepOutcome:
    """Counts and files of a sweep after a session.

    Attributes
    ----------
    total, completed, diverged, errors, unfinished : int
    reran : int
        Points run in this session. [-]
    stopped : str
        Why points are unfinished ('' if none is). [-]
    out_dir : str
    files : tuple of str
        Table and plot files written. [-]
    """

    total: int
    completed: int
    diverged: int
    errors: int
    unfinished: int
    reran: int
    stopped: str
    out_dir: str
    files: tuple[str, ...]

    @property
    def all_completed(self) -> bool:
        return self.completed == self.total

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _status_kind(status: str) -> str:
    return "completed" if status == "completed" else "diverged" if status.startswith("diverged") else "error"


@contextlib.contextmanager
def _folder_lock(out: Path) -> Iterator[None]:
    """Exclusive lock of the sweep folder (two commands on one folder would run points twice)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(out / ".lock", "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"{out}: another sweep is running in this folder") from None
        yield


def check_resumable(spec: SweepSpec, out_dir: str | os.PathLike[str], restart: bool = False) -> list[dict[str, Any]]:
    """Ledger records of ``out_dir`` if they belong to ``spec`` ([] for a new sweep folder).

    Raises
    ------
    SweepError
        The folder holds a sweep of another specification and ``restart`` is False (one line).
    """
    ledger = Ledger(Path(out_dir) / LEDGER_NAME)
    records = ledger.records()
    if records and records[0].get("spec_sha256") != spec.sha256:
        if restart:
            return []
        raise SweepError(f"{ledger.path}: written by a different sweep specification (sha256 "
                         f"{str(records[0].get('spec_sha256'))[:12]} != {spec.sha256[:12]} of {spec.file}); "
                         f"use --restart to discard its results, or another --out")
    return records


def _open_ledger(spec: SweepSpec, out: Path, restart: bool) -> tuple[Ledger, dict[int, dict[str, Any]]]:
    """The folder's ledger with its finished records; a new one for a new (or restarted) sweep."""
    ledger = Ledger(out / LEDGER_NAME)
    ledger.repair()
    records = check_resumable(spec, out, restart)
    if not records and ledger.path.exists():  # restart: discard the other sweep
        ledger.path.unlink()
        shutil.rmtree(out / POINTS_DIR, ignore_errors=True)
    if not records:
        _write_atomic(out / "spec.toml", spec.text)
        ledger.append({"event": "sweep", "spec_sha256": spec.sha256, "spec": spec.file, "points": len(spec.points),
                       "created": _now()})
    finished = {r["point"]: r for r in records if r.get("event") == "finished"}
    return ledger, finished


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def _point_folder(out: Path, index: int, total: int) -> Path:
    return out / POINTS_DIR / f"{index:0{max(4, len(str(total - 1)))}d}"


def _clean_partials(points: Path) -> None:
    """Remove half-written point folders left by a killed worker."""
    if points.is_dir():
        for entry in points.glob(".*.partial-*"):
            shutil.rmtree(entry, ignore_errors=True)
        for entry in points.glob(".*.old-*"):
            shutil.rmtree(entry, ignore_errors=True)


def run_sweep(spec: SweepSpec, out_dir: str | os.PathLike[str], executor: Executor, slots: int = 1,
              runner: Callable[[PointTask], Mapping[str, Any]] = run_point,
              progress: Callable[[SweepProgress], None] | None = None, restart: bool = False) -> SweepOutcome:
    """Run (or resume) a sweep: every point not yet finished, through ``executor``.

    Parameters
    ----------
    spec : SweepSpec
    out_dir : str or PathLike
        Sweep folder. [-]
    executor : concurrent.futures.Executor
        Where the points run (:func:`open_executor`). [-]
    slots : int
        Points kept in flight at once. [-]
    runner : callable
        ``runner(PointTask) -> dict`` with ``status``, ``metrics``, ``wall_time_s`` [s] and
        optionally ``metric_notes``, ``result``, ``host``, ``pid`` (:func:`run_point`; tests
        inject a fast fake). Must be picklable for process and Dask executors.
    progress : callable or None
        Called with a :class:`SweepProgress` after each point. [-]
    restart : bool
        Discard a previous sweep of another specification in ``out_dir``. [-]

    Returns
    -------
    SweepOutcome
        Points whose execution failed (a killed worker) stay unfinished, with ``stopped`` saying
        why; rerunning resumes them. KeyboardInterrupt is re-raised after recording.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with _folder_lock(out):
        ledger, finished = _open_ledger(spec, out, restart)
        _clean_partials(out / POINTS_DIR)
        todo = iter([i for i in range(len(spec.points)) if i not in finished])
        in_flight: dict[Future, int] = {}
        stopped: list[str] = []
        reran = 0
        t0 = time.perf_counter()

        def report(index: int) -> None:
            if progress is None:
                return
            kinds = [_status_kind(r["status"]) for r in finished.values()]
            remaining = len(spec.points) - len(finished)
            rate = (time.perf_counter() - t0) / max(reran, 1)
            progress(SweepProgress(kinds.count("completed"), len(kinds) - kinds.count("completed"), remaining,
                                   len(spec.points), time.perf_counter() - t0, rate * remaining if reran else math.nan,
                                   index, finished[index]["status"], float(finished[index].get("wall_time_s") or 0.0)))

        try:
            while True:
                while not stopped and len(in_flight) < slots and (index := next(todo, None)) is not None:
                    task = PointTask(index, dict(spec.base), dict(spec.points[index]), spec.metrics,
                                     spec.metric_options, str(_point_folder(out, index, len(spec.points))))
                    try:
                        in_flight[executor.submit(runner, task)] = index
                    except (BrokenExecutor, RuntimeError) as exc:  # the pool died before this point
                        stopped.append(f"the executor refused point {index} ({type(exc).__name__}: {one_line(exc)})")
                        break
                    ledger.append({"event": "running", "point": index, "time": _now()})
                if not in_flight:
                    break
                done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
                for future in done:
                    exc = future.exception() if not future.cancelled() else None
                    if isinstance(exc, KeyboardInterrupt):
                        raise KeyboardInterrupt
                    index = in_flight.pop(future)
                    if future.cancelled() or exc is not None:  # the machinery failed, not the run
                        reason = "cancelled" if exc is None else f"{type(exc).__name__}: {one_line(exc)}"
                        ledger.append({"event": "interrupted", "point": index, "reason": reason, "time": _now()})
                        if isinstance(exc, BrokenExecutor) and not stopped:
                            stopped.append(f"a worker process died ({reason})")
                        elif not stopped:
                            stopped.append(f"point {index}: {reason}")
                        continue
                    own = ("event", "point", "parameters", "time")
                    record = {"event": "finished", "point": index, "parameters": dict(spec.points[index]),
                              **{k: v for k, v in dict(future.result()).items() if k not in own}, "time": _now()}
                    ledger.append(record)
                    finished[index] = json.loads(json.dumps(_json_safe(record)))
                    reran += 1
                    report(index)
        except KeyboardInterrupt:
            for future, index in in_flight.items():
                future.cancel()
                ledger.append({"event": "interrupted", "point": index, "reason": "KeyboardInterrupt", "time": _now()})
            write_tables(sweep_table(spec, finished), out)
            raise
        table = sweep_table(spec, finished)
        files = write_tables(table, out)
        if len(finished) == len(spec.points):
            files += write_report(spec, table, out)
    kinds = [_status_kind(r["status"]) for r in finished.values()]
    return SweepOutcome(len(spec.points), kinds.count("completed"), kinds.count("diverged"), kinds.count("error"),
                        len(spec.points) - len(finished), reran, stopped[0] if stopped else "", str(out),
                        tuple(str(f) for f in files))


# ============================================================================================
# tables, sensitivity, plots
# ============================================================================================
def sweep_table(spec: SweepSpec, finished: Mapping[int, Mapping[str, Any]]) -> Any:
    """One row per point: point, status, wall time, varied values, metric columns, result file.

    Unfinished points have status ``not finished`` and empty metrics.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd
    rows = []
    for index, values in enumerate(spec.points):
        record = finished.get(index, {})
        row = {"point": index, "status": record.get("status", "not finished"),
               "wall_time_s": record.get("wall_time_s"), **values}
        row.update({k: (math.nan if v is None else v) for k, v in (record.get("metrics") or {}).items()})
        row["result"] = record.get("result")
        rows.append(row)
    table = pd.DataFrame(rows)
    columns = ["point", "status", "wall_time_s"] + [v.path for v in spec.variables]
    fixed = [m.column for m in spec.metrics]
    extra = sorted(c for c in table.columns if c not in columns + fixed + ["result"])  # dict-valued metrics
    for column in fixed:
        if column not in table.columns and not any(c.startswith(column + ".") for c in extra):
            table[column] = math.nan
    metric_columns = [c for c in fixed if c in table.columns] + extra
    return table[columns + metric_columns + ["result"]]


def metric_columns(spec: SweepSpec, table: Any) -> list[str]:
    """The metric columns of a :func:`sweep_table`. [-]"""
    fixed = ["point", "status", "wall_time_s", "result"] + [v.path for v in spec.variables]
    return [c for c in table.columns if c not in fixed]


def write_tables(table: Any, out: Path) -> list[Path]:
    """Write a :func:`sweep_table` as ``sweep.csv`` and ``sweep.jsonl`` (atomically); returns their paths."""
    paths = [out / "sweep.csv", out / "sweep.jsonl"]
    _write_atomic(paths[0], table.to_csv(index=False))
    _write_atomic(paths[1], table.to_json(orient="records", lines=True).rstrip("\n") + "\n")
    return paths


def sensitivity_table(table: Any, parameters: Sequence[str], metrics: Sequence[str]) -> Any:
    """Spearman rank correlation of every metric with every numeric varied quantity.

    Over the completed points with a finite metric value; rho is NaN with fewer than 3 such
    points or a constant column. ``rank`` orders the quantities by |rho| within each metric
    (1 = most influential).

    Returns
    -------
    pandas.DataFrame
        Columns metric, parameter, spearman_rho [-], p_value [-], n [-], rank [-].
    """
    import pandas as pd
    from scipy.stats import spearmanr
    done = table[table["status"] == "completed"]
    rows = []
    for metric in metrics:
        for parameter in parameters:
            x = pd.to_numeric(done[parameter], errors="coerce")
            y = pd.to_numeric(done[metric], errors="coerce")
            ok = np.isfinite(x.to_numpy(dtype=float)) & np.isfinite(y.to_numpy(dtype=float))
            rho = p_value = math.nan
            if ok.sum() >= 3 and x[ok].nunique() > 1 and y[ok].nunique() > 1:
                rho, p_value = (float(v) for v in spearmanr(x[ok], y[ok]))
            rows.append({"metric": metric, "parameter": parameter, "spearman_rho": rho, "p_value": p_value,
                         "n": int(ok.sum())})
    result = pd.DataFrame(rows, columns=["metric", "parameter", "spearman_rho", "p_value", "n"])
    result["rank"] = result.groupby("metric")["spearman_rho"].transform(
        lambda r: r.abs().rank(ascending=False, method="min"))
    return result


def write_report(spec: SweepSpec, table: Any, out: Path) -> list[Path]:
    """Plots of each metric against each varied quantity, and the sensitivity ranking (PNG + CSV)."""
    metrics = metric_columns(spec, table)
    numeric = [v.path for v in spec.variables if v.target != "option" or STUDY_OPTIONS[v.path].kind in ("int", "float")]
    sens = sensitivity_table(table, numeric, metrics)
    paths = [out / "sensitivity.csv", out / "metrics_vs_parameters.png", out / "sensitivity.png"]
    _write_atomic(paths[0], sens.to_csv(index=False))
    _plot_scatter(table, [v.path for v in spec.variables], metrics, paths[1])
    _plot_sensitivity(sens, paths[2])
    return paths


def _save_figure(fig: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def _plot_scatter(table: Any, parameters: Sequence[str], metrics: Sequence[str], path: Path) -> None:
    """Grid of panels: one row per metric, one column per varied quantity; completed points only."""
    import pandas as pd
    from matplotlib.figure import Figure
    done = table[table["status"] == "completed"]
    rows, cols = max(len(metrics), 1), len(parameters)
    fig = Figure(figsize=(3.2 * cols + 0.6, 2.4 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    for i, metric in enumerate(metrics or ["(no metric)"]):
        for j, parameter in enumerate(parameters):
            ax = axes[i, j]
            y = pd.to_numeric(done[metric], errors="coerce") if metric in done.columns else pd.Series(dtype=float)
            if y.notna().any():
                ax.plot(done[parameter].astype(str) if done[parameter].dtype == object else done[parameter], y, "o", ms=4)
            else:
                ax.text(0.5, 0.5, "no value", transform=ax.transAxes, ha="center", va="center", color="0.5")
            ax.set_xlabel(parameter if i == rows - 1 else "", fontsize=8)
            ax.set_ylabel(metric if j == 0 else "", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle(f"metrics against varied quantities ({len(done)} completed points)", fontsize=10)
    _save_figure(fig, path)


def _plot_sensitivity(sens: Any, path: Path) -> None:
    """One bar panel per metric: Spearman rho of each quantity, largest |rho| on top."""
    from matplotlib.figure import Figure
    metrics = list(dict.fromkeys(sens["metric"]))
    fig = Figure(figsize=(7.0, 0.4 + 1.6 * max(len(metrics), 1)), layout="constrained")
    axes = fig.subplots(max(len(metrics), 1), 1, squeeze=False)[:, 0]
    for ax, metric in zip(axes, metrics):
        part = sens[sens["metric"] == metric].sort_values("spearman_rho", key=lambda r: r.abs().fillna(-1))
        ax.barh(part["parameter"], part["spearman_rho"].fillna(0.0), color=["C0" if v >= 0 else "C3" for v in
                                                                               part["spearman_rho"].fillna(0.0)])
        for k, (rho, n) in enumerate(zip(part["spearman_rho"], part["n"])):
            if not np.isfinite(rho):
                ax.text(0.02, k, f"n/a (n = {n})", va="center", fontsize=7, color="0.4")
        ax.set_xlim(-1.0, 1.0)
        ax.axvline(0.0, color="k", lw=0.5)
        ax.set_title(metric, fontsize=9)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("Spearman rank correlation rho [-]")
    _save_figure(fig, path)


"""Design studies (``bunker-exudyn sweep``): parameter sweeps of independent runs, their metrics, and a sensitivity ranking.

A sweep specification (TOML) names a base study, what varies, how it is sampled and which
metrics are extracted from every run. Each point is one independent run (its own Exudyn system,
its own ``DIR/points/NNNN/result.h5`` written by the normal ``bunker-exudyn run`` output path),
executed through a :class:`concurrent.futures.Executor`: local worker processes by default, a
Dask distributed cluster when a scheduler address is given. An append-only ledger
(``DIR/ledger.jsonl``) makes an interrupted sweep resume with the same command.

Specification (``schema_version = 1``; the user's page with a worked example: docs/formats.md §4)
--------------------------------------------------------------------------------------------------
::

    schema_version = 1
    description = "grouser height against soil stiffness"     # optional
    metrics = ["steady_yaw_rate", "slip_left", "slip_right"]   # names of the metric registry

    [base]                     # the study and its overrides, names as in `bunker-exudyn run`
    study = "step-steer"       # rest | straight | step-steer | pivot-turn
    duration_s = 3.0           # [s]; also: elements, settle_s, step_s, newton_tolerance, newton_acceleration, terrain,
    terrain = "sandy_loam_paper"  #   params, inputs, v_m_per_s, omega_rad_per_s, sprocket_speed_rad_per_s,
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
* ``soil.<field>``: a numeric field of the terrain's soil (:class:`~bunker_exudyn.params.soils.Soil`, e.g.
  ``soil.k_phi_N_per_m_n2``, ``soil.cohesion_Pa``); on a gridded terrain every soil of it;
* a study option of ``[base]`` (``terrain``, ``elements``, ``duration_s``, ``v_m_per_s``, ...,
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
module (``bunker_exudyn.studies.analysis.compaction.compaction_metrics``) is registered as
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

from bunker_exudyn.studies.runs.sweep.executor import SerialExecutor, open_executor
from bunker_exudyn.studies.runs.sweep.ledger import LEDGER_NAME, Ledger, json_safe, write_atomic
from bunker_exudyn.studies.runs.sweep.metrics import (
    ENERGY_METRICS, ENERGY_NEWTON_TOLERANCE, Metric, MetricRegistry, MetricUnavailable, compaction,
    chassis_height_change, cost_of_transport, deepest_grouser_tip_sinkage, default_metrics, drive_power_by_side,
    energy_accuracy_warning, energy_per_metre, evaluate_metrics, heading_change, imu_peak_acceleration,
    lateral_drift, max_sinkage, mean_drive_power, mean_ground_pressure, peak_drive_power,
    peak_ground_pressure, slip_left, slip_right, sprocket_energy, steady_forward_speed, steady_yaw_rate,
    turning_radius)
from bunker_exudyn.studies.runs.sweep.runner import (
    CHECKPOINT_EVERY_S, POINTS_DIR, PointTask, PointsRunning, SETTLED_DIR, SweepOutcome, SweepProgress, build_point_study,
    check_resumable, format_progress, run_point, run_sweep)
from bunker_exudyn.studies.runs.sweep.sampling import Variable, sample_points, unit_samples
from bunker_exudyn.studies.runs.sweep.sensitivity import (
    metric_columns, sensitivity_table, sweep_table, write_report, write_tables)
from bunker_exudyn.studies.runs.sweep.spec import (
    MAX_POINTS, METHODS, SCALES, SCHEMA_VERSION, SweepError, SweepSpec, apply_soil_overrides,
    apply_vehicle_overrides, check_option, load_spec, vehicle_parameter_paths)

__all__ = [
    "CHECKPOINT_EVERY_S", "ENERGY_METRICS", "ENERGY_NEWTON_TOLERANCE", "LEDGER_NAME", "Ledger", "MAX_POINTS",
    "METHODS", "Metric", "MetricRegistry",
    "MetricUnavailable", "POINTS_DIR", "PointTask", "PointsRunning", "SCALES", "SCHEMA_VERSION", "SETTLED_DIR",
    "SerialExecutor", "SweepError", "SweepOutcome", "SweepProgress", "SweepSpec", "Variable",
    "apply_soil_overrides", "apply_vehicle_overrides", "build_point_study", "check_option",
    "chassis_height_change", "check_resumable", "compaction", "cost_of_transport", "deepest_grouser_tip_sinkage",
    "default_metrics", "drive_power_by_side", "energy_accuracy_warning", "heading_change", "lateral_drift",
    "energy_per_metre",
    "evaluate_metrics", "format_progress", "imu_peak_acceleration", "json_safe", "load_spec", "max_sinkage",
    "mean_drive_power", "mean_ground_pressure", "metric_columns", "open_executor", "peak_drive_power",
    "peak_ground_pressure", "run_point", "run_sweep", "sample_points", "sensitivity_table", "slip_left",
    "slip_right", "sprocket_energy", "steady_forward_speed", "steady_yaw_rate", "sweep_table",
    "turning_radius", "unit_samples", "vehicle_parameter_paths", "write_atomic", "write_report",
    "write_tables",]

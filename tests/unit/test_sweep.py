"""Design-study sweeps: specification validation, sampling, metrics on synthetic results, and the
resumable sweep loop with injected fake runners (no Exudyn run here; the worker-process test is
tests/integration/test_sweep_processes.py)."""
from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bunker_exudyn.cli import UsageError, build_parser
from bunker_exudyn.io.results import Result
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.studies.runs import sweep
from bunker_exudyn.studies.runs.sweep import runner as runner_module
from bunker_exudyn.params.terrain_files import load_terrain
from sweep_loop import VALID, fake_runner, finished_once, spec_file  # tests/sweep_loop.py

ROOT = Path(__file__).resolve().parents[2]





def _vary(*tables: str, method: str = "grid", extra: str = "", metrics: str = '["steady_yaw_rate"]',
          base: str = 'study = "straight"') -> str:
    """A specification text with the given [[vary]] bodies."""
    body = "".join(f"[[vary]]\n{t}\n" for t in tables)
    return (f"schema_version = 1\nmetrics = {metrics}\n{extra}\n[base]\n{base}\n"
            f"[sampling]\nmethod = \"{method}\"\n{body}")


# --------------------------------------------------------------------------------------------
# specification
# --------------------------------------------------------------------------------------------
def test_valid_spec_generates_the_full_grid(tmp_path):
    spec = sweep.load_spec(spec_file(tmp_path, VALID))
    assert len(spec.points) == 6
    assert spec.points[0] == {"belt.grouser_height_m": 0.010, "soil.k_phi_N_per_m_n2": 1.0e6}
    assert spec.points[1]["soil.k_phi_N_per_m_n2"] == 1.5e6  # the last [[vary]] varies fastest
    assert spec.base == {"study": "straight", "duration_s": 1.0, "elements": 40}
    assert [m.column for m in spec.metrics] == ["steady_yaw_rate_rad_per_s", "slip_left"]
    assert len(spec.sha256) == 64 and spec.sha256 == sweep.load_spec(spec_file(tmp_path, VALID + "# comment")).sha256


@pytest.mark.parametrize("text, field, needle", [
    (VALID.replace("metrics =", "metric ="), "metric", "did you mean 'metrics'"),
    (VALID.replace("count = 3", "count = 3\nrnage = 1"), "[[vary]] #2 rnage", "did you mean 'range'"),
    (_vary('path = "belt.grouser_heigth_m"\nvalues = [0.01]'), "[[vary]] #1 path", "did you mean 'belt.grouser_height_m'"),
    (_vary('path = "chassis.centre_of_mass_m"\nvalues = [0.01]'), "[[vary]] #1 path", "chassis.centre_of_mass_m[0]"),
    (_vary('path = "nothing_like_it"\nvalues = [1.0]'), "[[vary]] #1 path", "allowed: a vehicle parameter path"),
    (_vary('path = "belt.width_m"\nrange = [0.2, 0.1]\ncount = 3'), "[[vary]] #1 range", "lo < hi"),
    (_vary('path = "belt.width_m"\nrange = [0.1, 0.2]'), "[[vary]] #1 count", "integer >= 2"),
    (_vary('path = "belt.width_m"\nrange = [0.1, 0.2]\ncount = 3', method="latin-hypercube").replace(
        'method = "latin-hypercube"', 'method = "latin-hypercube"\nsamples = 4'), "[[vary]] #1 count", "not used by method"),
    (_vary('path = "belt.width_m"\nrange = [0.0, 0.2]\ncount = 3\nscale = "log"'), "[[vary]] #1 range", "lo > 0"),
    (_vary('path = "belt.width_m"\nrange = [0.1, 0.2]\ncount = 3\nscale = "cubic"'), "[[vary]] #1 scale", "linear, log"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]\nrange = [0.1, 0.2]'), "[[vary]] #1", "exactly one of"),
    (_vary('path = "belt.grouser_height_m"\nvalues = [-0.01]'), "[[vary]] #1 values", "outside the allowed range"),
    (_vary('path = "soil.friction_angle_deg"\nvalues = [95.0]'), "[[vary]] #1 values", "friction_angle_deg"),
    (_vary('path = "elements"\nvalues = [10, 80]'), "[[vary]] #1 values", "[20, 1000]"),
    (_vary('path = "elements"\nrange = [40.0, 80.0]\ncount = 2'), "[[vary]] #1 range", "integers"),
    (_vary('path = "terrain"\nrange = [1.0, 2.0]\ncount = 2'), "[[vary]] #1 range", "is text"),
    (_vary('path = "terrain"\nvalues = ["linoleum", "no_such_soil"]'), "[[vary]] #1 values", "no_such_soil"),
    (_vary('path = "belt.width_m"\nvalues = [0.1, 0.1]'), "[[vary]] #1 values", "repeated"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', 'path = "belt.width_m"\nvalues = [0.2]'), "[[vary]] #2 path",
     "already set"),
    (_vary('path = "duration_s"\nvalues = [1.0]', base='study = "straight"\nduration_s = 2.0'), "[[vary]] #1 path",
     "already set"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', metrics='["steady_yaw"]'), "metrics",
     "did you mean 'steady_yaw_rate'"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', metrics='[]'), "metrics", "non-empty list"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', method="lhs"), "[sampling] method", "unknown method"),
    (_vary('path = "belt.width_m"\nrange = [0.1, 0.2]', method="sobol").replace(
        'method = "sobol"', 'method = "sobol"\nsamples = 12'), "[sampling] samples", "power of 2"),
    (_vary('path = "belt.width_m"\nrange = [0.1, 0.2]', method="latin-hypercube"), "[sampling] samples",
     "must be an integer"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]').replace('method = "grid"', 'method = "grid"\nsamples = 4'),
     "[sampling] samples", "not used by method"),
    (_vary('path = "belt.width_m"\nvalues = [0.1, 0.2]', 'path = "belt.thickness_m"\nvalues = [0.01]', method="zip"),
     "vary", "same number of levels"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', base='study = "straight"\ndurration = 1.0'), "[base] durration",
     "did you mean 'duration_s'"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', base='study = "drift"'), "[base] study", "must be one of"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', base='study = "rest"\nduration_s = -1.0'), "[base] duration_s",
     "(0, 3600]"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', base='study = "rest"\nparams = "missing.toml"'), "[base] params",
     "missing.toml"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]', extra="[metric_options.slip_left]\nx = 1"),
     "metric_options.slip_left", "names no metric"),
    (_vary('path = "belt.width_m"\nvalues = [0.1]').replace("schema_version = 1", "schema_version = 2"),
     "schema_version", "must be 1"),
    ("schema_version = 1\nmetrics = [", "file", "not valid TOML"),
    (_vary(), "vary", "at least one [[vary]]"),
])
def test_bad_spec_is_one_line_naming_file_and_field(tmp_path, text, field, needle):
    path = spec_file(tmp_path, text)
    with pytest.raises(sweep.SweepError) as info:
        sweep.load_spec(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {field}:"), message
    assert needle in message, message


def test_missingspec_file(tmp_path):
    with pytest.raises(sweep.SweepError, match="cannot read"):
        sweep.load_spec(tmp_path / "none.toml")


def test_relative_files_resolve_against_the_spec(tmp_path):
    (tmp_path / "sub").mkdir()
    params = (ROOT / "src" / "bunker_exudyn" / "data" / "vehicles" / "bunker_pro.toml").read_text()
    (tmp_path / "sub" / "vehicle.toml").write_text(params)
    spec = sweep.load_spec(spec_file(tmp_path / "sub", _vary('path = "params"\nvalues = ["vehicle.toml"]')))
    assert spec.points[0]["params"] == str((tmp_path / "sub" / "vehicle.toml").resolve())


@pytest.mark.parametrize("name", ["example_grouser_height.toml", "example_suspension_lhs.toml"])
def test_example_specs_load(name):
    spec = sweep.load_spec(ROOT / "src" / "bunker_exudyn" / "data" / "sweeps" / name)
    assert len(spec.points) in (9, 16)


@pytest.mark.parametrize("given", ["example_grouser_height", "example_grouser_height.toml",
                                   "data/sweeps/example_grouser_height.toml"])
def test_builtin_specs_load_by_name_from_anywhere(given, tmp_path, monkeypatch):
    """``sweep NAME`` (issue 35: the path the docs print failed from the project root)."""
    monkeypatch.chdir(tmp_path)
    spec = sweep.load_spec(given)
    assert len(spec.points) == 9
    with pytest.raises(sweep.SweepError, match="built-in: example_grouser_height, example_suspension_lhs"):
        sweep.load_spec("no_such_sweep")


@pytest.mark.parametrize("option, flag, values", [
    ("duration_s", "--duration", [0.0, 1e-9, 3600.0, 3600.1]),
    ("elements", "--elements", [19, 20, 1000, 1001]),
    ("step_s", "--step-s", [0.0, 1e-6, 0.01, 0.011]),
    ("settle_s", "--settle-s", [-0.001, 0.0, 10.0, 10.1]),
    ("x_m", "--x-m", [-1.0001e4, -1e4, 1e4, 1.0001e4]),
    ("yaw_deg", "--yaw-deg", [-361.0, -360.0, 360.0, 361.0]),
    ("max_wall_s", "--max-wall-s", [0.0, 1.0]),
    ("v_m_per_s", "--v-m-per-s", [-5.001, -5.0, 5.0, 5.001, float("nan")]),
    ("omega_rad_per_s", "--omega-rad-per-s", [-10.001, -10.0, 10.0, 10.001, float("inf")]),
    ("sprocket_speed_rad_per_s", "--sprocket-speed-rad-per-s", [-60.001, -60.0, 60.0, 60.001]),
])
def test_study_option_ranges_match_the_cli(option, flag, values):
    """[base] and [[vary]] accept exactly what `bunker-exudyn run` accepts at the range ends."""
    for value in values:
        try:
            build_parser().parse_args(["run", "rest", "--out", "x", flag, str(value)])
            cli_ok = True
        except UsageError:
            cli_ok = False
        try:
            sweep.check_option(option, value)
            ok = True
        except ValueError:
            ok = False
        assert ok == cli_ok, (option, value)


# --------------------------------------------------------------------------------------------
# sampling
# --------------------------------------------------------------------------------------------
def _range(path: str, lo: float, hi: float, **kw) -> sweep.Variable:
    return sweep.Variable(path, "vehicle", bounds=(lo, hi), **kw)


def test_grid_and_zip_counts_and_order():
    a = sweep.Variable("a", "vehicle", values=(1.0, 2.0))
    b = _range("b", 0.0, 1.0, count=3)
    grid = sweep.sample_points([a, b], "grid")
    assert len(grid) == 6 and grid[:3] == [{"a": 1.0, "b": 0.0}, {"a": 1.0, "b": 0.5}, {"a": 1.0, "b": 1.0}]
    c = sweep.Variable("c", "vehicle", values=(10.0, 20.0, 30.0))
    assert sweep.sample_points([b, c], "zip") == [{"b": 0.0, "c": 10.0}, {"b": 0.5, "c": 20.0}, {"b": 1.0, "c": 30.0}]
    assert _range("k", 1e4, 1e6, count=3, scale="log").levels() == pytest.approx((1e4, 1e5, 1e6))
    assert _range("n", 40, 80, count=3, integer=True).levels() == (40, 60, 80)


@pytest.mark.parametrize("method, n", [("latin-hypercube", 10), ("sobol", 16)])
def test_quasi_random_counts_bounds_and_seed(method, n):
    variables = [_range("a", 2.0, 3.0), _range("b", 1e3, 1e5, scale="log")]
    points = sweep.sample_points(variables, method, n, seed=7)
    assert len(points) == n
    a = np.array([p["a"] for p in points])
    b = np.array([p["b"] for p in points])
    assert np.all((a >= 2.0) & (a <= 3.0)) and np.all((b >= 1e3) & (b <= 1e5))
    assert points == sweep.sample_points(variables, method, n, seed=7)
    assert points != sweep.sample_points(variables, method, n, seed=8)


def test_latin_hypercube_is_stratified_in_every_dimension():
    n = 12
    variables = [_range("a", -1.0, 1.0), _range("b", 1e3, 1e5, scale="log")]
    points = sweep.sample_points(variables, "latin-hypercube", n, seed=3)
    a = np.array([p["a"] for p in points])
    b = np.log(np.array([p["b"] for p in points]))
    for x, lo, hi in ((a, -1.0, 1.0), (b, math.log(1e3), math.log(1e5))):
        strata = np.floor((x - lo) / (hi - lo) * n).astype(int)
        assert sorted(strata) == list(range(n))  # one sample in each of the n strata


def test_sobol_halves_are_balanced():
    points = sweep.sample_points([_range("a", 0.0, 1.0), _range("b", 0.0, 1.0)], "sobol", 16, seed=1)
    for key in ("a", "b"):
        assert sum(p[key] < 0.5 for p in points) == 8


def test_integer_and_categorical_samples():
    n = 12
    points = sweep.sample_points([_range("n", 40, 43, integer=True),
                                  sweep.Variable("terrain", "option", values=("x", "y", "z"))],
                                 "latin-hypercube", n, seed=5)
    counts = pd.Series([p["n"] for p in points]).value_counts()
    assert set(counts.index) == {40, 41, 42, 43} and set(counts) == {3}  # uniform over the integers
    assert all(isinstance(p["n"], int) for p in points)
    assert set(pd.Series([p["terrain"] for p in points]).value_counts()) == {4}


# --------------------------------------------------------------------------------------------
# applying a point
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def straight_study():
    return sweep.build_point_study({"study": "straight", "duration_s": 1.0, "elements": 40}, {})


def test_build_point_study_applies_every_kind_of_override():
    study = sweep.build_point_study(
        {"study": "step-steer", "terrain": "sandy_loam_paper", "duration_s": 2.0},
        {"belt.grouser_height_m": 0.02, "chassis.centre_of_mass_m[0]": 0.1, "soil.k_phi_N_per_m_n2": 2e6,
         "elements": 60, "pretension_N": 1500.0, "v_m_per_s": 0.3})
    assert study.params.belt.grouser_height_m == 0.02
    assert study.params.chassis.centre_of_mass_m[0] == 0.1
    assert study.params.chassis.centre_of_mass_m[1:] == load_vehicle().chassis.centre_of_mass_m[1:]
    assert study.terrain.soil.k_phi_N_per_m_n2 == 2e6 and study.terrain.soil.n == 0.9
    assert (study.elements_per_track, study.pretension_N, study.duration_s) == (60, 1500.0, 2.0)
    assert "V = 0.3 m/s" in study.description


def test_soil_override_on_a_gridded_terrain_changes_every_soil():
    terrain = load_terrain("example_grid")
    varied = sweep.apply_soil_overrides(terrain, {"cohesion_Pa": 1234.0})
    assert all(s.cohesion_Pa == 1234.0 for s in varied.soils) and varied.default_soil.cohesion_Pa == 1234.0


def test_vehicle_parameter_paths_list_components_and_integers(straight_study):
    paths = sweep.vehicle_parameter_paths(straight_study.params)
    assert paths["belt.grouser_count"] is True and paths["belt.width_m"] is False
    assert "chassis.centre_of_mass_m[2]" in paths and "chassis.centre_of_mass_m" not in paths
    assert "suspension.road_arm_spring.stiffness_N_per_m" in paths and "name" not in paths


# --------------------------------------------------------------------------------------------
# metrics on synthetic results
# --------------------------------------------------------------------------------------------
G = 9.81
R_ROLL = 0.085


def _synthetic(study, yaw_rate: float = 0.25, slip: float = 0.1, n: int = 101) -> Result:
    """1 s of steady driving at 0.5 m/s and ``yaw_rate``; both tracks slipping by ``slip``."""
    t = np.linspace(0.0, 1.0, n)
    half = 0.5 * study.params.chassis.track_gauge_m
    roll, pitch = 0.1, -0.2
    gravity_vehicle = -G * np.array([-math.sin(pitch), math.cos(pitch) * math.sin(roll), math.cos(pitch) * math.cos(roll)])
    accel = np.zeros((n, 3))
    accel[40] = [3.0, 4.0, 0.0]  # a 5 m/s^2 peak
    ones = np.ones(n)
    pressure = np.full((n, 2, 3), np.nan)
    pressure[:, 0, :2] = [1e5, 3e5]
    pressure[:, 1, 0] = 0.0  # not loaded: not part of the mean
    pressure[50, 0, 0] = 9e5
    channels = {
        "time_s": t,
        "chassis/velocity_vehicle_m_per_s": np.column_stack([0.5 * ones, 0 * ones, 0 * ones]),
        "chassis/angular_velocity_rad_per_s": np.column_stack([0 * ones, 0 * ones, yaw_rate * ones]),
        "imu/angular_rate_rad_per_s": np.column_stack([0 * ones, 0 * ones, yaw_rate * ones]),
        "chassis/rpy_rad": np.column_stack([roll * ones, pitch * ones, 0 * ones]),
        "imu/specific_force_m_per_s2": accel - gravity_vehicle,
        "left/sprocket_speed_rad_per_s": (0.5 - yaw_rate * half) / (R_ROLL * (1 - slip)) * ones,
        "right/sprocket_speed_rad_per_s": (0.5 + yaw_rate * half) / (R_ROLL * (1 - slip)) * ones,
    }
    for side in ("left", "right"):
        channels[f"track_{side}/point_pressure_Pa"] = pressure
        channels[f"track_{side}/element_soil_sinkage_m"] = np.where(t[:, None] > 0.5, [[0.01, 0.02]], 0.0)
    areas = {"left": [[1.0, 3.0, 1.0], [1.0]], "right": [[1.0, 3.0, 1.0], [1.0]]}
    return Result(channels, {"summary": json.dumps({"model_rolling_radius_m": R_ROLL}),
                             "contact_point_area_m2": json.dumps(areas)})


def test_metrics_on_a_synthetic_result(straight_study):
    study = straight_study
    study = dataclasses.replace(study, params=study.params.replace_values({"environment.gravity_m_per_s2": G}))
    result = _synthetic(study)
    assert sweep.steady_forward_speed(study, result) == pytest.approx(0.5)
    assert sweep.steady_yaw_rate(study, result) == pytest.approx(0.25)
    assert sweep.turning_radius(study, result) == pytest.approx(2.0)
    assert sweep.slip_left(study, result) == pytest.approx(0.1)
    assert sweep.slip_right(study, result) == pytest.approx(0.1)
    assert sweep.peak_ground_pressure(study, result) == 9e5
    assert sweep.mean_ground_pressure(study, result) == pytest.approx((1e5 * 1 + 3e5 * 3) / 4)
    assert sweep.max_sinkage(study, result) == 0.02
    assert sweep.imu_peak_acceleration(study, result) == pytest.approx(5.0)


def test_unavailable_and_failing_metrics_give_nan_with_a_note(straight_study):
    result = _synthetic(straight_study, yaw_rate=0.0)
    registry = sweep.default_metrics()

    def broken(study, result):
        raise ZeroDivisionError("oops")

    metrics = [registry["turning_radius"], registry["sprocket_energy"], registry["max_sinkage"],
               sweep.Metric("broken", "", broken), sweep.Metric("pair", "", lambda s, r: {"a_m": 1.0, "b_m": 2.0})]
    values, notes = sweep.evaluate_metrics(metrics, straight_study, result)
    assert math.isnan(values["turning_radius_m"]) and "straight line" in notes["turning_radius"]
    assert math.isnan(values["sprocket_energy_J"]) and "sprocket_torque_N_m" in notes["sprocket_energy"]
    assert values["max_sinkage_m"] == 0.02 and "max_sinkage" not in notes
    assert math.isnan(values["broken"]) and notes["broken"] == "error: oops"
    assert values["pair.a_m"] == 1.0 and values["pair.b_m"] == 2.0


def test_sprocket_energy_with_a_torque_channel(straight_study):
    result = _synthetic(straight_study)
    for side in ("left", "right"):
        result.channels[f"{side}/sprocket_torque_N_m"] = np.full(101, 10.0)
        result.channels[f"{side}/sprocket_speed_rad_per_s"] = np.full(101, 5.0)
    assert sweep.sprocket_energy(straight_study, result) == pytest.approx(100.0)  # 2 x 10 N m x 5 rad/s x 1 s


def test_energy_metrics_with_energy_channels(straight_study):
    """Constant 60 W + 40 W at 0.5 m/s over the steady window (last 30 %): energy per metre
    100 / 0.5 J/m, cost of transport 100 / (m g 0.5), peak power 100 W (both sprockets, the basis
    of the mean; issue 35); without the channels the metrics are unavailable with a note."""
    from bunker_exudyn.simulation.energy import MECHANISMS
    result = _synthetic(straight_study)
    t = result["time_s"]
    result.channels["chassis/velocity_m_per_s"] = np.tile([0.5, 0.0, 0.0], (len(t), 1))
    result.channels["energy/drive_work_J"] = np.column_stack([60.0 * t, 40.0 * t])
    result.channels["energy/drive_power_W"] = np.tile([60.0, 40.0], (len(t), 1))
    result.channels["energy/balance_residual_J"] = 0.0 * t
    for m in MECHANISMS:
        result.channels[f"energy/dissipated_{m}_J"] = 10.0 * t
    mass = 180.0
    result.attributes["total_mass_kg"] = mass
    weight = mass * straight_study.params.environment.gravity_m_per_s2
    assert sweep.energy_per_metre(straight_study, result) == pytest.approx(200.0)
    assert sweep.cost_of_transport(straight_study, result) == pytest.approx(100.0 / (weight * 0.5))
    assert sweep.mean_drive_power(straight_study, result) == pytest.approx(100.0)
    assert sweep.peak_drive_power(straight_study, result) == pytest.approx(100.0)
    values, notes = sweep.evaluate_metrics([sweep.default_metrics()["cost_of_transport"]], straight_study,
                                           _synthetic(straight_study))
    assert math.isnan(values["cost_of_transport"]) and "energy account" in notes["cost_of_transport"]


def test_registry_is_extensible(tmp_path):
    registry = sweep.default_metrics()
    registry.register(sweep.Metric("drawbar", "N", lambda s, r: 1.0, options=("slip",)))
    with pytest.raises(ValueError, match="already registered"):
        registry.register(sweep.Metric("drawbar", "N", lambda s, r: 1.0))
    text = _vary('path = "belt.width_m"\nvalues = [0.1]', metrics='["drawbar"]', extra="[metric_options.drawbar]\nslip = 0.2")
    spec = sweep.load_spec(spec_file(tmp_path, text), registry)
    assert spec.metrics[0].column == "drawbar_N" and spec.metric_options == {"drawbar": {"slip": 0.2}}
    with pytest.raises(sweep.SweepError, match="metric_options.drawbar.slp: unknown key"):
        sweep.load_spec(spec_file(tmp_path, text.replace("slip =", "slp =")), registry)
    with pytest.raises(sweep.SweepError, match="unknown metric 'drawbar'"):
        sweep.load_spec(spec_file(tmp_path, text))


# --------------------------------------------------------------------------------------------
# the sweep loop: resume, crashes, ledger (fake runners, no Exudyn)
# --------------------------------------------------------------------------------------------
class CrashAfter:
    """A runner that raises KeyboardInterrupt (a Ctrl-C) at its ``k``-th call."""

    def __init__(self, k: int) -> None:
        self.k, self.calls = k, 0

    def __call__(self, task: sweep.PointTask) -> dict:
        self.calls += 1
        if self.calls == self.k:
            raise KeyboardInterrupt
        return fake_runner(task)


@pytest.fixture
def spec(tmp_path):
    return sweep.load_spec(spec_file(tmp_path, VALID))


@pytest.fixture
def two_points(tmp_path):
    """A sweep of two points (for the tests whose runner takes 0.6 s a point)."""
    return sweep.load_spec(spec_file(tmp_path, VALID.replace("values = [0.010, 0.015]", "values = [0.010]")
                                     .replace("count = 3", "count = 2")))


def test_sweep_records_every_point_and_writes_tables(spec, tmp_path):
    out = tmp_path / "out"
    seen = []
    outcome = sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner, progress=seen.append)
    assert (outcome.total, outcome.completed, outcome.errors, outcome.unfinished) == (6, 5, 1, 0)
    assert not outcome.all_completed
    assert [p.remaining for p in seen] == [5, 4, 3, 2, 1, 0] and seen[-1].failed == 1
    assert "remaining" in sweep.format_progress(seen[0])
    finished = finished_once(out, 6)
    assert finished[0]["parameters"] == spec.points[0] and finished[0]["metrics"]["slip_left"] is None
    table = pd.read_csv(out / "sweep.csv")
    assert list(table.columns[:5]) == ["point", "status", "wall_time_s", "belt.grouser_height_m", "soil.k_phi_N_per_m_n2"]
    assert table["status"].tolist().count("completed") == 5
    assert table.loc[0, "steady_yaw_rate_rad_per_s"] == pytest.approx(11.0)
    assert pd.read_json(out / "sweep.jsonl", lines=True).shape[0] == 6
    sens = pd.read_csv(out / "sensitivity.csv")
    rho = sens.set_index(["metric", "parameter"])["spearman_rho"]
    assert rho["steady_yaw_rate_rad_per_s", "belt.grouser_height_m"] > 0.5
    assert sens.loc[sens["metric"] == "steady_yaw_rate_rad_per_s", "rank"].min() == 1
    for png in ("metrics_vs_parameters.png", "sensitivity.png"):
        assert (out / png).stat().st_size > 1000
    assert (out / "spec.toml").read_text() == spec.text
    # the same command again: nothing reruns
    again = sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner)
    assert again.reran == 0 and again.completed == 5
    assert len((out / "calls.log").read_text().split()) == 6


def test_ctrl_c_mid_sweep_then_resume_loses_and_duplicates_nothing(spec, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=CrashAfter(4))
    records = sweep.Ledger(out / sweep.LEDGER_NAME).records()
    assert sorted(r["point"] for r in records if r["event"] == "finished") == [0, 1, 2]
    assert pd.read_csv(out / "sweep.csv")["status"].tolist()[3:] == ["not finished"] * 3
    outcome = sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner)
    assert outcome.reran == 3 and outcome.unfinished == 0
    finished_once(out, 6)
    assert (out / "calls.log").read_text().split() == ["0", "1", "2", "3", "4", "5"]


def test_interrupt_with_points_in_flight_reruns_them(spec, tmp_path):
    out = tmp_path / "out"
    with ThreadPoolExecutor(2) as pool, pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, pool, slots=2, runner=CrashAfter(3))
    records = sweep.Ledger(out / sweep.LEDGER_NAME).records()
    finished = {r["point"] for r in records if r["event"] == "finished"}
    dispatched = {r["point"] for r in records if r["event"] == "running"}
    assert dispatched - finished  # a point was running when the sweep stopped
    sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner)
    finished_once(out, 6)


def test_torn_ledger_line_is_dropped(spec, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=CrashAfter(3))
    with open(out / sweep.LEDGER_NAME, "ab") as ledger:
        ledger.write(b'{"event": "finished", "point": 2, "sta')  # power cut in the middle of a write
    sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner)
    finished_once(out, 6)
    assert (out / sweep.LEDGER_NAME).read_bytes().endswith(b"\n")


def test_changed_spec_is_refused_unless_restart(spec, tmp_path):
    out = tmp_path / "out"
    sweep.run_sweep(spec, out, sweep.SerialExecutor(), runner=fake_runner)
    changed = sweep.load_spec(spec_file(tmp_path, VALID.replace("count = 3", "count = 2"), "changed.toml"))
    with pytest.raises(sweep.SweepError, match="different sweep specification.*--restart") as info:
        sweep.run_sweep(changed, out, sweep.SerialExecutor(), runner=fake_runner)
    assert "\n" not in str(info.value)
    outcome = sweep.run_sweep(changed, out, sweep.SerialExecutor(), runner=fake_runner, restart=True)
    assert outcome.total == 4 and outcome.reran == 4
    finished_once(out, 4)


def test_ledger_is_strict_json_lines(tmp_path):
    ledger = sweep.Ledger(tmp_path / "l.jsonl")
    ledger.append({"event": "x", "value": math.nan, "nested": {"v": math.inf}})
    assert ledger.records() == [{"event": "x", "value": None, "nested": {"v": None}}]
    (tmp_path / "l.jsonl").write_text('{"a": 1}\nnot json\n{"b": 2}\n')
    with pytest.raises(sweep.SweepError, match="line 2"):
        ledger.records()


def test_open_executor_without_dask_is_a_one_line_error(monkeypatch):
    # hide an installed dask (CI installs it for the cluster test): None in sys.modules makes
    # the import raise ImportError
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(sweep.SweepError, match=r"pip install 'dask\[distributed\]'"):
        with sweep.open_executor(1, "tcp://127.0.0.1:8786"):
            pass


def test_energy_metrics_at_a_loose_newton_tolerance_are_flagged():
    """Energy metrics at the default tolerance (1e-4) carry Newton's error (docs/energy.md): the
    sweep says so in one line, counting the points; at 1e-6 (base or point) or without energy
    metrics it says nothing."""
    from bunker_exudyn.studies.runs.sweep import energy_accuracy_warning
    points = [{"belt.grouser_height_m": 0.01}, {"belt.grouser_height_m": 0.02, "newton_tolerance": 1e-6}]
    line = energy_accuracy_warning(["steady_yaw_rate", "cost_of_transport"], {"study": "straight"}, points)
    assert line.startswith("warning: 1 of 2 points compute cost_of_transport") and "newton_tolerance = 1e-06" in line
    assert "\n" not in line
    assert energy_accuracy_warning(["cost_of_transport"], {"newton_tolerance": 1e-6}, points) is None
    assert energy_accuracy_warning(["steady_yaw_rate"], {}, points) is None
    both = energy_accuracy_warning(["mean_drive_power", "sprocket_energy"], {"newton_tolerance": 1e-5}, points[:1])
    assert "1 of 1 points compute mean_drive_power, sprocket_energy" in both


def test_drive_power_by_side_by_hand(straight_study):
    """Mean and peak of each sprocket's and of the summed power over the steady window (t >= 0.7 s
    of 1 s): right 50 + 10 sin, left 30 - 10 sin of a 10 Hz wave; the total is 80 W flat, so its
    peak is 80 W, below the sum of the sides' peaks (120 W): the same basis as the mean."""
    result = _synthetic(straight_study)
    t = result["time_s"]
    wave = 10.0 * np.sin(2 * np.pi * 10.0 * t)
    result.channels["energy/drive_power_W"] = np.column_stack([50.0 + wave, 30.0 - wave])
    got = sweep.drive_power_by_side(straight_study, result)
    m = t >= 0.7 - 1e-12
    assert got["mean_right_W"] == pytest.approx(np.mean(50.0 + wave[m]))
    assert got["peak_right_W"] == pytest.approx(50.0 + np.max(wave[m]))
    assert got["peak_left_W"] == pytest.approx(30.0 - np.min(wave[m]))
    assert got["mean_total_W"] == pytest.approx(80.0) and got["peak_total_W"] == pytest.approx(80.0)
    assert sweep.peak_drive_power(straight_study, result) == pytest.approx(80.0)


def test_locomotion_numbers_by_hand(straight_study):
    """The summary's locomotion block and the sweep metrics from the same channels: a chassis
    heading 30 deg that moves 1 m along it and 0.2 m to its right (a downhill drift) while turning
    10 deg and sinking 4 mm; slip 0.1 on both tracks (the synthetic run's)."""
    from bunker_exudyn.studies.analysis.locomotion import locomotion_summary
    result = _synthetic(straight_study)
    t = result["time_s"]
    h = math.radians(30.0)
    forward, right = np.array([math.cos(h), math.sin(h)]), np.array([math.sin(h), -math.cos(h)])
    xy = np.outer(t, forward * 1.0 + right * 0.2)
    result.channels["chassis/position_m"] = np.column_stack([xy, 0.25 - 0.004 * t])
    result.channels["chassis/rpy_rad"] = np.column_stack([0 * t, 0 * t, h + math.radians(10.0) * t])
    result.channels["chassis/velocity_vehicle_m_per_s"][:, 1] = -0.2
    for side in ("left", "right"):
        result.channels[f"track_{side}/element_grouser_sinkage_m"] = np.where(t[:, None] > 0.5, [[0.015, np.nan]], 0.0)
    mask = t >= 0.7 - 1e-12
    block = locomotion_summary(result, mask, straight_study.params.chassis.track_gauge_m, R_ROLL)
    assert block["slip"]["right"] == pytest.approx(0.1) and block["slip"]["left"] == pytest.approx(0.1)
    assert block["forward_travel_m"] == pytest.approx(1.0) and block["lateral_drift_m"] == pytest.approx(-0.2)
    assert block["heading_change_deg"] == pytest.approx(10.0)
    assert block["steady_lateral_speed_m_per_s"] == pytest.approx(-0.2)
    assert block["chassis_height_change_m"] == pytest.approx(-0.004 * np.mean(t[mask]))
    assert block["deepest_soil_sinkage_m"] == 0.02 and block["deepest_grouser_tip_sinkage_m"] == 0.015
    assert "rut_depth_m" not in block  # no soil memory
    assert sweep.lateral_drift(straight_study, result) == pytest.approx(-0.2)
    assert sweep.heading_change(straight_study, result) == pytest.approx(10.0)
    assert sweep.chassis_height_change(straight_study, result) == pytest.approx(block["chassis_height_change_m"])
    assert sweep.deepest_grouser_tip_sinkage(straight_study, result) == 0.015
    result.channels["left/sprocket_speed_rad_per_s"][:] = 0.0  # a sprocket at rest: no slip defined
    assert locomotion_summary(result, mask, 0.5, R_ROLL)["slip"]["left"] is None


def _slow_runner(task: sweep.PointTask) -> dict:
    """A point that takes 0.6 s and notes its progress as a point's run does."""
    note = runner_module.point_progress_writer(Path(task.out_dir), 2.0)
    for k in range(4):
        note(0.5 * k, 10.0 * k)  # 10 s of wall apart: each one is written
        time.sleep(0.15)
    return fake_runner(task)


def test_points_in_flight_are_reported_while_none_finishes(two_points, tmp_path, monkeypatch):
    """Issue 35: a sweep prints where its running points are (their notes: study time of the
    duration) when nothing finishes for RUNNING_REPORT_EVERY_S (here 0.1 s); the notes are gone
    when the points end."""
    from concurrent.futures import ThreadPoolExecutor
    monkeypatch.setattr(runner_module, "RUNNING_REPORT_EVERY_S", 0.1)
    out = tmp_path / "out"
    seen = []
    with ThreadPoolExecutor(2) as pool:
        sweep.run_sweep(two_points, out, pool, slots=2, runner=_slow_runner, progress=seen.append)
    running = [p for p in seen if isinstance(p, sweep.PointsRunning)]
    assert running and all(len(p.points) <= 2 for p in running)
    lines = [sweep.format_progress(p) for p in running]
    assert any(" at t = " in line and " / 2.00 s" in line for line in lines), lines
    assert all(line.startswith("  running: point ") for line in lines)
    assert not list((out / sweep.POINTS_DIR).glob(".*.progress"))


def test_an_in_process_point_reports_too(two_points, tmp_path, monkeypatch):
    """Issue 35: with ``--workers 0`` a point runs inside the sweep's process (in submit); a helper
    thread still reports where it is every RUNNING_REPORT_EVERY_S, and stops when it ends."""
    monkeypatch.setattr(runner_module, "RUNNING_REPORT_EVERY_S", 0.1)
    seen = []
    sweep.run_sweep(two_points, tmp_path / "out", sweep.SerialExecutor(), slots=1, runner=_slow_runner, progress=seen.append)
    running = [p for p in seen if isinstance(p, sweep.PointsRunning)]
    assert running and all(len(p.points) == 1 for p in running)
    assert any(" at t = " in sweep.format_progress(p) for p in running)
    finished = [p.point for p in seen if isinstance(p, sweep.SweepProgress)]
    assert finished == list(range(len(two_points.points)))
    # each report names the point then running: the points in order, none after it finished
    order = [p.points[0][0] if isinstance(p, sweep.PointsRunning) else -1 - p.point for p in seen]
    for k, value in enumerate(order):
        if value >= 0:
            assert -1 - value not in order[:k], order


def test_a_progress_note_that_is_not_one_is_ignored(tmp_path):
    final = tmp_path / "0001"
    note = tmp_path / ".0001.progress"
    assert runner_module.read_point_progress(final) is None
    for text in ("not json", '{"t_s": true, "duration_s": 1, "wall_s": 1}', '{"t_s": NaN, "duration_s": 1, "wall_s": 1}',
                 "[1, 2, 3]"):
        note.write_text(text)
        assert runner_module.read_point_progress(final) is None, text
    note.write_text('{"t_s": 0.5, "duration_s": 2, "wall_s": 3}')
    assert runner_module.read_point_progress(final) == {"t_s": 0.5, "duration_s": 2.0, "wall_s": 3.0}

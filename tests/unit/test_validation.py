"""The paper's validation studies as data (Sec. 3), their comparison with references and the HTML report."""
from __future__ import annotations

import base64
import io
import json
import math
from html.parser import HTMLParser
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from bunker_exudyn.cli import main  # noqa: E402
from bunker_exudyn.simulation.commands import DEFAULT_CONTROLLER_MAP  # noqa: E402
from bunker_exudyn.params.vehicle import authors_to_vehicle  # noqa: E402
from bunker_exudyn.io.results import Result  # noqa: E402
from bunker_exudyn.studies.runs import validation  # noqa: E402
from bunker_exudyn.studies.analysis.agreement import ReferenceFileError, theil_inequality_coefficient  # noqa: E402
from bunker_exudyn.simulation.options import RunOptions  # noqa: E402
from bunker_exudyn.studies.runs.registry import STUDY_NAMES, make_study  # noqa: E402
from bunker_exudyn.studies.views.report import ReportError, read_study_dir, write_report  # noqa: E402

CASES = ("fig15", "fig16", "fig18", "fig20", "fig21")


def _args(**kw) -> RunOptions:
    return RunOptions(**kw)


def _commanded_omega(profile, t_s: float) -> float:
    """Commanded yaw rate back from the controller map: omega = r (right - left) / B. [rad/s]"""
    right, left = profile.at(t_s)
    return DEFAULT_CONTROLLER_MAP.rolling_radius_m * (right - left) / DEFAULT_CONTROLLER_MAP.track_width_m


def _commanded_v(profile, t_s: float) -> float:
    right, left = profile.at(t_s)
    return DEFAULT_CONTROLLER_MAP.rolling_radius_m * (right + left) / 2.0


# ---------------------------------------------------------------------------------------------
# definitions and defaults (docs/authors_model.md §9, §10.1)
# ---------------------------------------------------------------------------------------------
def test_all_cases_registered():
    assert validation.CASE_NAMES == CASES
    assert set(CASES) <= set(STUDY_NAMES)


@pytest.mark.parametrize("name,terrain,duration_s,first_s,settle_s", [
    ("fig15", "flat_linoleum", 39.0, 4.617, 0.5),
    ("fig16", "flat_linoleum", 39.0, 3.2, 0.5),
    ("fig18", "flat sandy_loam_paper", 38.5, 3.878, 1.0),   # deformable soil: longer settling
    ("fig20", "flat sandy_loam_paper", 37.5, 3.918, 1.0),
    ("fig21", "step_0153_concrete", 12.0, 3.0, 0.5),
])
def test_paper_defaults(name, terrain, duration_s, first_s, settle_s):
    study = make_study(name, _args())
    assert study.terrain.name == terrain
    assert study.duration_s == duration_s
    assert study.settle_s == settle_s
    assert study.elements_per_track == 80
    assert validation.first_command_s(validation.VALIDATION_CASES[name]) == first_s
    # standstill until the first command, as in the recorded files
    right, left = study.inputs.at(first_s - 0.011)
    assert right == 0.0 and left == 0.0
    assert validation.VALIDATION_CASES[name].paper_ref in study.description


def test_fig21_terrain_is_the_papers_step():
    terrain = make_study("fig21", _args()).terrain
    assert terrain.height_m == 0.153 and terrain.edge_x_m == 0.3
    assert terrain.soil.friction_coefficient_mu_s == 0.9 and terrain.soil.is_rigid


# docs/authors_model.md §9 "Chassis CM at t = 0 (derived)", authors' world (x, y up, z right), 5 decimals
@pytest.mark.parametrize("name,cm_authors", [
    ("fig15", (5.42506, 0.29413, 2.58419)),
    ("fig16", (3.96122, 0.29413, 3.70297)),
    ("fig18", (-0.00948, 0.29413, -0.00597)),
    ("fig20", (-0.00924, 0.29413, -0.00509)),
    ("fig21", (-1.05881, 0.29413, 0.0)),
])
def test_initial_pose_puts_the_cm_where_the_authors_have_it(params, name, cm_authors):
    pose = make_study(name, _args()).pose
    half = 0.5 * params.chassis.track_gauge_m
    com = authors_to_vehicle(params.chassis.centre_of_mass_m, half)  # from V, vehicle frame
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    com_world = (pose.x_m + c * com[0] - s * com[1], pose.y_m + s * com[0] + c * com[1])
    expected = authors_to_vehicle(cm_authors, 0.0)  # world: (x, -z, y)
    # 5e-6 rounding of the printed values, plus their 1e-6 sums
    assert com_world[0] == pytest.approx(expected[0], abs=1e-5)
    assert com_world[1] == pytest.approx(expected[1], abs=1e-5)
    assert pose.yaw_rad == pytest.approx(validation.VALIDATION_CASES[name].start.yaw_rad, abs=0.0)


def test_fig15_pose_by_hand(params):
    # IMU start (5.423790, 0.45838, 2.583976), b = -0.1625 rad: world REP 103 (x, y) = (x_a, -z_a);
    # V is 0.03407 m behind the IMU point along the heading (cos b, sin b)
    pose = validation.authors_start_to_pose(validation.VALIDATION_CASES["fig15"].start, params)
    b = -0.162526466768425
    assert pose.x_m == pytest.approx(5.423789574846624 - 0.03407 * math.cos(b), abs=1e-12)
    assert pose.y_m == pytest.approx(-2.5839762253052942 - 0.03407 * math.sin(b), abs=1e-12)
    # docs/authors_model.md §9: forward direction in the authors' world (cos b, 0, -sin b) -> REP 103 (cos b, sin b, 0)
    assert np.allclose(authors_to_vehicle((math.cos(b), 0.0, -math.sin(b)), 0.0), [math.cos(b), math.sin(b), 0.0])


def test_pose_overrides(params):
    study = make_study("fig18", _args(x_m=1.0, yaw_deg=90.0))
    paper = validation.authors_start_to_pose(validation.VALIDATION_CASES["fig18"].start, params)
    assert study.pose.x_m == 1.0 and study.pose.y_m == paper.y_m
    assert study.pose.yaw_rad == pytest.approx(math.pi / 2)


def test_overrides_terrain_duration_elements():
    study = make_study("fig20", _args(terrain="linoleum", duration_s=2.0, elements=40, settle_s=0.2, step_s=5e-4))
    assert study.terrain.name == "flat linoleum"
    assert (study.duration_s, study.elements_per_track, study.settle_s, study.solver.step_s) == (2.0, 40, 0.2, 5e-4)


def test_recorded_inputs_override_the_command(recorded_dir):
    study = make_study("fig15", _args(inputs=recorded_dir / "Fig_15_speeds.mat"))
    assert study.inputs.time_s.size == 2001  # the file, docs/authors_model.md §10.1
    assert study.duration_s == 39.0  # the paper's StopTime, not the file's end (39.977 s)
    assert "Fig_15_speeds.mat" in study.description


def test_fig16_ramp_reaches_one_rad_per_s_after_13_s():
    profile = make_study("fig16", _args()).inputs
    assert _commanded_omega(profile, 3.19) == 0.0 and _commanded_v(profile, 3.19) == 0.0
    assert _commanded_v(profile, 3.21) == pytest.approx(1.0, rel=1e-9)  # V step with the ramp start
    # linear ramp 3.2 -> 16.2 s (docs/authors_model.md §10.2: about 13 s to the plateau at about 16 s);
    # the 10 ms grid of the commanded profile samples it exactly at these times
    assert _commanded_omega(profile, 9.7) == pytest.approx(0.5, rel=1e-9)
    assert _commanded_omega(profile, 16.2) == pytest.approx(1.0, rel=1e-9)
    assert _commanded_omega(profile, 16.1) < 1.0
    assert _commanded_omega(profile, 30.0) == pytest.approx(1.0, rel=1e-9)


def test_fig21_step_timing_and_lead_in():
    study = make_study("fig21", _args())
    speed = validation.FIG21_SPROCKET_SPEED_RAD_PER_S
    assert study.inputs.at(2.999) == (0.0, 0.0)
    assert study.inputs.at(3.01) == (speed, speed)  # both sprockets, 10 ms after the step time
    assert study.inputs.at(11.9) == (speed, speed)
    moved = make_study("fig21", _args(lead_in_s=0.5))
    assert moved.inputs.at(0.499) == (0.0, 0.0) and moved.inputs.at(0.51) == (speed, speed)
    assert moved.duration_s == pytest.approx(0.5 + 12.0 - 3.0)  # the whole timeline moves


def test_duration_scale_keeps_the_manoeuvre():
    case = validation.VALIDATION_CASES["fig15"]
    commands, duration = validation.case_timeline(case, duration_scale=0.25)
    assert commands == case.commands
    assert duration == pytest.approx(4.617 + 0.25 * (39.0 - 4.617))
    assert validation.case_timeline(case, duration_scale=0.25, duration_s=1.5)[1] == 1.5


# ---------------------------------------------------------------------------------------------
# comparison with a reference
# ---------------------------------------------------------------------------------------------
def _synthetic_result(name: str = "fig15", n: int = 201) -> Result:
    t = np.linspace(0.0, 2.0, n)
    yaw = 3.0 + 0.8 * t  # crosses +pi: stored wrapped, as rpy_from_matrix gives it
    rpy = np.column_stack([np.zeros(n), 0.01 * np.sin(t), np.angle(np.exp(1j * yaw))])
    channels = {
        "time_s": t,
        "chassis/position_m": np.column_stack([np.cos(t), np.sin(t), np.full(n, 0.3)]),
        "chassis/rpy_rad": rpy,
        "chassis/velocity_m_per_s": np.column_stack([-np.sin(t), np.cos(t), np.zeros(n)]),
        "chassis/velocity_vehicle_m_per_s": np.column_stack([np.ones(n), np.zeros(n), np.zeros(n)]),
        "chassis/angular_velocity_rad_per_s": np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 0.8)]),
        "imu/angular_rate_rad_per_s": np.column_stack([np.zeros(n), 0.01 * np.cos(t), np.full(n, 0.8)]),
        "imu/specific_force_m_per_s2": np.column_stack([0.1 * t, np.zeros(n), np.full(n, 9.81)]),
    }
    attrs = {"study": name, "description": "synthetic", "status": "completed", "wall_time_s": 12.5,
             "build_time_s": 1.0, "steps": 2000, "initial_pose": {"x_m": 0.0, "y_m": 0.0, "yaw_rad": 3.0},
             "solver_settings": {"step_s": 0.001}, "git_commit": "abc123", "exudyn_version": "1.13",
             "vehicle_parameters_sha256": "f" * 64,
             "summary": {"study": name, "status": "completed", "steady_yaw_rate_rad_per_s": 0.8}}
    return Result(channels, attrs)


def test_reference_comparison_units_and_angles(tmp_path):
    result = _synthetic_result()
    t_ref = np.linspace(0.5, 2.5, 41)  # other sampling, partly beyond the simulation
    yaw_deg = np.degrees(np.angle(np.exp(1j * (3.0 + 0.8 * t_ref))))  # wrapped like a logger
    ax_g = 0.1 * t_ref / validation.STANDARD_GRAVITY_M_PER_S2
    path = tmp_path / "ref.csv"
    rows = "\n".join(",".join(f"{v:.17g}" for v in row) for row in zip(t_ref, yaw_deg, ax_g, np.full_like(t_ref, -0.8)))
    path.write_text("time_s,yaw_deg,longitudinal_acceleration_g,angular_velocity_rad_per_s\n" + rows + "\n")
    got = {r["signal"]: r for r in validation.compare_with_reference(result, validation.load_reference(path),
                                                                     {"yaw": 0.004})}
    assert got["yaw"]["tic"] == pytest.approx(0.0, abs=1e-6)  # identical after unwrapping and deg -> rad
    assert got["yaw"]["paper_tic"] == 0.004 and got["yaw"]["good_agreement"] is True
    assert got["longitudinal_acceleration"]["rmse"] == pytest.approx(0.0, abs=1e-12)  # g converted
    assert got["angular_velocity"]["tic"] == pytest.approx(1.0)  # opposite signals
    assert got["angular_velocity"]["good_agreement"] is False
    # common base: the reference samples inside [0, 2] s
    assert got["yaw"]["n_samples"] == 31 and got["yaw"]["t_end_s"] == pytest.approx(2.0)


def test_reference_metrics_match_hand_values(tmp_path):
    result = _synthetic_result()
    path = tmp_path / "ref.csv"
    path.write_text("time_s,linear_velocity_m_per_s\n0.0,1.0\n1.0,2.0\n2.0,1.0\n")
    row = validation.compare_with_reference(result, validation.load_reference(path))[0]
    # simulation 1, 1, 1 against 1, 2, 1: TIC = 1 / (sqrt(3) + sqrt(6)), RMSE = sqrt(1/3), max 1
    assert row["tic"] == pytest.approx(1.0 / (math.sqrt(3.0) + math.sqrt(6.0)), rel=1e-12)
    assert row["tic"] == pytest.approx(theil_inequality_coefficient([1, 1, 1], [1, 2, 1]), rel=1e-12)
    assert row["rmse"] == pytest.approx(math.sqrt(1.0 / 3.0), rel=1e-12)
    assert row["max_abs_error"] == pytest.approx(1.0)
    assert row["correlation"] is None  # the simulation is constant: undefined, not NaN in JSON


def test_missing_channel_is_a_note_not_a_crash(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text("time_s,grouser_sinkage_left_m\n0,0\n1,0.01\n")
    row = validation.compare_with_reference(_synthetic_result(), validation.load_reference(path))[0]
    assert row["tic"] is None and "track_left/element_grouser_sinkage_m" in row["note"]


@pytest.mark.parametrize("header,needle", [
    ("time_s,speed_m_per_s", "no known signal"),
    ("time_s,yaw_m", "takes rad, deg"),
    ("t,yaw_rad", "time_s"),
])
def test_bad_reference_raises_one_line(tmp_path, header, needle):
    path = tmp_path / "bad.csv"
    path.write_text(header + "\n0,1\n1,2\n")
    with pytest.raises(ReferenceFileError, match=needle) as info:
        validation.load_reference(path)
    assert "bad.csv" in str(info.value) and "\n" not in str(info.value)


def test_write_metrics_json_and_csv(tmp_path):
    rows = [{"signal": "yaw", "unit": "rad", "tic": 0.1, "correlation": None, "good_agreement": True, "note": ""}]
    ref = tmp_path / "ref.csv"
    ref.write_text("time_s,yaw_rad\n0,0\n1,1\n")
    json_path, csv_path = validation.write_metrics(rows, ref, tmp_path / "out")
    doc = json.loads(json_path.read_text())
    assert doc["signals"][0]["tic"] == 0.1 and len(doc["reference_sha256"]) == 64 and "0.3" in doc["criterion"]
    lines = csv_path.read_text().splitlines()
    assert lines[0].startswith("signal,unit,tic,rmse") and lines[1].startswith("yaw,rad,0.1,,")


# ---------------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------------
class _Links(HTMLParser):
    """Collects every src/href attribute and the rows' classes of an HTML document."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[tuple[str, str, str]] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for key, value in attrs:
            if key in ("src", "href"):
                self.links.append((tag, key, value or ""))


def _run_dir(tmp_path: Path, name: str, metrics: list[dict] | None = None) -> Path:
    d = tmp_path / "runs" / "dir"
    _synthetic_result(name).to_hdf5(d / "result.h5")
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(d / "manoeuvre.png", dpi=40)
    plt.close(fig)
    if metrics is not None:
        (d / "metrics.json").write_text(json.dumps({"reference_file": "ref.csv", "signals": metrics}))
    return d


def test_report_is_self_contained_escaped_and_marks_tic(tmp_path):
    evil = "<script>alert('x')</script>&co"
    metrics = [{"signal": "yaw", "unit": "rad", "tic": 0.05, "paper_tic": 0.004},
               {"signal": "vx", "unit": "m_per_s", "tic": 0.45},
               {"signal": "<b>vy</b>", "unit": "m_per_s", "tic": None, "note": "no overlap"}]
    d = _run_dir(tmp_path, evil, metrics)
    out = write_report([d], tmp_path / "report.html")
    text = out.read_text()
    assert "<script" not in text.lower() and "<b>vy" not in text
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;&amp;co" in text
    parser = _Links()
    parser.feed(text)
    images = [v for tag, key, v in parser.links if tag == "img"]
    assert len(images) == 1
    for tag, key, value in parser.links:  # nothing outside the file: data: URIs and in-page anchors only
        assert value.startswith("data:") or value.startswith("#"), (tag, key, value)
    for uri in images:  # every image loads
        assert uri.startswith("data:image/png;base64,")
        with Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1]))) as img:
            img.load()
            assert img.size[0] > 10
    assert text.count('<tr class="good">') == 1 and text.count('<tr class="poor">') == 1
    assert "good agreement (TIC &lt; 0.3)" in text and "not compared: no overlap" in text
    for needle in ("abc123", "12.5", "f" * 64, "step_s = 0.001"):  # provenance, wall time, setup
        assert needle in text


def test_report_bad_input(tmp_path, capsys):
    with pytest.raises(ReportError, match="not a directory"):
        read_study_dir(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ReportError, match="no result.h5"):
        read_study_dir(empty)
    (empty / "result.h5").write_text("not hdf5")
    with pytest.raises(ReportError, match="not a readable HDF5"):
        read_study_dir(empty)
    for argv in (["report", str(tmp_path / "missing"), "--out", str(tmp_path / "r.html")],
                 ["report", str(empty), "--out", str(tmp_path / "r.html")],
                 ["validate", "--out", str(tmp_path / "v"), "--reference-dir", str(tmp_path / "nowhere")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error:") and "\n" not in err
    assert not (tmp_path / "r.html").exists()


def test_run_with_bad_reference_exits_2_before_running(tmp_path, capsys):
    bad = tmp_path / "ref.csv"
    bad.write_text("time_s,yaw_rad\n0,0\n0,1\n")
    assert main(["run", "fig21", "--out", str(tmp_path / "o"), "--reference", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "ref.csv" in err and "strictly increasing" in err and "\n" not in err
    assert not (tmp_path / "o").exists()


def test_steadiness_warnings_name_runs_that_are_not_steady():
    """A step steer whose step is at 1 s: a run ending at 0.2 s is a parked robot; a steady
    window starting at 0.5 s includes the step; one starting at 2 s is steady. A ramp ending at
    16.2 s makes a window from 10 s transient. Recorded-like noise (0.1 % of the command) is no
    change."""
    from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
    from bunker_exudyn.studies.runs.registry import steadiness_warnings
    step = SprocketSpeedProfile(np.array([0.0, 1.0, 1.001, 5.0]), np.array([0.0, 0.0, 9.8, 9.8]),
                                np.array([0.0, 0.0, 1.7, 1.7]))
    (parked,) = steadiness_warnings(step, 0.2, 0.14)
    assert "before the manoeuvre's first command at t = 1.001 s" in parked
    (transient,) = steadiness_warnings(step, 5.0, 0.5)
    assert "before the command's last change at t = 1.001 s" in transient
    assert steadiness_warnings(step, 5.0, 2.0) == []
    ramp = SprocketSpeedProfile(np.array([0.0, 3.2, 16.2, 20.0]), np.array([11.7, 11.7, 15.0, 15.0]),
                                np.array([11.7, 11.7, 8.4, 8.4]))
    assert "16.200 s" in steadiness_warnings(ramp, 20.0, 10.0)[0]
    t = np.linspace(0.0, 5.0, 501)
    noisy = SprocketSpeedProfile(t, 10.0 + 0.01 * np.sin(37.0 * t), 10.0 + 0.01 * np.cos(41.0 * t))
    assert steadiness_warnings(noisy, 5.0, 3.5) == []
    rest = SprocketSpeedProfile(np.array([0.0, 1.0]), np.zeros(2), np.zeros(2))
    assert steadiness_warnings(rest, 0.5, 0.35) == []


def test_figure_format_and_near_constant_limits(tmp_path):
    """FigureFormat refuses unknown formats and dpi outside [10, 1200]; a near-constant panel
    gets limits of at least +-1e-3 instead of its 1e-12 noise."""
    from bunker_exudyn.studies.views import plots
    with pytest.raises(ValueError, match="png, pdf, svg"):
        plots.FigureFormat("jpg")
    with pytest.raises(ValueError, match="dpi"):
        plots.FigureFormat("png", 5)
    fig, a = plt.subplots()
    values = 1e-12 * np.sin(np.arange(50.0))
    a.plot(values)
    plots._sensible_limits(a, values, 1e-3)
    low, high = a.get_ylim()
    assert low <= -1e-3 + 1e-15 and high >= 1e-3 - 1e-15
    path = plots.FigureFormat("svg", 72).save(fig, tmp_path, "panel")
    assert path.name == "panel.svg" and path.read_text().lstrip().startswith("<?xml")


def test_timeline_options_of_the_paper_are_refused_for_other_studies():
    """--lead-in-s and --duration-scale shape the paper's timelines only; for another study they
    were silently ignored (issue 18: a value that cannot work is refused)."""
    from bunker_exudyn.simulation.options import RunOptions
    from bunker_exudyn.simulation.study import StudyError
    from bunker_exudyn.studies.runs.registry import make_study
    for options in (RunOptions(lead_in_s=3600.0), RunOptions(duration_scale=0.5)):
        with pytest.raises(StudyError, match="applies to the paper's studies"):
            make_study("step-steer", options)
    assert make_study("fig15", RunOptions(duration_scale=0.5, lead_in_s=1.0)).duration_s < 20.0
    with pytest.raises(StudyError, match="3600"):  # a lead-in that makes the run longer than a run may last
        make_study("fig15", RunOptions(lead_in_s=3600.0))


def test_the_step_and_the_newton_tolerance_reach_the_solver():
    """--step-s and --newton-tolerance (a sweep's step_s, newton_tolerance) set the study's
    solver; unset, the defaults stay (docs/energy.md: 1e-6 for energy numbers independent of the step)."""
    from bunker_exudyn.simulation.solver import SolverSettings
    assert make_study("straight", RunOptions()).solver == SolverSettings()
    solver = make_study("fig15", RunOptions(step_s=1e-3, newton_tolerance=1e-5)).solver
    assert (solver.step_s, solver.newton_relative_tolerance) == (1e-3, 1e-5)
    assert make_study("straight", RunOptions(newton_tolerance=1e-6)).solver.step_s == SolverSettings().step_s


def test_penetration_depth_is_the_distance_to_the_nearest_surface_point():
    """validation.penetration_depth on the fig21 step (a = 1e4 1/m, the face within +-0.2 mm of
    the edge): far from the edge it is the vertical sinkage (the surface is flat there, to
    1e-9 m); a point just past the edge and 5 mm below the plateau is the distance to the face,
    not the 5 mm down (within 0.2 mm: the face's own width); points above the surface are 0."""
    from bunker_exudyn.params.terrain_files import load_terrain
    from bunker_exudyn.studies.runs.validation import penetration_depth
    step = load_terrain("step_0153_concrete")
    xe, h = step.edge_x_m, step.height_m
    x = np.array([xe + 0.05, xe - 0.05, xe + 1e-3, xe + 3e-3, xe + 0.05, xe - 0.05])
    z = np.array([h - 4e-3, -2e-3, h - 5e-3, h - 8e-3, h + 1e-3, 1e-3])
    depth = penetration_depth(step, x, z)
    np.testing.assert_allclose(depth[:2], [4e-3, 2e-3], atol=1e-9)
    assert depth[2] == pytest.approx(1e-3, abs=2e-4) and depth[3] == pytest.approx(3e-3, abs=2e-4)
    assert (depth[4:] == 0.0).all()

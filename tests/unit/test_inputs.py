"""Unit tests of bunker_exudyn.simulation.inputs (recorded and commanded sprocket speeds, speed filter)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np
import pytest
import scipy.io
from scipy.integrate import solve_ivp

from bunker_exudyn.simulation.commands import (
    DEFAULT_CONTROLLER_MAP, CommandRamp, CommandStep, ControllerMap, commanded_velocity,
    derive_controller_map)
from bunker_exudyn.io.recorded_inputs import MAX_ABS_SPROCKET_SPEED_RAD_PER_S
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile, integrate_kinematic_trajectory
from bunker_exudyn.physics.skid_steer import no_slip_kinematics

RECORDED_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "recorded_inputs"
needs_recorded = pytest.mark.skipif(
    not RECORDED_DIR.is_dir(),
    reason=f"recorded inputs folder {RECORDED_DIR} not present (../shared seen from the repo root)",
)

FIG15_WINDOW_S = (8.0, 38.9)
FIG18_WINDOW_S = (8.0, 38.4)


@pytest.fixture(scope="module")
def fig15() -> SprocketSpeedProfile:
    return SprocketSpeedProfile.load(RECORDED_DIR / "Fig_15_speeds.mat")


@pytest.fixture(scope="module")
def fig18() -> SprocketSpeedProfile:
    return SprocketSpeedProfile.load(RECORDED_DIR / "Fig_18_speeds.mat")


def _window_mean(profile: SprocketSpeedProfile, window_s: tuple[float, float]) -> tuple[float, float]:
    mask = (profile.time_s >= window_s[0]) & (profile.time_s <= window_s[1])
    return float(profile.right_rad_per_s[mask].mean()), float(profile.left_rad_per_s[mask].mean())


# ---------------------------------------------------------------------------------------------
# recorded files
# ---------------------------------------------------------------------------------------------
@needs_recorded
def test_fig15_contents(fig15: SprocketSpeedProfile) -> None:
    assert fig15.time_s.size == 2001
    assert fig15.time_s[0] == 0.0
    assert fig15.end_s == pytest.approx(39.977, abs=1e-3)
    right, left = _window_mean(fig15, FIG15_WINDOW_S)  # fact docs/authors_model.md §10.2
    assert right == pytest.approx(9.8778, abs=1e-4)
    assert left == pytest.approx(1.7009, abs=1e-4)
    assert fig15.at(2.0) == (0.0, 0.0)  # standstill before 4.6 s


@needs_recorded
def test_fig18_contents(fig18: SprocketSpeedProfile) -> None:
    assert fig18.time_s.size == 1951
    assert fig18.end_s == pytest.approx(38.978, abs=1e-3)
    right, left = _window_mean(fig18, FIG18_WINDOW_S)
    assert right == pytest.approx(4.0410, abs=1e-4)
    assert left == pytest.approx(-3.9904, abs=1e-4)


@needs_recorded
def test_at_interpolates_and_holds(fig15: SprocketSpeedProfile) -> None:
    t, r, w = fig15.time_s, fig15.right_rad_per_s, fig15.left_rad_per_s
    k = 1000
    mid_s = 0.25 * t[k] + 0.75 * t[k + 1]
    right, left = fig15.at(mid_s)
    assert right == pytest.approx(0.25 * r[k] + 0.75 * r[k + 1], rel=1e-12)
    assert left == pytest.approx(0.25 * w[k] + 0.75 * w[k + 1], rel=1e-12)
    assert fig15.at(t[-1] + 100.0) == (r[-1], w[-1])
    right_array, _ = fig15.at(np.array([0.0, t[k]]))
    np.testing.assert_array_equal(right_array, [r[0], r[k]])


@needs_recorded
def test_csv_round_trip(fig15: SprocketSpeedProfile, tmp_path: Path) -> None:
    path = tmp_path / "fig15.csv"
    fig15.to_csv(path)
    assert path.read_text().splitlines()[0] == "time_s,right_rad_per_s,left_rad_per_s"
    back = SprocketSpeedProfile.load(path)
    np.testing.assert_array_equal(back.time_s, fig15.time_s)
    np.testing.assert_array_equal(back.right_rad_per_s, fig15.right_rad_per_s)
    np.testing.assert_array_equal(back.left_rad_per_s, fig15.left_rad_per_s)


def test_csv_accepts_t_s_header(tmp_path: Path) -> None:
    path = tmp_path / "short.csv"
    path.write_text("t_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,2,-2\n\n")
    profile = SprocketSpeedProfile.from_csv(path)
    assert profile.at(0.5) == (1.0, -1.0)
    assert profile.duration_s == 1.0


def test_truncated() -> None:
    profile = SprocketSpeedProfile(np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 4.0]), np.zeros(3), "x")
    cut = profile.truncated(1.5)
    np.testing.assert_allclose(cut.time_s, [0.0, 1.0, 1.5])
    np.testing.assert_allclose(cut.right_rad_per_s, [0.0, 2.0, 3.0])
    assert profile.truncated(5.0) is profile


# ---------------------------------------------------------------------------------------------
# bad input: every case must raise InputError naming the file and the field
# ---------------------------------------------------------------------------------------------
GOOD_T = np.array([[0.0, 0.02, 0.04, 0.06]])
GOOD_SPEED = np.array([[0.0, 1.0, 2.0, 3.0]])


def _mat_writer(**fields: np.ndarray) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        content = {"t": GOOD_T, "speed0": GOOD_SPEED, "speed1": GOOD_SPEED}
        content.update(fields)
        scipy.io.savemat(str(path), {k: v for k, v in content.items() if v is not None})

    return write


def _text_writer(text: str) -> Callable[[Path], None]:
    return lambda path: path.write_text(text)


BAD_INPUTS = [
    # (case id, file name, writer, text the message must contain besides the file name)
    ("missing field", "a.mat", _mat_writer(speed1=None), "'speed1'"),
    ("nan speed", "b.mat", _mat_writer(speed0=np.array([[0.0, np.nan, 1.0, 1.0]])), "'speed0'"),
    ("inf time", "c.mat", _mat_writer(t=np.array([[0.0, np.inf, 1.0, 2.0]])), "'t'"),
    ("non-increasing time", "d.mat", _mat_writer(t=np.array([[0.0, 0.02, 0.02, 0.06]])), "'t'"),
    ("negative start time", "e.mat", _mat_writer(t=np.array([[-0.1, 0.02, 0.04, 0.06]])), "'t'"),
    ("wrong length", "f.mat", _mat_writer(speed1=np.array([[0.0, 1.0, 2.0]])), "'speed1'"),
    ("wrong shape", "g.mat", _mat_writer(speed0=np.ones((2, 4))), "'speed0'"),
    ("single sample", "h.mat", _mat_writer(t=np.array([[0.0]]), speed0=np.array([[0.0]]),
                                           speed1=np.array([[0.0]])), "'t'"),
    ("absurd speed", "i.mat", _mat_writer(speed1=np.array([[0.0, 61.0, 0.0, 0.0]])), "'speed1'"),
    ("text field", "j.mat", _mat_writer(speed0=np.array(["abcd"])), "'speed0'"),
    ("empty mat", "k.mat", _text_writer(""), "'t'"),
    ("garbage mat", "l.mat", _text_writer("not a mat file " * 20), "'speed0'"),
    ("empty csv", "m.csv", _text_writer(""), "time_s"),
    ("bad csv header", "n.csv", _text_writer("time,right,left\n0,0,0\n1,0,0\n"), "header"),
    ("csv non-number", "o.csv", _text_writer("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,x,0\n"),
     "'right_rad_per_s'"),
    ("csv nan", "p.csv", _text_writer("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,0,nan\n"),
     "'left_rad_per_s'"),
    ("csv decreasing time", "q.csv",
     _text_writer("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,0,0\n0.5,0,0\n"), "'time_s'"),
    ("csv short row", "r.csv", _text_writer("time_s,right_rad_per_s,left_rad_per_s\n0,0,0\n1,0\n"),
     "row 3"),
    ("csv header only", "s.csv", _text_writer("time_s,right_rad_per_s,left_rad_per_s\n"), "'time_s'"),
    ("unknown suffix", "t.txt", _text_writer("0,0,0\n"), "suffix"),
]


@pytest.mark.parametrize(
    ("file_name", "writer", "field"), [case[1:] for case in BAD_INPUTS], ids=[case[0] for case in BAD_INPUTS]
)
def test_bad_input_raises_one_line_input_error(
    tmp_path: Path, file_name: str, writer: Callable[[Path], None], field: str
) -> None:
    path = tmp_path / file_name
    writer(path)
    with pytest.raises(InputError) as info:
        SprocketSpeedProfile.load(path)
    message = str(info.value)
    assert message.startswith(f"{file_name}: ")
    assert field in message
    assert "\n" not in message


def test_missing_file_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"^nowhere\.mat: file not found"):
        SprocketSpeedProfile.load(tmp_path / "nowhere.mat")


def test_non_increasing_message_format(tmp_path: Path) -> None:
    path = tmp_path / "Fig_15_speeds.mat"
    _mat_writer(t=np.array([[0.0, 0.02, 0.02, 0.06]]))(path)
    with pytest.raises(InputError) as info:
        SprocketSpeedProfile.load(path)
    assert str(info.value).startswith(
        "Fig_15_speeds.mat: field 't' must be strictly increasing (sample 2 = 0.02 <= sample 1 = 0.02)"
    )


def test_speed_limit_constant() -> None:
    assert MAX_ABS_SPROCKET_SPEED_RAD_PER_S == 60.0
    t = np.array([0.0, 1.0])
    SprocketSpeedProfile(t, np.array([0.0, 60.0]), np.array([0.0, -60.0]), "edge")
    with pytest.raises(InputError, match="'left_rad_per_s'"):
        SprocketSpeedProfile(t, np.zeros(2), np.array([0.0, -60.5]), "edge")


# ---------------------------------------------------------------------------------------------
# controller map
# ---------------------------------------------------------------------------------------------
@needs_recorded
def test_default_controller_map_reproduced_from_records(
    fig15: SprocketSpeedProfile, fig18: SprocketSpeedProfile
) -> None:
    from_fig15 = derive_controller_map(fig15, 0.5, 1.0, FIG15_WINDOW_S)
    from_fig18 = derive_controller_map(
        fig18, 0.0, 1.0, FIG18_WINDOW_S, rolling_radius_m=from_fig15.rolling_radius_m
    )
    # r = 0.5 / mean((9.8778 + 1.7009) / 2) = 0.5 / 5.7893 = 0.08637 m
    assert from_fig15.rolling_radius_m == pytest.approx(0.5 / ((9.8778 + 1.7009) / 2), rel=1e-4)
    assert from_fig15.track_width_m == pytest.approx(0.7062, rel=1e-3)
    assert from_fig18.track_width_m == pytest.approx(0.6936, rel=1e-3)
    mean_width_m = (from_fig15.track_width_m + from_fig18.track_width_m) / 2
    assert DEFAULT_CONTROLLER_MAP.rolling_radius_m == pytest.approx(from_fig15.rolling_radius_m, rel=5e-3)
    assert DEFAULT_CONTROLLER_MAP.track_width_m == pytest.approx(mean_width_m, rel=5e-3)


def test_derive_controller_map_needs_radius_for_pivot_turn() -> None:
    profile = SprocketSpeedProfile(np.array([0.0, 10.0]), np.full(2, 4.0), np.full(2, -4.0), "pivot")
    with pytest.raises(ValueError, match="rolling_radius_m"):
        derive_controller_map(profile, 0.0, 1.0, (0.0, 10.0))
    derived = derive_controller_map(profile, 0.0, 1.0, (0.0, 10.0), rolling_radius_m=0.1)
    assert derived.track_width_m == pytest.approx(0.8)


def test_wheel_speeds_formula() -> None:
    controller = ControllerMap(rolling_radius_m=0.1, track_width_m=0.6)
    # right = (0.5 + 1 * 0.3) / 0.1 = 8, left = (0.5 - 0.3) / 0.1 = 2
    right, left = controller.wheel_speeds(0.5, 1.0)
    assert (right, left) == (pytest.approx(8.0), pytest.approx(2.0))
    v, omega = no_slip_kinematics(right, left, 0.1, 0.6)
    assert (v, omega) == (pytest.approx(0.5), pytest.approx(1.0))


# ---------------------------------------------------------------------------------------------
# commanded profiles
# ---------------------------------------------------------------------------------------------
def test_commanded_step_profile() -> None:
    profile = SprocketSpeedProfile.commanded([CommandStep(t_s=3.0, v_m_per_s=0.5, omega_rad_per_s=1.0)], end_s=10.0)
    assert profile.time_s[0] == 0.0 and profile.end_s == pytest.approx(10.0)
    assert np.allclose(np.diff(profile.time_s), 0.01)
    before = profile.time_s < 3.0 - 1e-9
    assert np.all(profile.right_rad_per_s[before] == 0.0) and np.all(profile.left_rad_per_s[before] == 0.0)
    right, left = profile.at(5.0)
    difference = right - left  # = B_eff / r_eff = 0.69992 / 0.0863657 = 8.104 rad/s per rad/s
    assert difference == pytest.approx(8.1, abs=0.05)
    assert (right + left) / 2 == pytest.approx(0.5 / DEFAULT_CONTROLLER_MAP.rolling_radius_m)


def test_commanded_ramp_values() -> None:
    segments = [CommandRamp(1.0, 3.0, 0.0, 1.0, 0.0, -0.5), CommandStep(5.0, 0.2, 0.0)]
    v, omega = commanded_velocity(segments, np.array([0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 9.0]))
    np.testing.assert_allclose(v, [0.0, 0.0, 0.5, 1.0, 1.0, 0.2, 0.2])
    np.testing.assert_allclose(omega, [0.0, 0.0, -0.25, -0.5, -0.5, 0.0, 0.0])
    profile = SprocketSpeedProfile.commanded(segments, dt_s=0.05)
    assert profile.end_s == pytest.approx(10.0)  # 5 s after the last command


def test_commanded_rejects_overlap() -> None:
    with pytest.raises(ValueError, match="overlap"):
        commanded_velocity([CommandRamp(1.0, 3.0, 0, 1, 0, 0), CommandStep(2.0, 0, 0)], [0.0])


# ---------------------------------------------------------------------------------------------
# first-order filter
# ---------------------------------------------------------------------------------------------
def test_filter_step_response() -> None:
    tau_s = 1.0 / (2 * math.pi * 50.0)
    profile = SprocketSpeedProfile(
        np.array([0.0, 1e-15]), np.array([0.0, 5.0]), np.array([0.0, -2.0]), "step"
    )  # a step of 5 / -2 rad/s at t = 0+
    filtered = profile.filtered()
    assert filtered.time_constant_s == pytest.approx(3.1831e-3, rel=1e-4)
    t = np.array([1e-3, tau_s, 5e-3, 0.02, 0.1])
    right, left = filtered.speed(t)
    np.testing.assert_allclose(right, 5.0 * (1.0 - np.exp(-t / tau_s)), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(left, -2.0 * (1.0 - np.exp(-t / tau_s)), rtol=1e-9, atol=1e-10)
    angle_right, _ = filtered.angle(t)
    np.testing.assert_allclose(angle_right, 5.0 * (t - tau_s * (1.0 - np.exp(-t / tau_s))), rtol=1e-9, atol=1e-12)


def test_filter_initial_state_is_reference() -> None:
    profile = SprocketSpeedProfile(np.array([0.5, 1.0]), np.array([3.0, 3.0]), np.array([-1.0, 2.0]), "const")
    filtered = profile.filtered()
    assert filtered.speed(0.0) == (3.0, -1.0)
    assert filtered.angle(0.4) == (pytest.approx(1.2), pytest.approx(-0.4))


def _numerical_filter(profile: SprocketSpeedProfile, t_eval_s: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """Integrate [w_R, w_L, theta_R, theta_L] with tight tolerances, knot by knot."""
    gain = 2 * math.pi * cutoff_hz

    def rhs(t: float, state: np.ndarray) -> np.ndarray:
        reference = np.array(profile.at(t))
        return np.concatenate([(reference - state[:2]) * gain, state[:2]])

    knots = np.union1d(profile.time_s, [0.0, t_eval_s[-1]])
    knots = knots[knots <= t_eval_s[-1]]
    state = np.array([*profile.at(0.0), 0.0, 0.0])
    result = np.empty((4, t_eval_s.size))
    for t0, t1 in zip(knots[:-1], knots[1:]):  # restart at every kink of the reference
        inside = (t_eval_s >= t0) & (t_eval_s < t1)
        times = np.append(t_eval_s[inside], t1)
        solution = solve_ivp(rhs, (t0, t1), state, method="DOP853", rtol=1e-13, atol=1e-13, t_eval=times)
        result[:, inside] = solution.y[:, :-1]
        state = solution.y[:, -1]
    result[:, t_eval_s == knots[-1]] = state[:, None]
    return result


def test_filter_matches_numerical_integration() -> None:
    rng = np.random.default_rng(1)
    time_s = np.concatenate([[0.1], 0.1 + np.cumsum(rng.uniform(0.003, 0.03, 12))])
    profile = SprocketSpeedProfile(time_s, rng.uniform(-10, 10, 13), rng.uniform(-10, 10, 13), "random")
    t_eval_s = np.linspace(0.0, time_s[-1] + 0.02, 97)
    expected = _numerical_filter(profile, t_eval_s, 50.0)
    filtered = profile.filtered(50.0)
    speed_right, speed_left = filtered.speed(t_eval_s)
    angle_right, angle_left = filtered.angle(t_eval_s)
    scale_speed = np.max(np.abs(expected[:2]))
    scale_angle = np.max(np.abs(expected[2:]))
    np.testing.assert_allclose(speed_right, expected[0], rtol=1e-9, atol=1e-9 * scale_speed)
    np.testing.assert_allclose(speed_left, expected[1], rtol=1e-9, atol=1e-9 * scale_speed)
    np.testing.assert_allclose(angle_right, expected[2], rtol=1e-9, atol=1e-9 * scale_angle)
    np.testing.assert_allclose(angle_left, expected[3], rtol=1e-9, atol=1e-9 * scale_angle)


def test_filter_rejects_negative_time() -> None:
    profile = SprocketSpeedProfile(np.array([0.0, 1.0]), np.zeros(2), np.zeros(2), "zero")
    with pytest.raises(ValueError):
        profile.filtered().speed(-0.1)


# ---------------------------------------------------------------------------------------------
# kinematics
# ---------------------------------------------------------------------------------------------
def test_kinematic_trajectory_circle() -> None:
    # r = 0.1, B = 0.5, right 6, left 4 rad/s: v = 0.5 m/s, omega = 0.4 rad/s, radius 1.25 m
    profile = SprocketSpeedProfile(np.array([0.0, 10.0]), np.full(2, 6.0), np.full(2, 4.0), "circle")
    trajectory = integrate_kinematic_trajectory(profile, 0.1, 0.5, dt_s=1e-3)
    t = trajectory.time_s
    np.testing.assert_allclose(trajectory.yaw_rad, 0.4 * t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(trajectory.x_m, 1.25 * np.sin(0.4 * t), atol=1e-6)
    np.testing.assert_allclose(trajectory.y_m, 1.25 * (1 - np.cos(0.4 * t)), atol=1e-6)

"""Unit tests of bunker_exudyn.studies.analysis.agreement against hand-computed values."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bunker_exudyn.studies.analysis.agreement import (
    ALLOWED_UNIT_SUFFIXES, ReferenceFileError, SignalComparison, compare_signals, load_reference_csv,
    pearson_correlation, split_unit, theil_inequality_coefficient)


# ---------------------------------------------------------------------------------------------
# Theil inequality coefficient, eq. (6)
# ---------------------------------------------------------------------------------------------
def test_tic_hand_example() -> None:
    # y = [1, 2, 3], y_m = [1, 2, 4]:
    #   sum (y - y_m)^2 = 0 + 0 + 1 = 1              -> sqrt = 1
    #   sum y^2   = 1 + 4 + 9  = 14                   -> sqrt(14) = 3.741657
    #   sum y_m^2 = 1 + 4 + 16 = 21                   -> sqrt(21) = 4.582576
    #   TIC = 1 / (sqrt(14) + sqrt(21)) = 1 / 8.324233 = 0.120131
    expected = 1.0 / (math.sqrt(14.0) + math.sqrt(21.0))
    assert theil_inequality_coefficient([1, 2, 3], [1, 2, 4]) == pytest.approx(expected, rel=1e-15)
    assert expected == pytest.approx(0.120131, abs=1e-6)


def test_tic_limits() -> None:
    y = np.array([0.3, -1.0, 2.5, 4.0])
    assert theil_inequality_coefficient(y, y) == 0.0  # identical
    # opposite: sqrt(sum (2y)^2) / (2 sqrt(sum y^2)) = 1 exactly
    assert theil_inequality_coefficient(y, -y) == 1.0
    # against zero: sqrt(sum y^2) / (sqrt(sum y^2) + 0) = 1
    assert theil_inequality_coefficient(y, np.zeros(4)) == 1.0
    assert theil_inequality_coefficient(np.zeros(4), y) == 1.0
    assert theil_inequality_coefficient(np.zeros(3), np.zeros(3)) == 0.0  # both zero: identical


def test_tic_scale_example() -> None:
    # y = 2 y_m: sqrt(sum y_m^2) / (2 sqrt(sum y_m^2) + sqrt(sum y_m^2)) = 1/3
    assert theil_inequality_coefficient([2.0, 4.0], [1.0, 2.0]) == pytest.approx(1.0 / 3.0, rel=1e-15)


@pytest.mark.parametrize(
    ("simulated", "measured"),
    [([1.0, np.nan], [1.0, 2.0]), ([1.0, 2.0], [np.inf, 2.0]), ([1.0, 2.0], [1.0, 2.0, 3.0]), ([], [])],
    ids=["nan", "inf", "length mismatch", "empty"],
)
def test_tic_rejects_bad_input(simulated: list[float], measured: list[float]) -> None:
    with pytest.raises(ValueError):
        theil_inequality_coefficient(simulated, measured)


# ---------------------------------------------------------------------------------------------
# compare_signals
# ---------------------------------------------------------------------------------------------
def test_compare_signals_hand_example() -> None:
    # same time base; errors e = [0, 0, 1, -1]
    t = [0.0, 1.0, 2.0, 3.0]
    result = compare_signals(t, [1.0, 2.0, 4.0, 3.0], t, [1.0, 2.0, 3.0, 4.0], name="x")
    assert isinstance(result, SignalComparison)
    assert result.name == "x"
    assert result.n_samples == 4 and result.t_start_s == 0.0 and result.t_end_s == 3.0
    # RMSE = sqrt((0 + 0 + 1 + 1) / 4) = sqrt(0.5)
    assert result.rmse == pytest.approx(math.sqrt(0.5), rel=1e-15)
    assert result.max_abs_error == 1.0
    # TIC = sqrt(2) / (sqrt(30) + sqrt(30)) = sqrt(2) / (2 sqrt(30))
    assert result.tic == pytest.approx(math.sqrt(2.0) / (2.0 * math.sqrt(30.0)), rel=1e-14)
    # Pearson: means 2.5 / 2.5; deviations a = [-1.5, -0.5, 1.5, 0.5], b = [-1.5, -0.5, 0.5, 1.5]
    # sum ab = 2.25 + 0.25 + 0.75 + 0.75 = 4; sum a^2 = sum b^2 = 5 -> r = 4 / 5 = 0.8
    assert result.correlation == pytest.approx(0.8, rel=1e-14)


def test_compare_signals_interpolates_simulation_on_overlap() -> None:
    # simulation y = 2 t on [0, 2.5] (linear, so interpolation is exact); reference on [1, 4]
    t_sim = np.linspace(0.0, 2.5, 6)
    t_ref = np.array([1.0, 1.7, 2.2, 3.0, 4.0])
    y_ref = 2.0 * t_ref + np.array([0.0, 0.1, -0.2, 9.0, 9.0])  # last two outside the overlap
    result = compare_signals(t_sim, 2.0 * t_sim, t_ref, y_ref)
    assert result.n_samples == 3
    assert (result.t_start_s, result.t_end_s) == (1.0, 2.2)
    assert result.max_abs_error == pytest.approx(0.2, rel=1e-12)
    # RMSE = sqrt((0 + 0.01 + 0.04) / 3)
    assert result.rmse == pytest.approx(math.sqrt(0.05 / 3.0), rel=1e-12)


def test_compare_signals_different_sampling_rates() -> None:
    # sine of 0.5 Hz, simulation sampled at 100 Hz, reference at 37 Hz. Linear interpolation
    # error <= h^2 max|y''| / 8 = 0.01^2 * (2 pi 0.5)^2 / 8 = 1.23e-4, so TIC < ~1e-4.
    t_sim = np.arange(0.0, 10.0 + 1e-12, 0.01)
    t_ref = np.arange(0.0, 10.0, 1.0 / 37.0)
    omega = 2.0 * math.pi * 0.5
    result = compare_signals(t_sim, np.sin(omega * t_sim), t_ref, np.sin(omega * t_ref))
    assert result.tic < 1e-4
    assert result.max_abs_error <= 0.01**2 * omega**2 / 8 + 1e-12
    assert result.correlation == pytest.approx(1.0, abs=1e-7)


def test_correlation_of_constant_signal_is_nan() -> None:
    assert math.isnan(pearson_correlation([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]))
    assert pearson_correlation([1.0, 2.0, 3.0], [3.0, 2.0, 1.0]) == pytest.approx(-1.0)
    result = compare_signals([0.0, 1.0], [1.0, 1.0], [0.0, 1.0], [1.0, 1.0])
    assert result.tic == 0.0 and math.isnan(result.correlation)


def test_compare_signals_needs_overlap() -> None:
    with pytest.raises(ValueError, match="overlap"):
        compare_signals([0.0, 1.0], [0.0, 1.0], [2.0, 3.0], [0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# reference CSV files
# ---------------------------------------------------------------------------------------------
def test_split_unit_longest_suffix() -> None:
    assert split_unit("yaw_rate_rad_per_s") == ("yaw_rate", "rad_per_s")
    assert split_unit("ax_m_per_s2") == ("ax", "m_per_s2")
    assert split_unit("vx_m_per_s") == ("vx", "m_per_s")
    assert split_unit("delay_s") == ("delay", "s")
    assert split_unit("force_N") == ("force", "N")
    assert split_unit("speed") is None
    assert split_unit("_m") is None
    assert "_Pa" in ALLOWED_UNIT_SUFFIXES


def test_load_reference_csv(tmp_path: Path) -> None:
    path = tmp_path / "ref.csv"
    path.write_text("time_s,yaw_rate_rad_per_s,vx_m_per_s\n0,0.0,0.5\n0.1,0.9,0.49\n\n0.2,1.0,0.5\n")
    reference = load_reference_csv(path)
    np.testing.assert_array_equal(reference.time_s, [0.0, 0.1, 0.2])
    assert set(reference.signals) == {"yaw_rate", "vx"}
    unit, values = reference.signals["yaw_rate"]
    assert unit == "rad_per_s"
    np.testing.assert_array_equal(values, [0.0, 0.9, 1.0])
    time_s, signals = reference  # also unpacks as (time, dict)
    assert signals["vx"][0] == "m_per_s"


BAD_REFERENCES = [
    # (case id, file content, text the message must contain besides the file name)
    ("missing time column", "t,yaw_rad\n0,1\n1,2\n", "'time_s'"),
    ("non-increasing time", "time_s,yaw_rad\n0,1\n1,2\n1,3\n", "'time_s'"),
    ("nan", "time_s,yaw_rad\n0,1\n1,nan\n", "'yaw_rad'"),
    ("unknown unit", "time_s,yaw_rad,speed_kmh\n0,1,2\n1,2,3\n", "'speed_kmh'"),
    ("no unit", "time_s,speed\n0,1\n1,2\n", "'speed'"),
    ("not a number", "time_s,x_m\n0,1\n1,abc\n", "'x_m'"),
    ("short row", "time_s,x_m,y_m\n0,1,2\n1,2\n", "row 3"),
    ("empty", "", "empty"),
    ("single row", "time_s,x_m\n0,1\n", "'time_s'"),
]


@pytest.mark.parametrize(
    ("content", "field"), [case[1:] for case in BAD_REFERENCES], ids=[case[0] for case in BAD_REFERENCES]
)
def test_bad_reference_csv(tmp_path: Path, content: str, field: str) -> None:
    path = tmp_path / "bad_ref.csv"
    path.write_text(content)
    with pytest.raises(ReferenceFileError) as info:
        load_reference_csv(path)
    message = str(info.value)
    assert message.startswith("bad_ref.csv: ")
    assert field in message
    assert "\n" not in message
    assert isinstance(info.value, ValueError)


def test_unknown_unit_message_lists_allowed(tmp_path: Path) -> None:
    path = tmp_path / "ref.csv"
    path.write_text("time_s,speed_kmh\n0,1\n1,2\n")
    with pytest.raises(ReferenceFileError, match="allowed: _s, _m, _rad"):
        load_reference_csv(path)


def test_missing_reference_file(tmp_path: Path) -> None:
    with pytest.raises(ReferenceFileError, match="^nothing.csv: file not found"):
        load_reference_csv(tmp_path / "nothing.csv")


def test_lowpass_gain_is_the_squared_butterworth_magnitude() -> None:
    """Forward-backward 2nd-order Butterworth: gain 1 / (1 + (f / f_c)^4) (the squared
    magnitude), zero phase. 0.2 Hz through a 2 Hz cutoff passes (gain 0.9999), 10 Hz is cut to
    1/626; checked on the middle of a 20 s record (the ends carry the filter's start-up)."""
    from bunker_exudyn.studies.analysis.agreement import lowpass
    t = np.arange(0.0, 20.0, 0.01)
    for f_Hz in (0.2, 10.0):
        grid, y = lowpass(t, np.sin(2 * np.pi * f_Hz * t), 2.0)
        middle = (grid > 5.0) & (grid < 15.0)
        expected = 1.0 / (1.0 + (f_Hz / 2.0) ** 4) * np.sin(2 * np.pi * f_Hz * grid[middle])
        assert np.max(np.abs(y[middle] - expected)) < 2e-3
    with pytest.raises(ValueError, match="cutoff"):
        lowpass(t, np.sin(t), 60.0)

"""Pieces of the stepping API that need no Exudyn run: live filter, commands, IMU errors, slip."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.simulation.commands import DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.drive_filter import FilteredSpeeds, LiveFilteredSpeeds
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.physics.skid_steer import track_slip
from bunker_exudyn.simulation.stepping import CommandLog, ImuErrors, ImuNoise, sprocket_command


def test_live_filter_equals_the_closed_form_filter_of_the_same_steps():
    """Independent truth: FilteredSpeeds of a profile whose steps are 1 ns ramps; the
    difference is of the order of the ramp (1e-9 s x 5 rad/s / tau), tolerance 1e-6."""
    live = LiveFilteredSpeeds(50.0)
    live.set_reference(0.5, 5.0, 3.0)
    live.set_reference(0.7, 5.0, 3.0)  # same value again: no change
    live.set_reference(1.2, -2.0, 4.0)
    eps = 1e-9
    profile = SprocketSpeedProfile(np.array([0, 0.5, 0.5 + eps, 1.2, 1.2 + eps, 3.0]),
                                   np.array([0, 0, 5, 5, -2, -2.0]), np.array([0, 0, 3, 3, 4, 4.0]))
    closed = FilteredSpeeds.from_profile(profile, 50.0)
    for t in (0.0, 0.3, 0.5, 0.501, 0.51, 0.9, 1.2, 1.203, 1.25, 2.0):
        assert live.speed(t) == pytest.approx(closed.speed(t), abs=1e-6)
        assert live.angle(t) == pytest.approx(closed.angle(t), abs=1e-6)
    assert live.reference(1.0) == (5.0, 3.0)
    assert live.reference(0.1) == (0.0, 0.0)


def test_live_filter_first_order_step_response():
    """w(t) = u (1 - exp(-t/tau)) after a step at 0 with tau = 1/(2 pi f_c)."""
    live = LiveFilteredSpeeds(10.0)
    live.set_reference(0.0, 2.0, -1.0)
    tau = 1.0 / (2.0 * math.pi * 10.0)
    for t in (0.001, 0.01, 0.05):
        right, left = live.speed(t)
        assert right == pytest.approx(2.0 * (1.0 - math.exp(-t / tau)), rel=1e-12)
        assert left == pytest.approx(-1.0 * (1.0 - math.exp(-t / tau)), rel=1e-12)
        assert live.angle(t)[0] == pytest.approx(2.0 * (t - tau * (1.0 - math.exp(-t / tau))), rel=1e-9)


def test_live_filter_rejects_going_back_in_time_and_bad_queries():
    live = LiveFilteredSpeeds(50.0)
    live.set_reference(1.0, 1.0, 1.0)
    live.set_reference(1.0, 2.0, 2.0)  # same instant: the newer wins
    assert live.reference(1.5) == (2.0, 2.0)
    with pytest.raises(ValueError, match="before the last"):
        live.set_reference(0.5, 0.0, 0.0)
    with pytest.raises(ValueError, match="finite and >= 0"):
        live.speed(-1.0)
    with pytest.raises(ValueError, match="cutoff_hz"):
        LiveFilteredSpeeds(0.0)


def test_sprocket_command_forms_and_limits():
    right, left, v, omega = sprocket_command(v_m_per_s=0.5, omega_rad_per_s=1.0)
    exp_r, exp_l = DEFAULT_CONTROLLER_MAP.wheel_speeds(0.5, 1.0)
    assert (right, left, v, omega) == pytest.approx((exp_r, exp_l, 0.5, 1.0))
    right, left, v, omega = sprocket_command(sprocket_rad_per_s=(3.0, -2.0))
    assert (right, left) == (3.0, -2.0) and math.isnan(v) and math.isnan(omega)
    for kwargs, match in (({}, "either"), ({"sprocket_rad_per_s": (1, 1), "v_m_per_s": 1.0}, "either"),
                          ({"sprocket_rad_per_s": (61.0, 0.0)}, "right sprocket"),
                          ({"sprocket_rad_per_s": (0.0, float("nan"))}, "left sprocket"),
                          ({"sprocket_rad_per_s": 3.0}, "two numbers"),
                          ({"v_m_per_s": 5.5}, "v_m_per_s"), ({"omega_rad_per_s": -11.0}, "omega_rad_per_s")):
        with pytest.raises(ValueError, match=match):
            sprocket_command(**kwargs)


def test_command_log_holds_each_command_until_the_next():
    log = CommandLog()
    log.add(0.0, 1.0, 2.0, 0.1, 0.2)
    log.add(0.5, 3.0, 4.0, math.nan, math.nan)
    log.add(0.5, 5.0, 6.0, 0.3, 0.4)  # same instant replaces
    ch = log.channels(np.array([0.0, 0.25, 0.5, 0.75]))
    assert ch["inputs/command_sprocket_speed_right_rad_per_s"].tolist() == [1.0, 1.0, 5.0, 5.0]
    assert ch["inputs/command_omega_rad_per_s"].tolist() == [0.2, 0.2, 0.4, 0.4]


def test_imu_errors_zero_model_is_the_identity_and_noise_has_its_sigma():
    a, w = np.array([0.1, 0.2, 9.81]), np.array([0.0, 0.0, 1.0])
    ideal = ImuErrors(ImuNoise())
    assert all(np.array_equal(x, y) for x, y in zip(ideal.measure(0.0, a, w), (a, w)))
    noisy = ImuErrors(ImuNoise(gyro_white_rad_per_s=0.02, accel_bias_m_per_s2=(0.1, 0.0, 0.0), seed=3))
    samples = np.array([noisy.measure(0.01 * k, a, w)[1] - w for k in range(4000)])
    # std of 4000 samples: relative standard error 1.1 %, tolerance 5 % (4.5 sigma)
    assert samples.std(axis=0) == pytest.approx([0.02] * 3, rel=0.05)
    assert noisy.measure(50.0, a, w)[0][0] == pytest.approx(a[0] + 0.1)
    again = ImuErrors(ImuNoise(gyro_white_rad_per_s=0.02, accel_bias_m_per_s2=(0.1, 0.0, 0.0), seed=3))
    assert np.array_equal(again.measure(0.0, a, w)[1] - w, samples[0])  # same seed, same noise


def test_imu_bias_random_walk_grows_with_the_square_root_of_time():
    """Var(b(T)) = sigma^2 T for a random walk; 400 walks of T = 4 s, tolerance 20 % (> 2.8 sigma
    of the variance estimate, 7 %)."""
    finals = []
    for seed in range(400):
        imu = ImuErrors(ImuNoise(gyro_bias_walk_rad_per_s_per_sqrt_s=0.01, seed=seed))
        for k in range(41):
            _, w = imu.measure(0.1 * k, np.zeros(3), np.zeros(3))
        finals.append(w)
    assert np.var(np.array(finals), axis=0) == pytest.approx([0.01 ** 2 * 4.0] * 3, rel=0.2)


def test_imu_noise_rejects_bad_values():
    with pytest.raises(ValueError, match="gyro_white"):
        ImuNoise(gyro_white_rad_per_s=-1.0)
    with pytest.raises(ValueError, match="accel_bias"):
        ImuNoise(accel_bias_m_per_s2=(0.0, 1.0))


def test_track_slip_definition():
    # straight, v = 0.9 r omega: slip 0.1 on both tracks
    assert track_slip(0.9, 0.0, 0.3, 0.1, 10.0) == pytest.approx(0.1)
    # pure yaw about the centre: the left track (y > 0) moves backward at omega y
    assert track_slip(0.0, 1.0, 0.3, 0.1, -3.0) == pytest.approx(1.0 - (-0.3) / (-0.3))
    assert math.isnan(track_slip(0.1, 0.0, 0.3, 0.1, 0.0))
    assert track_slip(np.array([0.5, 1.0]), 0.0, 0.3, 0.1, 10.0) == pytest.approx([0.5, 0.0])

"""The reduced planar model against independent truths: closed-form steady states (solved here
with a root finder, not by the integrator), symmetry, dissipation, step-size convergence."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from bunker_exudyn.simulation.inputs import SprocketSpeedProfile
from bunker_exudyn.model.reduced import (
    PlanarState, ReducedParameters, ReducedParametersError, damping_coefficient, implicit_step, track_forces)
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation, simulate_profile

P = ReducedParameters(mass_kg=180.0, yaw_inertia_kg_m2=15.0, rolling_radius_m=0.0856, track_gauge_m=0.574,
                      contact_length_m=0.75, friction_coefficient=0.9, slip_speed_scale_m_per_s=0.02,
                      lateral_resistance_factor=0.7, rolling_resistance_coefficient=0.03, terrain="test")


def _run_constant(belt_right: float, belt_left: float, seconds: float, h: float = 0.01, p=P) -> PlanarState:
    state = PlanarState()
    for _ in range(int(round(seconds / h))):
        implicit_step(state, h, belt_right, belt_left, p)
    return state


def test_straight_steady_speed_balances_rolling_resistance():
    """2 W mu(s) = f_r m g u / hypot(u, 0.05) with u = V - s: root-found slip speed s."""
    v_belt = 0.5
    w = 0.5 * P.mass_kg * P.gravity_m_per_s2

    def balance(s):
        u = v_belt - s
        mu = P.friction_coefficient * (1 - math.exp(-s / P.slip_speed_scale_m_per_s))
        return 2 * w * mu - P.rolling_resistance_coefficient * P.mass_kg * P.gravity_m_per_s2 * u / math.hypot(u, 0.05)

    s = brentq(balance, 1e-9, 0.4)
    state = _run_constant(v_belt, v_belt, 5.0)
    assert state.u_m_per_s == pytest.approx(v_belt - s, abs=1e-9)
    assert state.r_rad_per_s == pytest.approx(0.0, abs=1e-12) and state.v_m_per_s == 0.0


def test_pivot_turn_steady_yaw_rate_balances_the_turning_resistance():
    """u = 0 by symmetry; moment balance -sum y F_x = k_lat (L/4)^2 r sum c, root-found in r."""
    vb = 0.3
    half, load = 0.5 * P.track_gauge_m, 0.5 * P.mass_kg * P.gravity_m_per_s2

    def moment(r):
        s_y = 0.25 * r * P.contact_length_m
        c = damping_coefficient(vb - r * half, s_y, load, P)  # right track: s_x = V - (0 + r y_R), y_R = -B/2
        return 2 * half * c * (vb - r * half) - P.lateral_resistance_factor * 2 * c * (0.25 * P.contact_length_m) ** 2 * r

    r_expected = brentq(moment, 1e-6, vb / half)
    state = _run_constant(vb, -vb, 5.0)
    assert state.r_rad_per_s == pytest.approx(r_expected, rel=1e-8)
    assert state.u_m_per_s == pytest.approx(0.0, abs=1e-12)
    forces = track_forces(state, vb, -vb, P)
    assert forces.yaw_moment_N_m == pytest.approx(0.0, abs=1e-6)  # the integrator's equilibrium is the law's


def test_mirrored_input_gives_the_mirrored_motion():
    a = _run_constant(0.6, 0.2, 3.0)
    b = _run_constant(0.2, 0.6, 3.0)
    assert (b.u_m_per_s, b.r_rad_per_s, b.y_m, b.yaw_rad) == pytest.approx(
        (a.u_m_per_s, -a.r_rad_per_s, -a.y_m, -a.yaw_rad), abs=1e-12)


def test_rest_stays_at_rest_and_coasting_dissipates_energy():
    assert _run_constant(0.0, 0.0, 1.0) == PlanarState()
    state = PlanarState(u_m_per_s=1.0, v_m_per_s=0.2, r_rad_per_s=0.5)
    energies = []
    for _ in range(200):
        implicit_step(state, 0.01, 0.0, 0.0, P)  # belts held: friction only
        energies.append(0.5 * P.mass_kg * (state.u_m_per_s ** 2 + state.v_m_per_s ** 2)
                        + 0.5 * P.yaw_inertia_kg_m2 * state.r_rad_per_s ** 2)
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] < 1e-6


def test_first_order_convergence_in_the_internal_step():
    """A step-steer input at h = 20, 10, 5, 2.5 ms against h = 0.3125 ms. The response to a
    belt-speed step has a time constant m / c of about 2 ms, so the error lives in the first
    tens of ms after a step: measured RMS error over the 3 s (the TIC-relevant norm) at the
    default 10 ms is 3.2 % of the RMS yaw rate (accepted: 5 %); the error halves with h once h is small
    (first-order method; ratio 1.6-2.4 accepted); the steady state does not depend on h."""
    profile = SprocketSpeedProfile(np.array([0.0, 0.5, 0.51, 3.0]), np.array([0, 0, 8.0, 8.0]),
                                   np.array([0, 0, 3.0, 3.0]))
    steps = (0.02, 0.01, 0.005, 0.0025, 0.00125)
    runs = {h: simulate_profile(P, profile, 3.0, max_step_s=h) for h in steps + (0.0003125,)}
    t = np.linspace(0.0, 3.0, 3001)

    def yaw(h):
        r = runs[h]
        return np.interp(t, r["time_s"], r["chassis/angular_velocity_rad_per_s"][:, 2])

    fine = yaw(0.0003125)
    rms = float(np.sqrt(np.mean(fine ** 2)))
    errors = [float(np.sqrt(np.mean((yaw(h) - fine) ** 2))) for h in steps]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios[-2:] > 1.6) & (ratios[-2:] < 2.4)), (errors, ratios)
    assert errors[1] < 0.05 * rms, (errors, rms)
    assert yaw(0.02)[-1] == pytest.approx(fine[-1], rel=1e-6)


def test_damping_coefficient_is_continuous_at_zero_slip():
    load = 900.0
    limit = damping_coefficient(0.0, 0.0, load, P)
    assert limit == pytest.approx(load * P.friction_coefficient / P.slip_speed_scale_m_per_s)
    for s in (1e-9, 1e-8, 2e-8, 1e-7):
        assert damping_coefficient(s, 0.0, load, P) == pytest.approx(limit, rel=1e-5)


def test_observation_and_result_use_the_full_model_channel_names():
    sim = ReducedSimulation(P, (1.0, 2.0, 0.5))
    for _ in range(50):
        sim.step(0.02, v_m_per_s=0.5, omega_rad_per_s=0.4)
    obs = sim.observe()
    assert obs.time_s == pytest.approx(1.0)
    assert obs.forward_speed_m_per_s > 0.3 and obs.yaw_rate_rad_per_s > 0.2
    assert obs.velocity_m_per_s[:2] == pytest.approx(
        [obs.forward_speed_m_per_s * math.cos(obs.yaw_rad) - obs.velocity_vehicle_m_per_s[1] * math.sin(obs.yaw_rad),
         obs.forward_speed_m_per_s * math.sin(obs.yaw_rad) + obs.velocity_vehicle_m_per_s[1] * math.cos(obs.yaw_rad)])
    result = sim.result()
    for name in ("time_s", "chassis/position_m", "chassis/velocity_vehicle_m_per_s", "chassis/angular_velocity_rad_per_s",
                 "imu/specific_force_m_per_s2", "inputs/sprocket_speed_right_rad_per_s", "left/sprocket_torque_N_m",
                 "inputs/command_v_m_per_s"):
        assert len(result[name]) == len(result["time_s"]) == 101, name  # 10 ms records
    assert result["chassis/position_m"][0] == pytest.approx([1.0, 2.0, 0.0])
    # the yaw rate is the time derivative of the recorded heading (semi-implicit Euler: exact sum)
    assert np.diff(result["chassis/rpy_rad"][:, 2]) == pytest.approx(0.01 * result["chassis/angular_velocity_rad_per_s"][1:, 2], abs=1e-12)


def test_parameter_file_round_trip_and_errors(tmp_path):
    path = P.to_toml(tmp_path / "p.toml", header="test\nsecond line")
    assert ReducedParameters.from_toml(path) == P
    text = path.read_text()
    cases = {
        "bad.toml": (text.replace("friction_coefficient = 0.9", "friction_coefficient = -1.0"),
                     "friction_coefficient = -1.0 outside"),
        "unknown.toml": (text + "frictoin = 1.0\n", "unknown key reduced_model.frictoin"),
        "missing.toml": (text.replace("mass_kg = 180.0\n", ""), "reduced_model.mass_kg missing"),
        "notable.toml": ("schema_version = 1\n", r"table \[reduced_model\] missing"),
        "broken.toml": ("[reduced_model\n", "not a readable TOML file"),
        "string.toml": (text.replace("mass_kg = 180.0", 'mass_kg = "heavy"'), "mass_kg = 'heavy' outside"),
    }
    for name, (content, match) in cases.items():
        (tmp_path / name).write_text(content)
        with pytest.raises(ReducedParametersError, match=match) as info:
            ReducedParameters.from_toml(tmp_path / name)
        assert str(info.value).startswith(name) and "\n" not in str(info.value)
    with pytest.raises(ReducedParametersError, match="file not found"):
        ReducedParameters.from_toml(tmp_path / "nosuch.toml")
    with pytest.raises(ReducedParametersError, match="yaw_inertia_kg_m2"):
        replace(P, yaw_inertia_kg_m2=float("nan"))


def test_reverse_traction_factor_makes_a_pivot_drift():
    """kappa_rev > 1: the reversing track grips better, the forward-driving one slips more, so
    a pivot turn drifts backward (as the full model's fig18 does); kappa_rev = 1: no drift."""
    assert _run_constant(0.3, -0.3, 3.0).u_m_per_s == pytest.approx(0.0, abs=1e-12)
    drifting = _run_constant(0.3, -0.3, 3.0, p=replace(P, reverse_traction_factor=1.2))
    assert drifting.u_m_per_s < -1e-3
    # mirrored pivot: the same backward drift, the opposite yaw
    mirrored = _run_constant(-0.3, 0.3, 3.0, p=replace(P, reverse_traction_factor=1.2))
    assert mirrored.u_m_per_s == pytest.approx(drifting.u_m_per_s, abs=1e-12)
    assert mirrored.r_rad_per_s == pytest.approx(-drifting.r_rad_per_s, abs=1e-12)

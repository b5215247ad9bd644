"""Unit tests of bunker_exudyn.physics.laws and .closed_form.

Paper: Febbraro et al., Comput. Electron. Agric. 230 (2025) 109921, Sec. 2.4.
Closed forms: docs/terramechanics.md §1-§5 (Bekker 1969, Wong 2001 Ch. 2).
"""
from __future__ import annotations

import math
import timeit

import numpy as np
import pytest

from bunker_exudyn.jit import uncompiled

from bunker_exudyn.physics import closed_form as cf
from bunker_exudyn.physics import laws as L

# Paper's sandy loam as the authors' code uses it (docs/authors_model.md §6.5), b = 0.15 m.
K_SANDY = 52530.0 / 0.15 + 1127970.0
K_R_GROUSER = 1e7 / 0.0185      # Pa/m, grouser points
K_R_FLAT = 1e7 / 0.006          # Pa/m, flat points
N_VALUES = (0.5, 0.9, 1.1, 1.6)
SINKAGES_M = (1e-8, 1e-5, 1e-3, 0.01, 0.05)
RUBBER_STIFFNESSES = (1e5, K_R_GROUSER, K_R_FLAT, 1e12)
COS_VALUES = (1.0, 0.7, 0.05)


# ---------------------------------------------------------------- series split ------------
@pytest.mark.parametrize("n", N_VALUES)
def test_series_split_satisfies_both_equations(n: float) -> None:
    for s in SINKAGES_M:
        for k_r in RUBBER_STIFFNESSES:
            for cos_t in COS_VALUES:
                dz, dl, p = L.series_sinkage_split(s, K_SANDY, n, k_r, cos_t)
                assert 0.0 < dz <= s
                assert abs(dz + dl * cos_t - s) <= 1e-10 * s
                assert abs(K_SANDY * dz ** n - p) <= 1e-10 * p
                assert abs(k_r * dl - p) <= 1e-10 * p


@pytest.mark.parametrize("n", N_VALUES + (0.13, 1.0, 3.0))
def test_series_split_wide_parameter_sweep(n: float) -> None:
    for k_soil in (1e2, 1e6, 1e10):
        for k_r in (1e3, 1e9, 1e14):
            for s in (1e-9, 1e-4, 0.1):
                dz, dl, p = L.series_sinkage_split(s, k_soil, n, k_r, 0.9)
                assert abs(dz + dl * 0.9 - s) <= 1e-10 * s
                assert abs(k_soil * dz ** n - p) <= 1e-10 * p
                assert abs(k_r * dl - p) <= 1e-10 * p


def test_series_split_out_of_contact_is_zero() -> None:
    assert L.series_sinkage_split(0.0, K_SANDY, 0.9, K_R_FLAT, 1.0) == (0.0, 0.0, 0.0)
    assert L.series_sinkage_split(-1e-3, K_SANDY, 0.9, K_R_FLAT, 1.0) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("n", N_VALUES)
def test_series_split_rigid_rubber_is_pure_bekker(n: float) -> None:
    s = 0.02
    p_bekker = L.bekker_pressure(s, 0.15, 52530.0, 1127970.0, n)
    dz, dl, p = L.series_sinkage_split(s, K_SANDY, n, math.inf, 1.0)
    assert (dz, dl) == (s, 0.0)
    assert p == pytest.approx(p_bekker, rel=1e-14)
    dz, dl, p = L.series_sinkage_split(s, K_SANDY, n, 1e16, 1.0)
    assert dz == pytest.approx(s, rel=1e-8)
    assert p == pytest.approx(p_bekker, rel=1e-7)


def test_series_split_rigid_soil_is_pure_rubber() -> None:
    s, cos_t = 1e-3, 0.8
    # Soft rubber on the rigid floor set (k = 1e10, n = 1): pure rubber p = k_r s / cos.
    k_r = 1e6
    dz, dl, p = L.series_sinkage_split(s, 1e10, 1.0, k_r, cos_t)
    assert p == pytest.approx(k_r * s / cos_t, rel=2e-4)
    assert dl == pytest.approx(s / cos_t, rel=2e-4)
    # Linear series, exact: p = s / (1/k + cos/k_r).
    for k_r in (K_R_GROUSER, K_R_FLAT):
        p_exact = s / (1.0 / 1e10 + cos_t / k_r)
        assert L.series_sinkage_split(s, 1e10, 1.0, k_r, cos_t)[2] == pytest.approx(
            p_exact, rel=1e-14)


@pytest.mark.parametrize("n", N_VALUES)
def test_series_split_monotonic(n: float) -> None:
    s_values = np.geomspace(1e-7, 0.1, 200)
    res = np.array([L.series_sinkage_split(s, K_SANDY, n, K_R_GROUSER, 0.9) for s in s_values])
    assert np.all(np.diff(res, axis=0) > 0.0)


@pytest.mark.parametrize("n", N_VALUES + (1.0,))
def test_series_stiffness_matches_finite_difference(n: float) -> None:
    for s in (1e-5, 1e-3, 0.02):
        for k_r in (1e6, K_R_GROUSER):
            h = 1e-6 * s
            fd = (L.series_sinkage_split(s + h, K_SANDY, n, k_r, 0.9)[2]
                  - L.series_sinkage_split(s - h, K_SANDY, n, k_r, 0.9)[2]) / (2 * h)
            assert L.series_stiffness(s, K_SANDY, n, k_r, 0.9) == pytest.approx(fd, rel=1e-6)
    assert L.series_stiffness(0.0, K_SANDY, n, K_R_FLAT, 1.0) == 0.0


# ---------------------------------------------------------------- damping -----------------
def test_series_damping_equals_ramp_response_of_exact_linear_series() -> None:
    """n = 1: exact steady ramp response of two Kelvin-Voigt units in series.

    Internal node dz with s = v t: (c1 + c2/cos) dz' + (k1 + k2/cos) dz = (k2/cos) s +
    (c2/cos) s'. The particular solution gives p = K s + c_ss v; c_ss must equal c_eff.
    """
    k1, c1, k2, c2, cos_t, v = 2e6, 530100.0, K_R_GROUSER, 1e3, 0.8, 0.01
    k2c, c2c = k2 / cos_t, c2 / cos_t
    alpha = k2c * v / (k1 + k2c)
    beta = (c2c * v - (c1 + c2c) * alpha) / (k1 + k2c)
    t = 1.0
    p_exact = k1 * (alpha * t + beta) + c1 * alpha
    k_series = 1.0 / (1.0 / k1 + 1.0 / k2c)
    c_ss = (p_exact - k_series * v * t) / v
    dz = L.series_sinkage_split(v * t, k1, 1.0, k2, cos_t)[0]
    c_eff = L.series_damping(c1, c2, cos_t, dz, k1, 1.0, k2)
    assert c_eff == pytest.approx(c_ss, rel=1e-9)
    assert L.series_pressure(v * t, v, k1, 1.0, c1, k2, c2, cos_t)[0] == pytest.approx(
        p_exact, rel=1e-9)


def test_series_damping_limits() -> None:
    c1, c2 = 530100.0, 1e3
    # Rigid belt: all rate in the soil.
    assert L.series_damping(c1, c2, 1.0, 0.01, K_SANDY, 0.9, math.inf) == pytest.approx(c1)
    # n < 1 at first touch: infinite soil tangent, all rate in the rubber.
    assert L.series_damping(c1, c2, 0.5, 0.0, K_SANDY, 0.9, K_R_FLAT) == pytest.approx(c2 / 0.5)
    # Dissipation consistency: c_eff = c1 w^2 + (c2/cos) (1-w)^2 with w = d(dz)/ds.
    s, n, cos_t = 0.01, 0.9, 0.9
    dz = L.series_sinkage_split(s, K_SANDY, n, 1e7, cos_t)[0]
    h = 1e-7 * s
    w = (L.series_sinkage_split(s + h, K_SANDY, n, 1e7, cos_t)[0]
         - L.series_sinkage_split(s - h, K_SANDY, n, 1e7, cos_t)[0]) / (2 * h)
    expected = c1 * w * w + c2 / cos_t * (1 - w) ** 2
    assert L.series_damping(c1, c2, cos_t, dz, K_SANDY, n, 1e7) == pytest.approx(expected,
                                                                                 rel=1e-6)


def test_series_pressure_static_and_non_negative() -> None:
    args = (K_SANDY, 0.9, 530100.0, K_R_GROUSER, 1e3, 1.0)
    p_static = L.series_sinkage_split(0.01, K_SANDY, 0.9, K_R_GROUSER, 1.0)
    p, dz, dl = L.series_pressure(0.01, 0.0, *args)
    assert (dz, dl, p) == p_static
    assert L.series_pressure(0.01, -100.0, *args)[0] == 0.0
    assert L.series_pressure(0.01, 0.1, *args)[0] > p
    assert L.series_pressure(-0.01, -1.0, *args) == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------- shear -------------------
def test_shear_strength_cap_switching() -> None:
    tan20 = math.tan(math.radians(20.0))
    p = 1e4
    assert L.shear_strength_cap(p, 0.9, 0.0, tan20) == pytest.approx(p * tan20)   # Mohr-Coulomb
    assert L.shear_strength_cap(p, 0.7, 2.2539e6, math.tan(math.radians(44.5))) == \
        pytest.approx(0.7 * p)                                                     # friction
    assert L.shear_strength_cap(p, 0.3, 0.0, tan20) == pytest.approx(0.3 * p)
    assert L.shear_strength_cap(0.0, 0.9, 1e5, tan20) == 0.0
    assert L.shear_strength_cap(-5.0, 0.9, 1e5, tan20) == 0.0


def test_janosi_limits() -> None:
    assert L.janosi_shear_stress(0.0, 1e4, 0.025) == 0.0
    assert L.janosi_shear_stress(10.0, 1e4, 0.025) == pytest.approx(1e4, rel=1e-12)
    assert L.janosi_shear_stress(0.025, 1e4, 0.025) == pytest.approx(1e4 * (1 - math.exp(-1)))
    assert L.janosi_shear_stress(-0.01, 1e4, 0.025) == L.janosi_shear_stress(0.01, 1e4, 0.025)
    # small-j slope tau_max / K
    assert L.janosi_shear_stress(1e-9, 1e4, 0.025) == pytest.approx(1e4 * 1e-9 / 0.025,
                                                                    rel=1e-7)


def test_slip_direction_scaling() -> None:
    c, s = L.slip_direction(0.3, 0.4)
    assert (c, s) == pytest.approx((0.6, 0.8))
    c, s = L.slip_direction(0.003, 0.004)        # |v| = 5 mm/s < 1 cm/s: scaled linearly
    assert (c, s) == pytest.approx((0.3, 0.4))
    assert L.slip_direction(0.0, 0.0) == (0.0, 0.0)
    assert L.slip_direction(0.003, 0.004, v_min=0.001) == pytest.approx((0.6, 0.8))


# ---------------------------------------------------------------- bulldozing --------------
def test_passive_earth_factor() -> None:
    assert L.passive_earth_factor(0.0) == pytest.approx(1.0)
    assert L.passive_earth_factor(math.tan(math.radians(44.5))) == pytest.approx(5.68693,
                                                                                 rel=1e-5)
    assert L.passive_earth_factor(math.tan(math.radians(20.0))) == pytest.approx(2.03961,
                                                                                 rel=1e-5)
    for phi_deg in (5.0, 28.0, 34.0):
        sin_phi = math.sin(math.radians(phi_deg))
        assert L.passive_earth_factor(math.tan(math.radians(phi_deg))) == pytest.approx(
            (1 + sin_phi) / (1 - sin_phi), rel=1e-12)


def test_bulldozing_both_forms() -> None:
    gamma, c, phi = 11000.0, 4830.0, math.radians(20.0)
    n_phi = L.passive_earth_factor(math.tan(phi))
    h = 0.008
    code = L.bulldozing_force_per_length(h, 0.012, gamma, c, n_phi)
    assert code == pytest.approx(cf.rankine_passive_force_per_width(h, gamma, c, phi),
                                 rel=1e-12)
    printed = L.bulldozing_force_per_length(h, 0.012, gamma, c, n_phi, squared=False)
    assert printed == pytest.approx(0.5 * gamma * h * n_phi + 2 * c * h * math.sqrt(n_phi))
    assert printed - code == pytest.approx(0.5 * gamma * n_phi * (h - h * h))
    # cap and out-of-contact
    assert L.bulldozing_force_per_length(0.05, 0.012, gamma, c, n_phi) == \
        L.bulldozing_force_per_length(0.012, 0.012, gamma, c, n_phi)
    assert L.bulldozing_force_per_length(-0.01, 0.012, gamma, c, n_phi) == 0.0


def test_grouser_traction_force() -> None:
    gamma, c, n_phi, p1, w, K = 11000.0, 0.0, 2.03961, 2e4, 0.075, 0.025
    h, jx = 0.01, 0.05
    expected = (0.5 * gamma * h * h * n_phi + p1 * h * n_phi) * w * (1 - math.exp(-jx / K))
    assert L.grouser_traction_force(h, 0.0125, -p1, gamma, c, n_phi, w, -jx, K) == \
        pytest.approx(expected, rel=1e-12)
    assert L.grouser_traction_force(h, 0.0125, p1, gamma, c, n_phi, w, 0.0, K) == 0.0
    assert L.grouser_traction_force(0.02, 0.0125, p1, gamma, c, n_phi, w, jx, K) == \
        L.grouser_traction_force(0.0125, 0.0125, p1, gamma, c, n_phi, w, jx, K)


def test_one_millimetre_rule() -> None:
    assert L.RIGID_SINKAGE_THRESHOLD_M == 1e-3
    assert not L.is_soil_deformed(1e-3, 1.0)          # "lower or equal to 1 mm": off
    assert L.is_soil_deformed(1.0001e-3, 1.0)
    assert L.is_soil_deformed(0.9e-3, 0.8)            # along the face: 1.125 mm
    assert not L.is_soil_deformed(5e-6, 1.0)          # rigid floor: micrometres
    # Rigid floor set with a 50 kPa contact: soil sinkage far below 1 mm.
    dz = L.series_sinkage_split(1e-4, 1e10, 1.0, K_R_GROUSER, 1.0)[0]
    assert not L.is_soil_deformed(dz, 1.0)


def test_switch_helpers() -> None:
    assert L.tanh_switch(0.0) == 0.5
    assert L.tanh_switch(0.01) == pytest.approx(1.0, abs=1e-8)
    assert L.tanh_switch(-0.01) == pytest.approx(0.0, abs=1e-8)
    assert L.speed_ramp(-0.005) == pytest.approx(0.5)
    assert L.speed_ramp(1.0) == 1.0


# ---------------------------------------------------------------- arrays ------------------
def test_array_forms_broadcast_the_one_definition() -> None:
    """The *_array forms are made from the scalar laws (jit.vectorised): they broadcast their
    arguments (here a column against a row), keep the argument order, return one array per
    output with the law's type, and give, element by element, what the uncompiled definition
    gives (so the array form cannot drift from the law)."""
    rng = np.random.default_rng(1)
    s = rng.uniform(-0.01, 0.05, (40, 1))
    cos_t = rng.uniform(0.0, 1.0, (1, 7))
    n = 0.9
    dz, dl, p = L.series_sinkage_split_array(s, K_SANDY, n, K_R_GROUSER, cos_t)
    assert dz.shape == dl.shape == p.shape == (40, 7) and dz.dtype == np.float64
    on = L.is_soil_deformed_array(dz, cos_t)
    assert on.dtype == np.bool_ and on.shape == (40, 7)
    split = uncompiled(L.series_sinkage_split)
    deformed = uncompiled(L.is_soil_deformed)
    for i in range(0, 40, 3):
        for k in range(7):
            assert (dz[i, k], dl[i, k], p[i, k]) == split(s[i, 0], K_SANDY, n, K_R_GROUSER, cos_t[0, k])
            assert on[i, k] == deformed(dz[i, k], cos_t[0, k])
    rate = rng.normal(0.0, 0.05, 30)
    j = rng.uniform(-0.1, 0.1, 30)
    cos_d, sin_d = L.slip_direction_array(rate, j)
    grouser = L.grouser_traction_force_array(s[:30, 0], 0.0125, p[:30, 0], 11000.0, 1e3, 3.2, 0.075, j, 0.025)
    slip, traction = uncompiled(L.slip_direction), uncompiled(L.grouser_traction_force)
    for i in range(30):
        assert (cos_d[i], sin_d[i]) == slip(rate[i], j[i])
        assert grouser[i] == traction(s[i, 0], 0.0125, p[i, 0], 11000.0, 1e3, 3.2, 0.075, j[i], 0.025)
    # a known value: Bekker on the paper's sandy loam (Table 1) at 2 cm
    assert L.bekker_pressure_array([0.02], 0.15, 52530.0, 1127970.0, 0.9)[0] == pytest.approx(
        (52530.0 / 0.15 + 1127970.0) * 0.02 ** 0.9, rel=1e-14)


# ---------------------------------------------------------------- speed -------------------
def test_series_split_speed() -> None:
    cases = [(0.01, K_SANDY, 0.9, K_R_GROUSER, 0.95), (0.004, K_SANDY, 1.6, K_R_FLAT, 0.9),
             (1e-5, 1e10, 1.0, K_R_GROUSER, 1.0), (0.02, 3000.0, 0.5, 1e6, 0.8)]
    number = 5000
    per_call_us = []
    for args in cases:
        best = min(timeit.repeat(lambda: L.series_sinkage_split(*args), number=number,
                                 repeat=3))
        per_call_us.append(best / number * 1e6)
    print(f"series_sinkage_split: {', '.join(f'{t:.2f}' for t in per_call_us)} us per call")
    assert max(per_call_us) < 50.0


# ---------------------------------------------------------------- closed forms ------------
def test_static_plate_sinkage_inverts_bekker() -> None:
    for n in N_VALUES:
        z0 = cf.static_plate_sinkage(2e4, 0.15, 52530.0, 1127970.0, n)
        assert L.bekker_pressure(z0, 0.15, 52530.0, 1127970.0, n) == pytest.approx(2e4,
                                                                                   rel=1e-12)
    assert cf.static_plate_sinkage(0.0, 0.15, 1.0, 1.0, 1.0) == 0.0


def test_compaction_resistance_is_work_of_sinkage() -> None:
    """R_c = n_tracks b int_0^z0 p dz (docs/terramechanics.md §2), checked by quadrature of the law."""
    weight, b, l_contact = 180.0 * 9.81, 0.15, 0.7
    for n in N_VALUES:
        p = cf.mean_ground_pressure(weight, b, l_contact)
        z0 = cf.static_plate_sinkage(p, b, 52530.0, 1127970.0, n)
        z = np.linspace(0.0, z0, 20001)
        pz = L.bekker_pressure_array(z, b, 52530.0, 1127970.0, n)
        work = 2 * b * float(np.sum(0.5 * (pz[1:] + pz[:-1]) * np.diff(z)))
        assert cf.compaction_resistance(weight, b, l_contact, 52530.0, 1127970.0, n) == \
            pytest.approx(work, rel=1e-5)


def test_tractive_effort_limits_and_cap() -> None:
    weight, b, l_contact, c, tan_phi, K = 1765.8, 0.15, 0.7, 4830.0, math.tan(0.349), 0.025
    area = 2 * b * l_contact
    full = area * c + weight * tan_phi
    assert cf.tractive_effort_uniform(weight, b, l_contact, 0.0, c, tan_phi, K) == 0.0
    assert cf.tractive_effort_uniform(weight, b, l_contact, 1e-9, c, tan_phi, K) == \
        pytest.approx(full * 1e-9 * l_contact / (2 * K), rel=1e-6)
    assert cf.tractive_effort_uniform(weight, b, l_contact, 1.0, c, tan_phi, K) == \
        pytest.approx(full * (1 - K / l_contact), rel=1e-12)
    capped = cf.tractive_effort_uniform(weight, b, l_contact, 1.0, c, tan_phi, K, mu_s=0.5)
    assert capped == pytest.approx(0.5 * weight * (1 - K / l_contact), rel=1e-12)
    # Same as integrating the point laws along the track, j(x) = i x.
    i = 0.2
    x = np.linspace(0.0, l_contact, 40001)
    p = weight / area
    tau = L.janosi_shear_stress_array(i * x, L.shear_strength_cap(p, 0.9, c, tan_phi), K)
    integral = 2 * b * float(np.sum(0.5 * (tau[1:] + tau[:-1]) * np.diff(x)))
    assert cf.tractive_effort_uniform(weight, b, l_contact, i, c, tan_phi, K, mu_s=0.9) == \
        pytest.approx(integral, rel=1e-6)


def test_bekker_bulldozing_per_width() -> None:
    assert cf.bekker_bulldozing_per_width(0.02, 1000.0, 15000.0, 2.0, 3.0) == pytest.approx(
        0.67 * 1000.0 * 0.02 * 2.0 + 0.5 * 15000.0 * 0.02 ** 2 * 3.0)
    assert cf.bekker_bulldozing_per_width(-0.02, 1000.0, 15000.0, 2.0, 3.0) == 0.0

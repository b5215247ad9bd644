"""Belt: bushing stiffness, grouser layout for any N, wrapping with pretension."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.model.track_geometry import (
    _spring_torque_about, cross2, effective_rolling_radius, layout_track, rotate2, vertex_wheel_forces)
from bunker_exudyn.physics.belt import bushing_stiffness, grouser_layout

# The authors' full-grouser elements for N = 80 (docs/authors_model.md §4.4, 1-based)
FULL = [7, 9, 11, 13, 15, 26, 28, 30, 32, 34, 47, 49, 51, 53, 55, 66, 68, 70, 72, 74]


def test_bushing_stiffness_matches_authors_code(params):
    # docs/authors_model.md §4.3, derived values of the authors' code (k = 100)
    b = bushing_stiffness(params.belt, params.belt.length_m / 80)
    expected = [6.466679e7, 2.155560e7, 2.155560e7, 4.041674e4, 7.760014, 1.212502e5]
    assert np.allclose(b.stiffness, expected, rtol=1e-6)
    assert b.damping[0] == pytest.approx(0.1 * expected[0])
    assert b.damping[4] == pytest.approx(0.01 * expected[4])  # wrapping bending: 0.01 K


def test_grouser_layout_reproduces_authors_table(params):
    g = grouser_layout(params.belt, 80)
    assert sum(s.has_grouser for s in g) == 56
    assert [i + 1 for i, s in enumerate(g) if s.length_m == pytest.approx(0.0146)] == FULL
    # rows of the authors' element table (docs/authors_model.md §4.4): (element, lg, cm2, cm1, fr, fl)
    rows = [(1, 0.0073, 0.00365, 0.0175675, True, False), (2, 0.00437, 0.02565, 0.0117325, False, True),
            (13, 0.0146, 0.01758, 0.009877265, True, True), (17, 0.011695, 0.0219875, 0.00807, False, True),
            (80, 0.0073, 0.024185, 0.0102675, False, True)]
    for i, lg, cm2, cm1, fr, fl in rows:
        s = g[i - 1]
        assert (s.length_m, s.centre_m, s.free_centre_m) == pytest.approx((lg, cm2, cm1), abs=1e-8)
        assert (s.front_face, s.back_face) == (fr, fl)
    assert [i + 1 for i, s in enumerate(g) if not s.has_grouser][:6] == [6, 8, 10, 12, 14, 16]


@pytest.mark.parametrize("n", [40, 80, 160, 37])
def test_grouser_material_is_conserved_for_any_n(params, n):
    g = grouser_layout(params.belt, n)
    assert sum(s.mass_fraction for s in g) == pytest.approx(38.0, rel=1e-12)
    assert sum(s.length_m for s in g) == pytest.approx(38 * 0.0146, rel=1e-12)
    if n >= 38:  # with fewer elements than grousers one element holds two faces of a kind
        assert sum(s.front_face for s in g) == 38 and sum(s.back_face for s in g) == 38


@pytest.mark.parametrize("n", [40, 80])  # N = 160: tests/model/test_belt_fine.py
def test_wrapped_belt_closes_with_equal_chords(params, n):
    lay = layout_track(params, n)
    v = lay.belt_vertices
    chords = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    assert np.allclose(chords, lay.chord_m, rtol=0, atol=1e-9)
    assert 0.0 < lay.pretension_N < 5000.0


def test_equilibrium_pretension_balances_the_tensioner(params):
    """At the solved arm angle the S0 torque and the belt pull on the sprocket cancel about P1."""
    lay = layout_track(params, 80)
    s = params.suspension
    p1 = np.array(s.sprocket_arm_pivot_m)
    sp = s.sprocket_arm_spring
    moving = p1 + rotate2(np.array(sp.point_on_moving_m) - p1, lay.sprocket_arm_angle_rad)
    tau_s = _spring_torque_about(p1, moving, np.array(sp.point_on_other_m), sp.stiffness_N_per_m, sp.free_length_m)
    f = vertex_wheel_forces(params, lay.belt_vertices, lay.wheel_centres, lay.pretension_N)["sprocket"]
    tau_b = cross2(lay.wheel_centres["sprocket"] - p1, f)
    assert abs(tau_s + tau_b) < 1e-6 * abs(tau_s)


def test_chosen_pretension_is_met(params):
    lay = layout_track(params, 80, pretension_N=900.0)
    assert lay.pretension_N == pytest.approx(900.0, rel=1e-6)


def test_rolling_radius_tends_to_pitch_radius(params):
    rho = params.wheels.sprocket.radius_m + 0.5 * params.belt.thickness_m
    r = [effective_rolling_radius(params, layout_track(params, n)) for n in (40, 80, 160)]
    assert r[0] < r[1] < r[2] < rho
    assert r[1] == pytest.approx(0.0856, abs=1e-4)  # docs/authors_model.md §10.2 (polygon-corrected, N = 80)
    assert r[2] == pytest.approx(rho, rel=2e-3)


def test_loss_factor_damping_is_eta_k_over_omega(params):
    """The "loss_factor" law: D = eta K / (2 pi f_ref) on every term (a rubber of loss factor eta
    dissipates pi eta K u^2 per cycle; a damper D does pi D omega u^2); the authors' law keeps
    D = 0.1 K (0.01 K for the wrapping bending)."""
    import dataclasses
    import math
    from bunker_exudyn.physics.belt import bushing_stiffness
    le = params.belt.length_m / 80
    authors = bushing_stiffness(params.belt, le)
    assert authors.damping == pytest.approx([0.1 * k for k in authors.stiffness[:4]] + [0.01 * authors.stiffness[4],
                                                                                       0.1 * authors.stiffness[5]])
    belt = dataclasses.replace(params.belt, bushing_damping="loss_factor")
    rubber = bushing_stiffness(belt, le)
    ratio = belt.bushing_loss_factor / (2.0 * math.pi * belt.bushing_loss_reference_frequency_Hz)
    assert rubber.stiffness == authors.stiffness
    assert rubber.damping == pytest.approx([ratio * k for k in rubber.stiffness])


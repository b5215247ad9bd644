"""Roller-belt contact law (paper Sec. 2.3): stiffness data, friction law, wrench properties."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from bunker_exudyn.physics.roller_contact import (
    friction_coefficient, friction_gammas, roller_contact_law, roller_contact_wrench)


@pytest.fixture(scope="module")
def laws(params):
    le = params.belt.length_m / 80
    w = params.wheels
    return {name: roller_contact_law(getattr(w, name), params.belt, params.roller_contact, le, name == "sprocket")
            for name in ("sprocket", "idler_1", "support_roller", "road_wheel")}


def test_stiffness_table_of_fact_sheet(laws):
    # docs/authors_model.md §5 table: K_n, D_n, K_x (tilt)
    assert laws["road_wheel"].normal_stiffness_N_per_m == pytest.approx(2.512848e5, rel=1e-6)
    assert laws["road_wheel"].tilt_stiffness_N_m_per_rad == pytest.approx(9.046251, rel=1e-6)
    assert laws["idler_1"].normal_stiffness_N_per_m == pytest.approx(5.025695e5, rel=1e-6)
    assert laws["idler_1"].tilt_stiffness_N_m_per_rad == pytest.approx(1994.698, rel=1e-6)
    assert laws["sprocket"].normal_stiffness_N_per_m == pytest.approx(1.099371e6, rel=1e-6)
    assert laws["sprocket"].tilt_stiffness_N_m_per_rad == pytest.approx(757.5352, rel=1e-6)
    assert laws["sprocket"].normal_damping_N_s_per_m == pytest.approx(1099.371, rel=1e-6)
    assert laws["sprocket"].tangential_damping_N_s_per_m == 7e5
    assert laws["idler_1"].tangential_damping_N_s_per_m == 0.0


def test_friction_law_matches_fact_sheet(params):
    # the authors' arguments (docs/authors_model.md §5: v_e1 = 0.01, v_e2 = 0.1 m/s; the built-in set uses 5x
    # both since issue 15, see test_default_friction_is_the_authors_law_on_a_5x_speed_scale)
    authors = replace(params.roller_contact, friction_v_e1_m_per_s=0.01, friction_v_e2_m_per_s=0.1)
    g = friction_gammas(authors)
    assert g[:5] == pytest.approx((0.1245912, 200.0, 30.0, 0.3, 200.0), rel=1e-6)
    assert friction_coefficient(0.0, *g) == 0.0
    v = np.linspace(1e-4, 0.2, 20001)
    mu = np.array([friction_coefficient(x, *g) for x in v])
    assert mu.max() == pytest.approx(0.3748, abs=2e-4) and v[mu.argmax()] == pytest.approx(0.0115, abs=5e-4)
    assert friction_coefficient(0.1, *g) == pytest.approx(0.3006, abs=1e-4)
    assert friction_coefficient(5.0, *g) == pytest.approx(0.3, abs=1e-6)


def test_default_friction_is_the_authors_law_on_a_5x_speed_scale(params):
    """With k_v = 0, gamma_1 depends on v_e1/v_e2 only and gamma_2,3,5 scale as 1/v_e: the
    built-in law (v_e1 = 0.05, v_e2 = 0.5 m/s) is mu_authors(v / 5) exactly (to rounding)."""
    c = params.roller_contact
    assert (c.friction_v_e1_m_per_s, c.friction_v_e2_m_per_s, c.friction_k_v_s_per_m) == (0.05, 0.5, 0.0)
    authors = friction_gammas(replace(c, friction_v_e1_m_per_s=0.01, friction_v_e2_m_per_s=0.1))
    built_in = friction_gammas(c)
    for v in np.linspace(0.0, 2.0, 401):
        assert friction_coefficient(v, *built_in) == pytest.approx(friction_coefficient(v / 5.0, *authors),
                                                                   rel=1e-12, abs=1e-15)


def test_no_force_without_contact(laws):
    law = laws["road_wheel"]
    far = roller_contact_wrench((0.0, 0.0, law.radius_m + 0.05), (0, 0, 0), (0, 0, 0), (0, 1, 0), law)
    assert max(abs(x) for x in far[:3]) < 1e-20 * law.normal_stiffness_N_per_m
    behind = roller_contact_wrench((0.0, 0.0, -0.01), (0, 0, 0), (0, 0, 0), (0, 1, 0), law)
    assert behind == (0.0,) * 6


def test_normal_force_is_penalty_times_window(laws):
    law = laws["idler_1"]
    pen = 1e-3
    w = roller_contact_wrench((0.0, 0.0, law.radius_m - pen), (0, 0, 0), (0, 0, 0), (0, 1, 0), law)
    s = 0.25 * (math.tanh(law.kappa_per_m * pen) + 1) * (math.tanh(law.kappa_per_m * law.half_element_length_m) + 1)
    assert w[2] == pytest.approx(s * law.normal_stiffness_N_per_m * pen, rel=1e-12)
    # the wheel is pushed away from the element (+z of the element frame)
    assert w[2] > 0


def test_sprocket_rolling_without_slip_has_no_tangential_force(laws):
    law = laws["sprocket"]
    d = (0.0, 0.0, law.radius_m - 2e-4)
    omega = 10.0
    # wheel centre moves relative to the element so that its surface point C is at rest:
    # v + w_rel x (C - centre) = 0 with C - centre = (0, 0, -d_z): v_x = w_y * (-d_z)... -> v_x = omega*d_z
    w = roller_contact_wrench(d, (omega * d[2], 0.0, 0.0), (0.0, omega, 0.0), (0, 1, 0), law)
    assert abs(w[0]) < 1e-9
    slip = roller_contact_wrench(d, (omega * d[2] + 1e-3, 0.0, 0.0), (0.0, omega, 0.0), (0, 1, 0), law)
    s = 0.25 * (math.tanh(law.kappa_per_m * 2e-4) + 1) * (math.tanh(law.kappa_per_m * law.half_element_length_m) + 1)
    assert slip[0] == pytest.approx(-s * 7e5 * 1e-3, rel=1e-9)  # viscous no-slip law opposes the slip


def test_wrench_torque_is_the_moment_of_the_force_at_the_contact_point(laws):
    """With aligned axes the torque on the wheel is (C - centre) x F, C under the wheel centre."""
    law = laws["road_wheel"]
    d = (0.004, 0.003, law.radius_m - 5e-4)
    w = roller_contact_wrench(d, (0.02, 0.01, 0.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), law)
    f = np.array(w[:3])
    m = np.cross([0.0, -d[1], -d[2]], f)
    assert np.allclose(w[3:], m, atol=1e-12)
    # the friction force opposes the slip direction
    assert w[0] < 0


def test_user_function_converts_frames_consistently(laws):
    """The Exudyn adapter sees pair-marker components (x, z, -y) and must return minus the wheel
    wrench in those components (Exudyn applies +f to marker 0 = element, -f to the wheel)."""
    from bunker_exudyn.model.connectors import make_roller_user_function
    from bunker_exudyn.physics.roller_contact import to_pair_frame
    law = laws["sprocket"]
    d = (0.002, 0.003, law.radius_m - 4e-4)
    v = (0.05, -0.01, 0.002)
    w = (0.1, 9.0, -0.2)
    expected = roller_contact_wrench(d, v, w, (0.0, 1.0, 0.0), law)
    uf = make_roller_user_function(law)
    out = uf(None, 0.0, 0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], list(to_pair_frame(v)), list(to_pair_frame(w)),
             None, None, None, None, list(to_pair_frame(d)) + [0.0, 0.0, 0.0])
    assert np.allclose(out[:3], [-c for c in to_pair_frame(expected[:3])], rtol=1e-12, atol=1e-12)
    assert np.allclose(out[3:], [-c for c in to_pair_frame(expected[3:])], rtol=1e-12, atol=1e-12)


def _reference_user_function(law, displacement, rotation, velocity, angular_velocity, offset):
    """The adapter as the plain composition of the documented pieces (what the hot path inlines)."""
    from bunker_exudyn.physics.kinematics import rotation_xyz_column_z
    from bunker_exudyn.physics.roller_contact import from_pair_frame, to_pair_frame
    d = from_pair_frame([o + u for o, u in zip(offset[:3], displacement)])
    col = rotation_xyz_column_z(rotation)
    axis = from_pair_frame([-c for c in col])
    w = roller_contact_wrench(d, from_pair_frame(velocity), from_pair_frame(angular_velocity), axis, law)
    return [-c for c in to_pair_frame(w[:3])] + [-c for c in to_pair_frame(w[3:])]


@pytest.mark.parametrize("wheel", ["sprocket", "road_wheel", "idler_1", "support_roller"])
def test_hot_path_user_function_equals_the_reference_composition(laws, wheel):
    from bunker_exudyn.model.connectors import make_roller_user_function
    law = laws[wheel]
    uf = make_roller_user_function(law)
    rng = np.random.default_rng(7)
    for _ in range(300):
        # states around contact: wheel centre near R above the face, small misalignments,
        # slip speeds across the friction law's range (also exactly zero)
        disp = [rng.normal(0, 0.01), law.radius_m + rng.normal(0, 1e-3) - 0.0, rng.normal(0, 3e-3)]
        offset = [rng.normal(0, 0.003), 0.0, rng.normal(0, 0.002), 0.0, 0.0, 0.0]
        rot = list(rng.normal(0, 0.05, 3))
        vel = list(rng.normal(0, 0.05, 3) * rng.choice([0.0, 0.1, 1.0, 10.0]))
        om = list(rng.normal(0, 1.0, 3))
        got = uf(None, 0.0, 0, disp, rot, vel, om, None, None, None, None, offset)
        ref = _reference_user_function(law, disp, rot, vel, om, offset)
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-9)


def test_force_point_is_in_the_law_vector_and_the_connector_path_refuses_the_wheel_centre(params):
    """``roller_contact.force_point`` reaches the compiled law (LAW_FORCE_AT_CENTRE: 0 for the
    step's anchor, the default, 1 for the wheel centre); the slow connector path, whose pair
    connector applies the force at its marker, refuses the wheel centre in one line instead of
    silently applying it at the anchor."""
    from bunker_exudyn.model.vehicle import VehicleBuilder
    from bunker_exudyn.physics.roller_contact import LAW_FORCE_AT_CENTRE, law_vector, roller_contact_law
    centred = params.replace_values({"roller_contact.force_point": "wheel_centre"})
    wheel = params.wheels.road_wheel
    for p, want in ((params, 0.0), (centred, 1.0)):
        law = roller_contact_law(wheel, p.belt, p.roller_contact, 0.0278, is_sprocket=False)
        assert law_vector(law)[LAW_FORCE_AT_CENTRE] == want
    with pytest.raises(ValueError, match="force under the wheel centre.* need force_path='compiled'"):
        VehicleBuilder(centred, force_path="connectors")
    continuous = params.replace_values({"belt.wrap_geometry": "continuous"})  # compiled only as well
    with pytest.raises(ValueError, match="continuous wrap geometry.* need force_path='compiled'"):
        VehicleBuilder(continuous, force_path="connectors")
    potential = params.replace_values({"belt.bushing_kinematics": "potential"})  # Exudyn's connector has none
    with pytest.raises(ValueError, match="potential bushing need force_path='compiled'"):
        VehicleBuilder(potential, force_path="connectors")

"""Soil test rigs on the vehicle's contact code against the Bekker-Wong closed forms (paper Sec. 2.4).

The oracles are :mod:`bunker_exudyn.physics.closed_form` (uniform pressure under a rigid plate/track,
docs/terramechanics.md §1-4). The rigs compute everything with ``contact.element_ground_wrench``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.physics import closed_form as cf
from bunker_exudyn.studies.runs import rig
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain

W, B, L = 900.0, 0.15, 0.6  # one BUNKER PRO track: load [N], width [m], contact length [m]
SOILS = ["sandy_loam_paper", "sandy_loam_michigan", "heavy_clay_wes", "dry_sand_lll", "snow_us",
         "clayey_soil_thailand", "linoleum"]


def _closed_traction(soil, slip: float, load_N: float = W) -> float:
    """Reference §4 for one track, with the paper's mu_s cap."""
    return cf.tractive_effort_uniform(load_N, B, L, slip, soil.cohesion_Pa, soil.tan_phi, soil.shear_modulus_K_m,
                                      n_tracks=1, mu_s=soil.friction_coefficient_mu_s)


@pytest.mark.parametrize("name", SOILS)
def test_plate_sinkage_is_bekker(name):
    """Rigid plate, uniform pressure p = W/(b l): z0 = (p/(k_c/b + k_phi))^(1/n) (docs/terramechanics.md §1).
    Exact up to the root solve (relative 1e-13 in log sinkage) and round-off: 1e-9."""
    soil = load_soil(name)
    r = rig.plate_sinkage(soil, W, B, L)
    z0 = cf.static_plate_sinkage(W / (B * L), B, soil.k_c_N_per_m_n1, soil.k_phi_N_per_m_n2, soil.n)
    assert r.sinkage_m == pytest.approx(z0, rel=1e-9)
    assert r.total_sinkage_m == pytest.approx(r.sinkage_m, rel=1e-12) and r.rubber_deflection_m == 0.0
    assert r.pressure_Pa == pytest.approx(W / (B * L), rel=1e-12)
    assert r.contact_area_m2 == pytest.approx(B * L, rel=1e-12)
    assert r.vertical_force_N == pytest.approx(W, rel=1e-9)
    assert r.bekker_width_m == B


def test_plate_sinkage_independent_of_points_and_bekker_width_is_smaller_side():
    soil = load_soil("sandy_loam_paper")
    coarse, fine = rig.plate_sinkage(soil, W, B, L, points=2), rig.plate_sinkage(soil, W, B, L, points=801)
    assert coarse.sinkage_m == pytest.approx(fine.sinkage_m, rel=1e-12)
    wide = rig.plate_sinkage(soil, W, L, B)  # 0.6 m across, 0.15 m along: Bekker b = 0.15 m
    assert wide.bekker_width_m == B and wide.sinkage_m == pytest.approx(fine.sinkage_m, rel=1e-9)


def test_plate_with_series_rubber_splits_the_sinkage():
    """Series law (paper Sec. 2.4): the soil sinkage stays Bekker's z0, the rubber adds p / k_r."""
    soil = load_soil("sandy_loam_paper")
    k_r = 1.0e7 / 0.006  # the belt's flat face, docs/authors_model.md §6.2
    r = rig.plate_sinkage(soil, W, B, L, rubber_stiffness_Pa_per_m=k_r)
    p = W / (B * L)
    assert r.sinkage_m == pytest.approx(cf.static_plate_sinkage(p, B, soil.k_c_N_per_m_n1, soil.k_phi_N_per_m_n2,
                                                                soil.n), rel=1e-9)
    assert r.rubber_deflection_m == pytest.approx(p / k_r, rel=1e-9)
    assert r.total_sinkage_m == pytest.approx(r.sinkage_m + r.rubber_deflection_m, rel=1e-12)


def test_load_beyond_the_sinkage_limit_names_the_load_and_capacity():
    with pytest.raises(rig.RigError) as err:
        rig.plate_sinkage("snow_us", 1e5, B, L)
    assert err.value.argument == "load_N" and "allowed: (0, " in str(err.value)
    capacity = float(str(err.value).split("(0, ")[1].split("]")[0])
    assert rig.plate_sinkage("snow_us", capacity * 0.999, B, L).sinkage_m < rig.DEFAULT_MAX_SINKAGE_M


@pytest.mark.parametrize("kwargs,argument", [
    (dict(load_N=-1.0), "load_N"), (dict(load_N=math.nan), "load_N"), (dict(width_m=0.0), "width_m"),
    (dict(length_m=-0.6), "length_m"), (dict(points=1), "points"), (dict(points=2.5), "points"),
    (dict(slip=1.01), "slip"), (dict(slip=-0.1), "slip"), (dict(track_speed_m_per_s=0.0), "track_speed_m_per_s"),
    (dict(max_sinkage_m=5.0), "max_sinkage_m"),
])
def test_bad_rig_input_names_the_argument(kwargs, argument):
    args = dict(soil="sandy_loam_paper", load_N=W, width_m=B, length_m=L, slip=0.2) | kwargs
    with pytest.raises(rig.RigError) as err:
        rig.traction_at_slip(**args)
    assert err.value.argument == argument and "\n" not in str(err.value)


def test_marched_anchors_give_the_steady_slip_kinematics():
    """After the march the shear displacement of the belt point at distance x behind the front
    edge is j = -i x (docs/terramechanics.md §3), exactly: the steps are aligned with the points."""
    soil, slip = load_soil("sandy_loam_paper"), 0.3
    plate = rig.plate_contact_points(B, L, 11)
    belt, state, centre_x = rig.steady_slip_state(plate, FlatTerrain(soil), 0.004, slip)
    in_run = [k for k, pt in enumerate(belt) if pt.position_m[2] == 0.0]
    assert len(in_run) == 11 and state.in_contact[in_run].all() and state.in_contact.sum() == 11
    for k in in_run:
        x_back = 0.5 * L - belt[k].position_m[0]
        j = centre_x + belt[k].position_m[0] - state.anchor_m[k, 0]
        assert j == pytest.approx(-slip * x_back, abs=1e-12)


@pytest.mark.parametrize("name,cap", [("sandy_loam_paper", "c + p tan(phi)"),
                                      ("sandy_loam_michigan", "c + p tan(phi)"),
                                      ("heavy_clay_wes", "mu_s p")])
@pytest.mark.parametrize("slip", [0.05, 0.2, 1.0])
def test_tractive_effort_matches_wong(name, cap, slip):
    """F = A tau_max [1 - K/(i l)(1 - exp(-i l/K))], tau_max = min(mu_s p, c + p tan phi)
    (docs/terramechanics.md §4; sandy loams: Mohr-Coulomb branch, heavy clay with c = 69 kPa: mu_s branch).
    Error: trapezoid rule over l with 201 points, O(1/M^2); measured <= 2.1e-4 (heavy clay,
    K = 6 mm, i = 1, s i/K = 0.5); tolerance 3e-4."""
    soil = load_soil(name)
    r = rig.traction_at_slip(soil, W, B, L, slip)
    assert r.shear_cap == cap
    assert r.tractive_effort_N == pytest.approx(_closed_traction(soil, slip), rel=3e-4)
    assert r.drawbar_pull_N == pytest.approx(r.tractive_effort_N - r.motion_resistance_N, rel=1e-12)


def test_tractive_effort_converges_as_one_over_points_squared():
    """Halving the spacing divides the error by 4 (trapezoid rule, anchors exact)."""
    soil = load_soil("sandy_loam_paper")
    exact = _closed_traction(soil, 0.2)
    errors = [abs(rig.traction_at_slip(soil, W, B, L, 0.2, points=m).tractive_effort_N - exact) / exact
              for m in (26, 51, 101, 201)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.8) & (ratios < 4.2)), ratios
    assert errors[-1] < 2e-5


def test_tractive_effort_vanishes_at_zero_slip_and_grows_with_slip():
    soil = load_soil("sandy_loam_michigan")
    slips = [0.0, 0.001, 0.01, 0.05, 0.1, 0.2, 0.5, 1.0]
    f = [rig.traction_at_slip(soil, W, B, L, i, points=51).tractive_effort_N for i in slips]
    # i = 1e-3: Janosi mean factor i l/(2K) = 0.012, times 0.1 from the slip-speed regularisation
    assert f[0] == 0.0 and f[1] < 2e-3 * f[-1]
    assert np.all(np.diff(f) > 0.0)


def test_slow_slip_is_scaled_by_the_contacts_regularisation():
    """Below 0.01 m/s of slip speed the contact scales the shear down linearly (docs/authors_model.md §6.3)."""
    soil, slip = load_soil("sandy_loam_paper"), 0.005
    slow = rig.traction_at_slip(soil, W, B, L, slip, track_speed_m_per_s=1.0)   # 5 mm/s
    fast = rig.traction_at_slip(soil, W, B, L, slip, track_speed_m_per_s=10.0)  # 50 mm/s
    assert fast.tractive_effort_N == pytest.approx(_closed_traction(soil, slip), rel=1e-4)
    assert slow.tractive_effort_N == pytest.approx(0.5 * fast.tractive_effort_N, rel=1e-12)


@pytest.mark.parametrize("name", ["sandy_loam_paper", "heavy_clay_wes", "dry_sand_lll", "snow_us",
                                  "clayey_soil_thailand"])
def test_motion_resistance_is_bekker_compaction(name):
    """R_c = b k z0^(n+1)/(n+1) (docs/terramechanics.md §2, one track). Graded trapezoid integral of the
    contact's p(z), 400 samples: measured <= 6.1e-6 (snow, n = 1.6); tolerance 2e-5.
    The sinkage with the shear present equals the static one (shear is horizontal)."""
    soil = load_soil(name)
    r = rig.traction_at_slip(soil, W, B, L, 0.2, points=26)
    rc = cf.compaction_resistance(W, B, L, soil.k_c_N_per_m_n1, soil.k_phi_N_per_m_n2, soil.n, n_tracks=1)
    assert r.motion_resistance_N == pytest.approx(rc, rel=2e-5)
    assert r.sinkage_m == pytest.approx(rig.plate_sinkage(soil, W, B, L).sinkage_m, rel=1e-12)

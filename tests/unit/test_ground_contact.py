"""Element-terrain contact: point layout, rigid-floor pressure, shear anchors (paper Sec. 2.4)."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics.element_contact import (
    PointOutput, PointState, TrackPoints, element_contact_points, element_ground_wrench)
from bunker_exudyn.physics.shear_anchors import update_anchors
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.physics.belt import grouser_layout


@pytest.fixture(scope="module")
def setup():
    p = load_vehicle()
    le = p.belt.length_m / 80
    return p, le, grouser_layout(p.belt, 80)


@pytest.mark.parametrize("parts", [1, 2, 3])
def test_points_cover_the_element_face(setup, parts):
    p, le, g = setup
    for i in (0, 5, 12):  # split grouser, no grouser, full grouser
        pts = element_contact_points(g[i], p.belt, le, parts, p.ground_contact.rubber_compression)
        assert sum(pt.area_m2 for pt in pts) == pytest.approx(le * p.belt.width_m, rel=1e-12)
        assert sum(pt.area_m2 for pt in pts if pt.is_grouser) == pytest.approx(g[i].length_m * p.belt.width_m, rel=1e-12)
        assert len({pt.part for pt in pts}) == parts


def _element_on_floor(setup, i, sink_m, vel=(0.0, 0.0, 0.0), anchored=False):
    p, le, g = setup
    pts = element_contact_points(g[i], p.belt, le, 2, p.ground_contact.rubber_compression)
    state = PointState(np.zeros((len(pts), 3)), np.zeros(len(pts), dtype=bool))
    # grouser tips at z = -sink_m below the floor (z = 0): centre at h/2 + h_g - sink
    centre = (0.0, 0.0, 0.5 * p.belt.thickness_m + p.belt.grouser_height_m - sink_m)
    rot = np.eye(3)
    if anchored:
        state.in_contact[:] = True
        for k, pt in enumerate(pts):
            state.anchor_m[k] = np.array(centre) + np.array(pt.position_m) - np.array([1e-3, 0.0, 0.0])
    out = PointOutput(*(np.zeros(len(pts)) for _ in range(5)))
    w = element_ground_wrench(centre, rot, vel, (0.0, 0.0, 0.0), pts, FlatTerrain(load_soil("linoleum")),
                              p.ground_contact, state, out, p.belt.width_m)
    return pts, w, out


def test_rigid_floor_normal_force_is_series_stiffness(setup):
    """Only the grouser tips touch; p = s / (1/k_soil + cos/k_r) with k_r = E / (h/2 + h_g)."""
    p = setup[0]
    s = 1e-5
    pts, w, out = _element_on_floor(setup, 12, s)
    soil = load_soil("linoleum")
    k_soil = soil.k_c_N_per_m_n1 / p.belt.width_m + soil.k_phi_N_per_m_n2
    k_r = p.belt.youngs_modulus_Pa / (0.5 * p.belt.thickness_m + p.belt.grouser_height_m)
    a_g = sum(pt.area_m2 for pt in pts if pt.is_grouser)
    expected = s / (1.0 / k_soil + 1.0 / k_r) * a_g
    assert w[2] == pytest.approx(expected, rel=1e-9)
    assert all(out.pressure_Pa[k] == 0.0 for k, pt in enumerate(pts) if not pt.is_grouser)


def test_no_shear_without_anchor_and_capped_by_friction(setup):
    # in contact but not yet anchored (first step of contact): no shear force
    _, w, _ = _element_on_floor(setup, 12, 1e-5, vel=(0.05, 0.0, 0.0))
    assert abs(w[0]) < 1e-12
    # anchored 1 mm behind and sliding forward: tau = mu p (1 - exp(-j/K)), opposing the slip
    pts, w, out = _element_on_floor(setup, 12, 1e-5, vel=(0.05, 0.0, 0.0), anchored=True)
    mu, K = 0.7, load_soil("linoleum").shear_modulus_K_m
    fn = w[2]
    assert w[0] == pytest.approx(-mu * fn * (1 - np.exp(-1e-3 / K)), rel=1e-9)
    assert w[0] < 0.0


def test_shear_displacement_resets_when_contact_is_lost(setup):
    state = PointState(np.zeros((2, 3)), np.zeros(2, dtype=bool))
    p0 = np.array([[0.0, 0.0, -1e-4], [0.1, 0.0, -1e-4]])
    update_anchors(state, p0, np.array([1e-4, 1e-4]))           # touch down: anchored here
    assert state.in_contact.all() and np.allclose(state.anchor_m, p0)
    moved = p0 + [0.002, 0.0, 0.0]
    update_anchors(state, moved, np.array([1e-4, 1e-4]))        # still in contact: anchor kept
    assert np.allclose(state.anchor_m, p0)                      # so j = 2 mm keeps growing
    update_anchors(state, moved, np.array([-1e-4, 1e-4]))       # point 0 lifts off
    assert not state.in_contact[0] and state.in_contact[1]
    again = moved + [0.001, 0.0, 0.0]
    update_anchors(state, again, np.array([1e-4, 1e-4]))        # touches down again: j restarts at 0
    assert np.allclose(state.anchor_m[0], again[0]) and np.allclose(state.anchor_m[1], p0[1])


def test_track_points_are_one_array_with_element_views(setup):
    # the contact manager updates all points of a track at once; every element's state (read by
    # its terrain user function) must see the update, and world() must place each point with
    # its own element's pose
    p, le, g = setup
    per_element = [element_contact_points(g[i], p.belt, le, 2, p.ground_contact.rubber_compression) for i in range(12)]
    tp = TrackPoints(per_element)
    counts = [len(x) for x in per_element]
    assert len(set(counts)) > 1  # grouser and plain elements: different point counts
    assert len(tp.states) == 12 and tp.state.in_contact.size == sum(counts)
    rng = np.random.default_rng(7)
    pos = rng.normal(size=(12, 3))
    rot = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(12)])
    world = tp.world(pos, rot)
    for i, pts in enumerate(per_element):
        mine = world[tp.starts[i]:tp.starts[i] + counts[i]]
        np.testing.assert_allclose(mine, [pos[i] + rot[i] @ pt.position_m for pt in pts], atol=1e-14)
    sink = np.where(np.arange(len(world)) % 3 == 0, 1e-4, -1e-4)
    update_anchors(tp.state, world, sink)
    for i, st in enumerate(tp.states):
        sl = slice(tp.starts[i], tp.starts[i] + counts[i])
        assert np.shares_memory(st.anchor_m, tp.state.anchor_m)
        np.testing.assert_array_equal(st.in_contact, sink[sl] > 0)
        np.testing.assert_array_equal(st.anchor_m[sink[sl] > 0], world[sl][sink[sl] > 0])
    with pytest.raises(ValueError, match="at least one contact point"):
        TrackPoints([per_element[0], []])

"""The compiled terrain law (terramechanics/contact_compiled.py) equals the Python reference law
(contact.element_ground_wrench) on random contact states, and is used only where it applies."""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.kinematics import rotation_xyz
from bunker_exudyn.params import load_vehicle
from bunker_exudyn.terramechanics import contact_compiled as cc
from bunker_exudyn.terramechanics.contact import PointState, element_contact_points, element_ground_wrench
from bunker_exudyn.terramechanics.terrain import load_terrain
from bunker_exudyn.track.belt import grouser_layout

pytestmark = pytest.mark.skipif(not cc.available(), reason="numba not importable: the Python law runs instead")


@pytest.mark.parametrize("soil", ["linoleum", "sandy_loam_paper", "dry_sand_lll", "heavy_clay_wes"])
def test_compiled_law_equals_the_python_law(soil):
    """Tolerance 1e-12 of max(1 N, |wrench|): the same operations in the same order; measured
    differences are at the last bit (1e-16). Random states: centres from 1 cm above to 3 cm
    below the surface, tilts of a few degrees, slip speeds up to ~1 m/s, 70 % of the anchors set;
    elements 0-19 cover every grouser section kind and both edge kinds."""
    params = load_vehicle()
    belt, gc = params.belt, params.ground_contact
    terrain = load_terrain(soil)
    sections = grouser_layout(belt, 80)
    rng = np.random.default_rng(7)
    compared = touching = 0
    for index in range(20):
        points = element_contact_points(sections[index], belt, belt.length_m / 80, gc.transversal_parts)
        assert cc.applies(terrain, points, belt.width_m)
        state = PointState(anchor_m=np.zeros((len(points), 3)), in_contact=np.zeros(len(points), dtype=bool))
        compiled = cc.flat_uniform_wrench_function(points, terrain, gc, state, belt.width_m)
        for _ in range(40):
            state.anchor_m[:] = rng.normal(0.0, 0.01, state.anchor_m.shape)  # in place, as the contact manager
            state.in_contact[:] = rng.random(len(points)) < 0.7
            centre = (rng.uniform(-1, 1), rng.uniform(-1, 1), terrain.height(0, 0) - rng.uniform(-0.01, 0.03))
            angles = tuple(rng.normal(0.0, 0.05, 3))
            velocity, omega = tuple(rng.normal(0.0, 0.3, 3)), tuple(rng.normal(0.0, 0.5, 3))
            if rng.random() < 0.1:
                velocity = (velocity[0], velocity[1], 0.0)  # zero sinkage rate branch
                omega = (0.0, 0.0, 0.0)
            reference = element_ground_wrench(centre, rotation_xyz(angles), velocity, omega, points, terrain, gc,
                                              state, None, belt.width_m)
            got = compiled(centre, angles, velocity, omega)
            scale = max(1.0, max(abs(x) for x in reference))
            assert max(abs(a - b) for a, b in zip(reference, got)) <= 1e-12 * scale
            compared += 1
            touching += any(abs(x) > 0 for x in reference)
    assert compared == 800 and touching > 400  # most states are in contact


def test_compiled_law_is_used_only_where_it_is_exact():
    params = load_vehicle()
    belt, gc = params.belt, params.ground_contact
    points = element_contact_points(grouser_layout(belt, 80)[0], belt, belt.length_m / 80, gc.transversal_parts)
    assert cc.applies(load_terrain("flat_linoleum"), points, belt.width_m)
    for name in ("slope_10deg_sandy_loam", "step_0153_concrete", "example_grid"):
        assert not cc.applies(load_terrain(name), points, belt.width_m), name
        state = PointState(anchor_m=np.zeros((len(points), 3)), in_contact=np.zeros(len(points), dtype=bool))
        assert cc.make_compiled_ground_user_function(points, load_terrain(name), gc, state, belt.width_m) is None

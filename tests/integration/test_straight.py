"""Straight driving on linoleum at 10 rad/s: steady speed against the no-slip rolling radius.

Independent truth: the kinematic no-slip speed 10 rad/s x r with r the chord/pitch-angle radius
of the belt polygon on the sprocket pitch circle (geometry only, docs/authors_model.md §10.2: 0.0856 m).
Tolerance 3 %. Short horizon: 0.6 s of driving after settling; the filter (3 ms) and
the vehicle's acceleration (~0.2 s) have settled by then (measured: V within 0.3 % of its
3-s steady value after 0.4 s).
"""
from __future__ import annotations

import pytest

from shared_runs import shared_result, straight_on_the_floor  # tests/shared_runs.py
from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track


@pytest.fixture(scope="module")
def straight(params, tmp_path_factory):
    return shared_result(straight_on_the_floor(params), tmp_path_factory)  # tests/shared_runs.py


def test_steady_speed_matches_no_slip_radius(params, straight):
    assert straight.completed, straight.status
    r = effective_rolling_radius(params, layout_track(params, 80))
    t = straight["time_s"]
    v = straight["chassis/velocity_vehicle_m_per_s"][t >= 0.4, 0].mean()
    assert v == pytest.approx(10.0 * r, rel=0.03)


def test_no_belt_slip_on_the_sprocket_and_straight_line(straight):
    t = straight["time_s"]
    m = t >= 0.4
    for side in ("left", "right"):
        w = straight[f"{side}/sprocket_speed_rad_per_s"][m]
        assert w.mean() == pytest.approx(10.0, rel=5e-3)  # chain follows the input
    # symmetric input: no yaw and no lateral drift
    assert abs(straight["chassis/angular_velocity_rad_per_s"][m, 2].mean()) < 1e-3
    assert abs(straight["chassis/velocity_vehicle_m_per_s"][m, 1].mean()) < 1e-3

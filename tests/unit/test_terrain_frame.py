"""Initial attitude of the vehicle on a sloped terrain (vehicle.terrain_frame)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bunker_exudyn.model.vehicle import terrain_frame


def test_level_ground_is_a_yaw_rotation():
    r = terrain_frame((0.0, 0.0), 0.3)
    expected = np.array([[math.cos(0.3), -math.sin(0.3), 0], [math.sin(0.3), math.cos(0.3), 0], [0, 0, 1]])
    np.testing.assert_allclose(r, expected, atol=1e-15)


@pytest.mark.parametrize("gradient,yaw", [((math.tan(math.radians(10)), 0.0), 0.0), ((0.0, 0.2), 0.0),
                                          ((0.1, -0.3), 1.0)])
def test_sloped_frame_is_orthonormal_with_z_along_the_normal(gradient, yaw):
    r = terrain_frame(gradient, yaw)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0)
    gx, gy = gradient
    normal = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
    np.testing.assert_allclose(r[:, 2], normal, atol=1e-14)
    # the x axis keeps the heading in plan view
    assert math.atan2(r[1, 0], r[0, 0]) == pytest.approx(yaw, abs=1e-12)


def test_uphill_slope_pitches_the_nose_up():
    # 10 deg uphill in +x: the vehicle x axis rises at 10 deg
    r = terrain_frame((math.tan(math.radians(10)), 0.0), 0.0)
    assert math.degrees(math.asin(r[2, 0])) == pytest.approx(10.0, abs=1e-12)

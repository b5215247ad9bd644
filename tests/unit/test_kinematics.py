"""The rotation helper matches Exudyn's Tait-Bryan convention of the connector user functions."""
import numpy as np
from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

from bunker_exudyn.kinematics import rotation_xyz


def test_rotation_xyz_matches_exudyn():
    rng = np.random.default_rng(1)
    for _ in range(50):
        angles = rng.uniform(-3, 3, 3)
        assert np.allclose(np.array(rotation_xyz(angles)), RotXYZ2RotationMatrix(angles), atol=1e-14)

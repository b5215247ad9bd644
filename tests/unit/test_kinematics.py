"""The rotation helper matches Exudyn's Tait-Bryan convention of the connector user functions."""
import numpy as np
from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

from bunker_exudyn.physics.kinematics import rotation_xyz


def test_rotation_xyz_matches_exudyn():
    rng = np.random.default_rng(1)
    for _ in range(50):
        angles = rng.uniform(-3, 3, 3)
        assert np.allclose(np.array(rotation_xyz(angles)), RotXYZ2RotationMatrix(angles), atol=1e-14)


def test_column_helper_matches_full_matrix():
    from bunker_exudyn.physics.kinematics import rotation_xyz_column_y, rotation_xyz_column_z
    for angles in ([0.1, 0.2, 0.3], [-2.0, 1.4, 3.0], [0.0, 1.5707963, 0.2]):
        r = rotation_xyz(angles)
        assert np.allclose(rotation_xyz_column_y(angles), [r[0][1], r[1][1], r[2][1]], atol=1e-15)
        assert np.allclose(rotation_xyz_column_z(angles), [r[0][2], r[1][2], r[2][2]], atol=1e-15)

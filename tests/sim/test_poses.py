"""The pose helpers against scipy's rotations (which they replace on planners' hot paths)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from grasp_type_bench.sim.poses import matrix_to_quat, quat_to_matrix, rotvec_to_matrix


def test_rotation_vectors_and_quaternions_match_scipy() -> None:
    rng = np.random.default_rng(3)
    vectors = np.vstack([rng.normal(0.0, 1.5, (200, 3)), [[0.0, 0.0, 0.0], [np.pi, 0.0, 0.0]]])
    for v in vectors:
        expected = Rotation.from_rotvec(v).as_matrix()
        np.testing.assert_allclose(rotvec_to_matrix(v), expected, atol=1e-14)
        quat = matrix_to_quat(expected)
        assert quat[0] >= 0.0 and abs(np.sum(quat * quat) - 1.0) < 1e-14
        reference = Rotation.from_matrix(expected).as_quat(scalar_first=True)
        reference = reference if reference[0] >= 0 else -reference
        if quat[0] > 1e-9:  # w = 0: q and -q are both valid
            np.testing.assert_allclose(quat, reference, atol=1e-14)
        np.testing.assert_allclose(quat_to_matrix(quat), expected, atol=1e-14)
    np.testing.assert_array_equal(rotvec_to_matrix(np.zeros(3)), np.eye(3))

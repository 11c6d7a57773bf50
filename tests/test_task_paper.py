"""paper: the pose angles against SciPy, the Table IV target."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import casadi_interp as ci
from casadi_interp.task.paper import paper_euler


def test_paper_euler_inverts_rx_ry_rz():
    rng = np.random.default_rng(1)
    for _ in range(20):
        angles = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        R = Rotation.from_euler("XYZ", angles).as_matrix()  # intrinsic: Rx(r) Ry(p) Rz(y)
        np.testing.assert_allclose(paper_euler(R), angles, atol=1e-12)


def test_paper_target_is_table_iv():
    t = ci.paper_target()
    assert t.position.shape == (3,) and t.orientation.shape == (3, 3)
    np.testing.assert_allclose(t.orientation @ t.orientation.T, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError):
        t.position[0] = 1.0

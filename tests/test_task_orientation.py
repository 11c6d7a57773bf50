"""task.orientation: every form of an orientation gives SciPy's matrix; one form only."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from casadi_interp.errors import TargetError
from casadi_interp.task.orientation import EULER_SEQS, orientation_matrix


def test_rpy_euler_and_quat_give_scipys_matrix():
    rng = np.random.default_rng(3)
    for _ in range(10):
        rot = Rotation.from_quat(rng.normal(size=4))
        R = rot.as_matrix()
        x, y, z, w = rot.as_quat()
        np.testing.assert_allclose(orientation_matrix(None, quat=(w, x, y, z)), R, atol=1e-12)
        rpy = rot.as_euler("xyz")  # extrinsic x-y-z: R = Rz(yaw) Ry(pitch) Rx(roll)
        np.testing.assert_allclose(orientation_matrix(None, rpy=rpy), R, atol=1e-12)
        for seq in ("XYZ", "zyx", "YZX"):
            ang = rot.as_euler(seq)
            np.testing.assert_allclose(orientation_matrix(None, euler=ang, euler_seq=seq), R,
                                       atol=1e-12)  # fmt: skip
        np.testing.assert_array_equal(orientation_matrix(R), R)  # orthonormal: kept as is
    assert orientation_matrix(None) is None and orientation_matrix(None, axis=(0, 0, 1)) is None
    assert len(EULER_SEQS) == 12


def test_two_forms_or_a_wrong_one_are_refused_by_name():
    with pytest.raises(TargetError, match=r"give the orientation once .* \['rpy', 'axis'\]"):
        orientation_matrix(None, rpy=(0, 0, 0), axis=(0, 0, 1))
    with pytest.raises(TargetError, match="euler_seq: 'XYX' is not valid"):
        orientation_matrix(None, euler=(0, 0, 0), euler_seq="XYX")
    with pytest.raises(TargetError, match="quat: .* has zero norm"):
        orientation_matrix(None, quat=(0, 0, 0, 0))
    with pytest.raises(TargetError, match=r"orientation: not a rotation matrix .*det = -1"):
        orientation_matrix(np.diag([1.0, 1.0, -1.0]))

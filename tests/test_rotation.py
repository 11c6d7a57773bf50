"""casadi_interp.rotation (numpy only) against SciPy's Rotation on seeded random inputs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import casadi_interp as ci
from casadi_interp.rotation import euler_to_matrix, matrix_to_quat, quat_to_matrix, rpy_to_matrix
from casadi_interp.task.orientation import EULER_SEQS

PROPER = ("ZYZ", "XYX", "zxz", "yxy")


@pytest.mark.parametrize("seq", EULER_SEQS + PROPER)
def test_euler_matches_scipy(seq):
    rng = np.random.default_rng(sum(map(ord, seq)))  # stable across runs
    for a in rng.uniform(-2 * np.pi, 2 * np.pi, (200, 3)):
        ref = Rotation.from_euler(seq, a).as_matrix()
        np.testing.assert_allclose(euler_to_matrix(seq, a), ref, atol=1e-13)


def test_rpy_is_extrinsic_xyz():
    rng = np.random.default_rng(1)
    for rpy in rng.uniform(-np.pi, np.pi, (100, 3)):
        ref = Rotation.from_euler("xyz", rpy).as_matrix()
        np.testing.assert_allclose(rpy_to_matrix(rpy), ref, atol=1e-13)


@pytest.mark.parametrize("seq", ["XX", "XYZZ", "XyZ", "XXY", "abc", "ZZY"])
def test_bad_euler_sequence(seq):
    with pytest.raises(ValueError, match="Euler sequence"):
        euler_to_matrix(seq, [0.1, 0.2, 0.3])


def test_quat_to_matrix_matches_scipy_unnormalised():
    rng = np.random.default_rng(2)
    for q in rng.normal(size=(500, 4)) * rng.uniform(0.1, 10, (500, 1)):
        ref = Rotation.from_quat(np.r_[q[1:], q[0]]).as_matrix()  # SciPy is scalar last
        np.testing.assert_allclose(quat_to_matrix(q), ref, atol=1e-13)
    with pytest.raises(ValueError, match="non-zero"):
        quat_to_matrix([0, 0, 0, 0])


def test_matrix_to_quat_matches_scipy_including_half_turns():
    rng = np.random.default_rng(3)
    mats = list(Rotation.random(500, random_state=4).as_matrix())
    # near and at 180° about each axis and a random one: the trace is about -1 there
    for ax in (*np.eye(3), rng.normal(size=3)):
        for ang in (np.pi, np.pi - 1e-9, np.pi - 1e-4):
            mats.append(Rotation.from_rotvec(ax / np.linalg.norm(ax) * ang).as_matrix())
    mats.append(np.eye(3))
    for R in mats:
        q = matrix_to_quat(R)
        ref = Rotation.from_matrix(R).as_quat()
        ref = np.r_[ref[3], ref[:3]]
        ref = -ref if ref[0] < 0 else ref
        assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-14
        # q and -q are the same rotation; at w = 0 the sign is a free choice
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-9
        np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-12)


def test_target_orientation_forms_match_scipy():
    rng = np.random.default_rng(5)
    for _ in range(50):
        a = rng.uniform(-np.pi, np.pi, 3)
        seq = EULER_SEQS[rng.integers(len(EULER_SEQS))]
        t = ci.Target([0.1, 0.2, 0.3], euler=a, euler_seq=seq)
        np.testing.assert_allclose(t.orientation, Rotation.from_euler(seq, a).as_matrix(),
                                   atol=1e-12)  # fmt: skip
        t = ci.Target([0, 0, 0], rpy=a)
        np.testing.assert_allclose(t.orientation, Rotation.from_euler("xyz", a).as_matrix(),
                                   atol=1e-12)  # fmt: skip
        q = rng.normal(size=4)
        t = ci.Target([0, 0, 0], quat=q)
        ref = Rotation.from_quat(np.r_[q[1:], q[0]]).as_matrix()
        np.testing.assert_allclose(t.orientation, ref, atol=1e-12)

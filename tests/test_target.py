"""target: the paper's Euler angles against SciPy, the reach sphere against sampled FK, the
out-of-reach reason."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import casadi_interp as ci
from casadi_interp.target import paper_euler, reach_radius, unreachable_reason


def test_paper_euler_inverts_rx_ry_rz():
    rng = np.random.default_rng(1)
    for _ in range(20):
        angles = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        R = Rotation.from_euler("XYZ", angles).as_matrix()  # intrinsic: Rx(r) Ry(p) Rz(y)
        np.testing.assert_allclose(paper_euler(R), angles, atol=1e-12)


def test_reach_sphere_contains_every_sampled_flange_position(irb120):
    centre, r = reach_radius(irb120)
    rng = np.random.default_rng(2)
    Q = rng.uniform(irb120.q_min, irb120.q_max, (300, irb120.dof))
    dist = np.array([np.linalg.norm(irb120.fk(q)[:3, 3] - centre) for q in Q])
    assert dist.max() <= r
    assert dist.max() > 0.8 * r  # and it is not a uselessly loose bound


def test_unreachable_reason_says_how_far(irb120):
    centre, r = reach_radius(irb120)
    far = ci.Target(position=centre + [r + 0.25, 0.0, 0.0])
    msg = unreachable_reason(irb120, far)
    assert "out of reach" in msg and f"{r:.4f} m" in msg and "(0.2500 m too far)" in msg
    assert unreachable_reason(irb120, ci.paper_target()) == ""
    assert unreachable_reason(irb120, ci.JointTarget(q=np.zeros(6))) == ""


def test_paper_target_is_table_iv():
    t = ci.paper_target()
    assert t.position.shape == (3,) and t.orientation.shape == (3, 3)
    np.testing.assert_allclose(t.orientation @ t.orientation.T, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError):
        t.position[0] = 1.0

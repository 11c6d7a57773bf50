"""robot.inertia: a link's rigid-body inertia, checked; moved between frames; two bodies merged
(parallel-axis theorem, written out here by hand)."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp.errors import ModelError
from casadi_interp.robot.inertia import LinkInertia, combine_inertia

from .conftest import random_body_inertia, random_rotation


def test_combine_inertia_is_the_parallel_axis_theorem():
    rng = np.random.default_rng(5)
    ma, mb = 1.3, 0.4
    a = LinkInertia(ma, rng.normal(size=3), random_body_inertia(rng, ma), "a")
    b = LinkInertia(mb, rng.normal(size=3), random_body_inertia(rng, mb), "b")
    c = combine_inertia(a, b)
    com = (ma * a.com + mb * b.com) / (ma + mb)
    expect = np.zeros((3, 3))
    for li in (a, b):  # I_c = I + m (|d|² 1 - d dᵀ), d from the common centre to the body's
        dx, dy, dz = li.com - com
        m = li.mass
        expect += li.inertia + m * np.array([[dy**2 + dz**2, -dx * dy, -dx * dz],
                                             [-dx * dy, dx**2 + dz**2, -dy * dz],
                                             [-dx * dz, -dy * dz, dx**2 + dy**2]])  # fmt: skip
    assert c.mass == ma + mb and c.name == "a"
    np.testing.assert_allclose(c.com, com, atol=1e-15)
    np.testing.assert_allclose(c.inertia, expect, atol=1e-14)
    # two point masses 1 m apart on x: I_yy = I_zz = m1 m2 / (m1 + m2) · 1 m², I_xx = 0
    p = combine_inertia(LinkInertia(2.0, [0, 0, 0]), LinkInertia(1.0, [1, 0, 0]))
    np.testing.assert_allclose(p.com, [1 / 3, 0, 0], atol=1e-15)
    np.testing.assert_allclose(p.inertia, np.diag([0, 2 / 3, 2 / 3]), atol=1e-15)
    z = combine_inertia(LinkInertia(), LinkInertia())
    assert z.mass == 0 and not z.com.any()


def test_transformed_moves_the_com_and_rotates_the_tensor():
    rng = np.random.default_rng(6)
    li = LinkInertia(2.0, [0.1, -0.2, 0.3], random_body_inertia(rng, 2.0), "l")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = random_rotation(rng), [1.0, 2.0, 3.0]
    t = li.transformed(T)
    np.testing.assert_allclose(t.com, T[:3, :3] @ li.com + T[:3, 3], atol=1e-15)
    np.testing.assert_allclose(t.inertia, T[:3, :3] @ li.inertia @ T[:3, :3].T, atol=1e-15)
    np.testing.assert_allclose(np.linalg.eigvalsh(t.inertia), np.linalg.eigvalsh(li.inertia),
                               atol=1e-14)  # fmt: skip


def test_bad_inertia_is_refused_naming_the_link_and_odd_bodies_are_warned():
    with pytest.raises(ModelError, match="link 'l2' mass: -1 must be"):
        LinkInertia(-1, name="l2")
    with pytest.raises(ModelError, match="link 'l2' inertia: .* is not symmetric"):
        LinkInertia(1, inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], name="l2")
    with pytest.raises(ModelError, match=r"link com: expected shape \(3,\)"):
        LinkInertia(1, com=[0, 0])
    li = LinkInertia(1, inertia=np.diag([1.0, 1, 1]))
    with pytest.raises(ValueError):
        li.inertia[0, 0] = 2.0  # read-only
    assert LinkInertia(1, inertia=np.diag([0.1, 0.2, 0.3])).warnings() == []  # a flat plate
    (w,) = LinkInertia(1, inertia=np.diag([0.01, 0.01, 0.5]), name="x").warnings()
    assert "link 'x'" in w and "triangle inequality" in w
    (w,) = LinkInertia(0, inertia=np.eye(3)).warnings()
    assert "zero mass but non-zero inertia" in w

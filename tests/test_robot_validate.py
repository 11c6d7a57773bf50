"""robot.validate: rigid transforms, the home pose within the limits, capsule radii; every
error names the field."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp.errors import ModelError
from casadi_interp.robot.joint import Limits
from casadi_interp.robot.validate import check_home, check_radii, check_transform

from .conftest import random_transform

LIMITS = Limits([-1.0, 0.2], [1.0, 0.5], [1, 1], [1, 1], names=("a", "b"))


def test_check_transform_accepts_rigid_transforms_only():
    check_transform(random_transform(np.random.default_rng(1)), "base")
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ModelError, match="^tool: the 3x3 block is not a rotation matrix"):
        check_transform(mirror, "tool")
    scaled = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(ModelError, match="not a rotation"):
        check_transform(scaled, "tool")
    row = np.eye(4)
    row[3, 0] = 0.5
    with pytest.raises(ModelError, match=r"^base: last row must be \[0, 0, 0, 1\], got \[0.5"):
        check_transform(row, "base")
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(ModelError, match="^base: transform has non-finite entries"):
        check_transform(bad, "base")


def test_check_home_within_the_limits_or_none():
    q = check_home("r", LIMITS, [0.5, 0.3])
    np.testing.assert_array_equal(q, [0.5, 0.3])
    assert not q.flags.writeable
    assert check_home("r", LIMITS, None) is None  # zeros are outside joint b's [0.2, 0.5]
    wide = Limits([-1.0, -1.0], [1.0, 1.0], [1, 1], [1, 1])
    np.testing.assert_array_equal(check_home("r", wide, None), [0.0, 0.0])
    with pytest.raises(ModelError, match=r"robot 'r': home of joint 2 \('b'\) is 0.6, outside"
                                         r" its limits \[0.2, 0.5\]"):  # fmt: skip
        check_home("r", LIMITS, [0.0, 0.6])
    with pytest.raises(ModelError, match=r"robot 'r' home.*shape \(2,\)"):
        check_home("r", LIMITS, [0.0])


def test_check_radii_one_per_link_or_none():
    assert check_radii("r", (), 3) == ()
    assert check_radii("r", [0.05, None, 1], 3) == (0.05, None, 1.0)
    assert isinstance(check_radii("r", [1, None, 2], 3)[0], float)
    with pytest.raises(ModelError, match="collision_radii has 2 entries for 3 links"):
        check_radii("r", [0.1, 0.1], 3)
    for bad in (-0.1, np.inf, True, "0.1"):
        with pytest.raises(ModelError, match=r"collision radius of link 2 is .*>= 0 \[m\]"):
            check_radii("r", [0.1, bad, 0.1], 3)

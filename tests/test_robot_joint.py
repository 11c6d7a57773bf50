"""robot.joint: a joint (kind, rigid origin, unit axis) and the per-joint limits, checked,
read-only, errors naming the joint and the field."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp.errors import ModelError
from casadi_interp.robot.joint import Joint, Limits


def test_joint_axis_is_normalised_and_its_arrays_read_only():
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.2, 0.3]
    j = Joint("j1", "prismatic", T, [0.0, 3.0, 4.0])
    np.testing.assert_array_equal(j.axis, [0.0, 0.6, 0.8])
    np.testing.assert_array_equal(j.origin, T)
    T[0, 3] = 9.0
    assert j.origin[0, 3] == 0.1  # a copy
    with pytest.raises(ValueError):
        j.axis[0] = 1.0


@pytest.mark.parametrize(
    "kind, origin, axis, pattern",
    [("spherical", np.eye(4), [0, 0, 1], r"joint 'j'.*kind 'spherical'.*revolute"),
     ("revolute", np.diag([1.0, 1, -1, 1]), [0, 0, 1], r"joint 'j' origin.*not a rotation"),
     ("revolute", np.eye(3), [0, 0, 1], r"joint 'j' origin.*shape \(4, 4\)"),
     ("revolute", np.eye(4), [0, 0, 0], r"joint 'j': axis \[0.0, 0.0, 0.0\] must be a non-zero"),
     ("revolute", np.eye(4), [0, 1], r"joint 'j' axis.*shape \(3,\)")],
)  # fmt: skip
def test_bad_joint_is_refused_naming_it(kind, origin, axis, pattern):
    with pytest.raises(ModelError, match=pattern):
        Joint("j", kind, origin, axis)


def test_limits_default_to_inf_and_name_the_joint_and_field():
    lim = Limits([-1, 0], [1, 0.5], [2, 0.3], [10, 50], names=("a", "b"))
    assert lim.dof == 2 and lim.names == ("a", "b")
    assert np.all(np.isinf(lim.a_max)) and np.all(np.isinf(lim.j_max))
    assert Limits([0], [1], [1], [1]).names == ("joint1",)
    with pytest.raises(ModelError, match=r"joint 2 \('b'\): q_min = 1 > q_max = 0.5"):
        Limits([-1, 1], [1, 0.5], [2, 0.3], [10, 50], names=("a", "b"))
    with pytest.raises(ModelError, match=r"joint 1 \('a'\): tau_max = 0 must be > 0"):
        Limits([-1, 0], [1, 0.5], [2, 0.3], [0, 50], names=("a", "b"))
    with pytest.raises(ModelError, match=r"a_max of joint 2 \('b'\) is NaN"):
        Limits([-1, 0], [1, 0.5], [2, 0.3], [10, 50], a_max=[1, np.nan], names=("a", "b"))
    with pytest.raises(ModelError, match=r"v_max.*shape \(2,\)"):
        Limits([-1, 0], [1, 0.5], [2], [10, 50])

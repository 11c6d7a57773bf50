"""Robot.with_limits: a new robot with the given limits (scalars broadcast), validated at the
boundary; the planner and the dense check honour the new acceleration limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.results.serialize import robot_from_dict, robot_to_dict


def test_with_limits_sets_broadcasts_and_keeps():
    robot = ci.load_robot("irb120")
    new = robot.with_limits(a_max=20.0, j_max=[100, 200, 300, 400, 500, 600],
                            v_max=[1, 1, 1, 2, 2, 2])  # fmt: skip
    assert np.array_equal(new.limits.a_max, np.full(6, 20.0))
    assert np.array_equal(new.j_max, [100, 200, 300, 400, 500, 600])
    assert np.array_equal(new.v_max, [1, 1, 1, 2, 2, 2])
    # what was not given is kept, and the original is untouched (frozen data)
    assert np.array_equal(new.tau_max, robot.tau_max)
    assert np.array_equal(new.q_min, robot.q_min)
    assert np.array_equal(robot.a_max, ci.load_robot("irb120").a_max)
    assert not np.any(robot.a_max == 20.0)
    assert not new.a_max.flags.writeable
    assert new != robot and new.fingerprint != robot.fingerprint
    assert new.source["added"][-1]["kind"] == "limits"
    assert new.source["added"][-1]["a_max"] == [20.0] * 6
    assert robot.with_limits() is robot
    # round trip through result.json's robot record
    back = robot_from_dict(robot_to_dict(new))
    assert back == new


def test_with_limits_position_limits_and_infinite():
    robot = ci.load_robot("irb120")
    new = robot.with_limits(q_min=-1.0, q_max=[1, 1, 1, 1, 1, math.inf], tau_max=math.inf)
    assert np.array_equal(new.q_min, np.full(6, -1.0))
    assert new.q_max[5] == math.inf
    assert np.all(np.isinf(new.tau_max))


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(a_max=[1, 2, 3]), ["a_max", "shape (6,)", "(3,)"]),
        (dict(a_max=[[1] * 6]), ["a_max", "shape (6,)"]),
        (dict(j_max=[1, 2, float("nan"), 4, 5, 6]), ["j_max", "joint 3", "NaN"]),
        (dict(v_max=[1, 2, 3, -4, 5, 6]), ["v_max", "joint 4", "-4", "> 0"]),
        (dict(tau_max=0.0), ["tau_max", "joint 1", "> 0"]),
        (dict(a_max="fast"), ["a_max", "'fast'"]),
        (dict(a_max=True), ["a_max", "True"]),
        (dict(q_min=[0, 0, 2, 0, 0, 0], q_max=1.0), ["joint 3", "q_min = 2", "q_max = 1"]),
        (dict(q_min=math.inf), ["q_min", "joint 1", "inf"]),
        (dict(q_min=0.5), ["home", "joint 1", "outside"]),
    ],
)
def test_with_limits_rejects(kwargs, words):
    robot = ci.load_robot("irb120")
    with pytest.raises(ci.InputError) as e:
        robot.with_limits(**kwargs)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_plan_honours_acceleration_limit():
    """A tight a_max binds: the plan keeps |q̈| within it on the dense grid (an independent
    finite difference of the sampled velocity), the unlimited one exceeds it."""
    robot = ci.load_robot("irb120")
    target = ci.Target(position=robot.fk(robot.home)[:3, 3] + [0.0, 0.15, -0.1])
    free = ci.plan(robot, target, duration=1.0)
    peak = np.abs(free.trajectory.acceleration(free.trajectory.dense_times())).max(axis=0)
    a_max = 0.7 * peak.max()
    tight = robot.with_limits(a_max=a_max)
    res = ci.plan(tight, target, duration=1.0, raise_on_failure=False)
    assert res.success, res.message
    t = np.linspace(0.0, 1.0, 4001)
    v = res.trajectory.velocity(t)
    a_fd = np.diff(v, axis=0) / np.diff(t)[:, None]
    assert np.abs(a_fd).max() <= a_max * (1 + 1e-3)
    assert peak.max() > a_max


def test_dh_file_reads_a_max_and_j_max_in_its_angle_unit(tmp_path):
    """The documented DH keys a_max/j_max: read, converted from angle_unit, absent = inf."""
    joint = ('[[joints]]\nd = 0.3\na = 0.0\nalpha = 90.0\nq_min = -90.0\nq_max = 90.0\n'
             'v_max = 180.0\ntau_max = 10.0\nmass = 1.0\ncom = [0.0, 0.0, 0.1]\n')  # fmt: skip
    text = ('name = "two"\nangle_unit = "deg"\n' + joint + "a_max = 360.0\nj_max = 3600.0\n"
            + joint)  # fmt: skip
    p = tmp_path / "two.toml"
    p.write_text(text)
    robot = ci.load_robot(str(p))
    assert robot.a_max[0] == pytest.approx(2 * math.pi)
    assert robot.j_max[0] == pytest.approx(20 * math.pi)
    assert math.isinf(robot.a_max[1]) and math.isinf(robot.j_max[1])

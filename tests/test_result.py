"""result: JSON round trips (spliced, joint-target, format version 2)."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci


def test_joint_target_result_round_trips(tmp_path):
    """A plan to a JointTarget saves and loads (target_from_dict), exactly."""
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.JointTarget(q=[0.3, 0.2, -0.1, 0.0, 0.4, 0.1]), 1.5)
    res.save(tmp_path / "j.json")
    back = ci.load_result(tmp_path / "j.json")
    assert isinstance(back.target, ci.JointTarget)
    np.testing.assert_array_equal(back.target.q, res.target.q)
    assert back.trajectory == res.trajectory

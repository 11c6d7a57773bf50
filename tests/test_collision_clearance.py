"""collision.clearance: the clearance report's keys."""

from __future__ import annotations

import casadi_interp as ci
from casadi_interp import collision as col
from casadi_interp.collision import Box, Capsule, Plane

from .test_collision_checker import dipping_trajectory


def test_clearance_report_keys():
    """Keys: "floor" (when asked), "obstacle <i>" per obstacle, "self a/b" per checked pair."""
    robot = ci.load_robot("irb120")
    model = robot.collision_model()
    t, Q = dipping_trajectory(21)
    obs = [Box((0.5, 0.0, 0.2), (0.1, 0.1, 0.1)), Capsule((0, 0.5, 0), (0, 0.5, 1), 0.05),
           Plane((0, 1, 0), -1.0)]  # fmt: skip
    res = col.check(robot, model, Q, t, obs, floor=True, self_collision=True)
    selfs = {f"self {model.links[i]}/{model.links[j]}" for i, j in model.checked_pairs()}
    assert set(res.clearance) == {"floor", "obstacle 0", "obstacle 1", "obstacle 2"} | selfs
    assert all(isinstance(v, float) for v in res.clearance.values())
    only = col.check(robot, model, Q, t, obs[:1])
    assert set(only.clearance) == {"obstacle 0"}
    assert col.check(robot, None, Q[:1], None, (), floor=True).clearance.keys() == {"floor"}

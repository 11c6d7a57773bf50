"""A failed result whose message names binding limits carries them as Violation objects."""

from __future__ import annotations

import dataclasses

import numpy as np

import casadi_interp as ci
from casadi_interp.planning.diagnose import Diagnosis, diagnose, evidence, explain

from .test_results_export import handmade


def test_diagnosis_keeps_the_binding_limits_as_violations():
    """T = 0.05 s from rest to a pose far away: the IK-steered trajectory breaks limits."""
    robot = ci.load_robot("irb120")
    q = np.array([0.5, 0.3, -0.2, 0.1, 0.4, 0.2])
    target = ci.Target.from_pose(robot.fk(q))
    diag = diagnose(robot, 4, 6, np.zeros((4, 6)), target, 0.05)
    assert diag.ik and diag.binding and len(diag.violations) == len(diag.binding)
    for (j, name, qty, ratio), v in zip(diag.binding, diag.violations):
        assert isinstance(v, ci.Violation)
        assert (v.joint_index, v.joint, v.quantity) == (j, name, qty) and v.ratio == ratio


def test_a_result_missing_the_target_without_own_violations_gets_the_binding_ones():
    res = dataclasses.replace(handmade(), success=False, status="target_not_reached",
                              errors={"position": 0.1, "rotation": 0.1, "twist": 0.1})  # fmt: skip
    v = ci.Violation("joint2", 1, "velocity", 0.02, 9.0, 4.36)
    diag = Diagnosis(True, (0.0,) * 6, ((1, "joint2", "velocity", v.ratio),), 1.0,
                     violations=(v,))
    cls, msg = explain(res, diag)
    assert "binding limits: joint 2 (joint2) velocity" in msg
    assert evidence(res, diag) == (v,)
    own = dataclasses.replace(res, violations=(ci.Violation("joint1", 0, "torque", 0.1, 9, 4),))
    assert evidence(own, diag) == own.violations  # its own evidence comes first
    assert evidence(res, Diagnosis(ik=False)) == ()


def test_messages_lead_with_the_fact_a_user_can_act_on():
    """The binding limits (or the missing IK solution) come first, the status and the final
    errors after, in parentheses."""
    res = dataclasses.replace(handmade(), success=False, status="target_not_reached",
                              errors={"position": 0.1, "rotation": 0.1, "twist": 0.1})  # fmt: skip
    v = ci.Violation("joint2", 1, "velocity", 0.02, 9.0, 4.36)
    diag = Diagnosis(True, (0.0,) * 6, ((1, "joint2", "velocity", v.ratio),), 2.5,
                     planned=True, violations=(v,))
    _, msg = explain(res, diag)
    assert msg.startswith("binding limits: joint 2 (joint2) velocity")
    assert msg.index("2.5 s works") < msg.index("target_not_reached") < msg.index("final position")
    _, msg = explain(res, Diagnosis(ik=False))
    assert msg.startswith("no IK solution of this pose within the joint limits")
    assert msg.index("unreachable") < msg.index("target_not_reached")


def test_no_longer_duration_is_suggested_when_this_one_is_enough():
    """The diagnosis's smooth move meets every limit at T itself: "a longer duration (e.g. T
    or more)" would be no advice; the message says the solver missed it instead."""
    res = dataclasses.replace(handmade(), success=False, status="infeasible",
                              errors={"position": 0.1, "rotation": 0.1, "twist": 0.1})  # fmt: skip
    T = res.duration
    _, msg = explain(res, Diagnosis(True, (0.0,) * 6, (), T))
    assert "longer duration" not in msg and "solver found no plan" in msg
    # an estimate from the limits that was not planned is not named as a duration to try
    _, msg = explain(res, Diagnosis(True, (0.0,) * 6, (), 2 * T))
    assert "longer duration" in msg and f"{2 * T:.3g} s" not in msg and 'duration="min"' in msg


def test_a_missed_via_point_is_named_where_the_goal_at_t_is_met():
    """The goal at T met to 1e-14 but a via-point out of reach (0.9 m, the IRB-120 reaches
    ~0.58 m): the message names the via-point's time and error, the extras carry it, and a
    met via-point (the unit result, errors within tolerance) adds nothing."""
    robot = ci.load_robot("irb120")
    via = [ci.Waypoint(time=1.0, target=ci.Target(position=[0.9, 0.0, 0.3]))]
    res = ci.plan(robot, ci.paper_target(), 2.0, via=via, raise_on_failure=False)
    assert not res.success and res.status == "target_not_reached"
    (t, err), = res.extras["waypoint_errors"]
    assert t == 1.0 and err > 0.1  # 0.9 m against a ~0.58 m reach
    assert f"via-point at t = 1 s missed by {err:.2e}" in res.message
    met = dataclasses.replace(handmade(), success=False, status="target_not_reached",
                              errors={"position": 0.1, "rotation": 0.1, "twist": 0.1},
                              extras={"waypoint_errors": [[1.0, 1e-12]]})  # fmt: skip
    assert "via-point" not in explain(met, Diagnosis(ik=False))[1]

"""outcome: a failed result is returned, or raised as the matching PlanningError keeping it."""

from __future__ import annotations

import types

import pytest

import casadi_interp as ci
from casadi_interp.errors import PlanningError, TargetError, UnreachableError
from casadi_interp.planning.outcome import raise_or_return


def test_raise_or_return_keeps_the_result_on_the_exception():
    res = types.SimpleNamespace(status="max_iter", message="no convergence")
    assert raise_or_return(res, False) is res
    with pytest.raises(PlanningError, match=r"^no convergence \(planning failed: max_iter\)") as e:
        raise_or_return(res, True)
    assert e.value.result is res and not isinstance(e.value, UnreachableError)
    far = types.SimpleNamespace(status="unreachable", message="0.3 m too far")
    with pytest.raises(UnreachableError, match="0.3 m too far") as e:
        raise_or_return(far, True)
    assert isinstance(e.value, TargetError) and e.value.result is far


def test_the_clearance_report_is_made_when_first_read_and_equals_the_eager_one(monkeypatch):
    """A plan's result.clearance is computed on first access, once, and equals
    clearance_report (floor and link-axis self distances, plus the workspace's exact ones)."""
    import pickle

    import casadi_interp as ci
    from casadi_interp.check import verify
    from casadi_interp.planning import outcome

    calls = []
    eager = outcome.clearance_report

    def counted(robot, traj, exact):
        calls.append(1)
        return eager(robot, traj, exact)

    monkeypatch.setattr(outcome, "clearance_report", counted)
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.paper_target(), 2.0)
    assert calls == []  # planning did not make it
    chk = verify.check(res.trajectory, robot, ci.paper_target())
    ref = eager(robot, res.trajectory, chk.clearance)
    assert "floor" in ref and any(k.startswith("self ") for k in ref)
    assert dict(res.clearance) == ref and res.clearance == ref
    assert res.clearance["floor"] < 0 and calls == [1]
    assert len(res.clearance) == len(ref) and calls == [1]  # once
    assert pickle.loads(pickle.dumps(res.clearance)) == ref
    with pytest.raises(TypeError):
        res.clearance["floor"] = 1.0  # type: ignore[index]


def test_a_pose_without_ik_solution_says_so_first():
    """Inside the reach sphere but no in-limit IK solution of the pose (the flange at the
    base, level): the message leads with that, the attempts tried after; in well under the
    time of a solve, and no duration is suggested."""
    import casadi_interp as ci

    res = ci.plan(ci.load_robot("irb120"), ci.Target((0.0, 0.0, 0.05), rpy=(0, 0, 0)), 2.0,
                  raise_on_failure=False)  # fmt: skip
    assert not res.success and res.suggested_duration is None
    assert res.message.startswith("no IK solution of this pose within the joint"), res.message
    assert res.message.index("unreachable") < res.message.index("tried: ")


def test_a_named_engine_too_short_gets_a_duration_that_plans():
    """solver="sqp-gn" at T = 0.3 s (the minimum time is ~0.96 s): the failure names a
    duration found by the dense SQP's search, planned and checked; sqp-gn itself plans the
    target at that duration (its dense check passes)."""
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.paper_target(), 0.3, solver="sqp-gn", raise_on_failure=False)
    assert not res.success and res.suggested_duration is not None
    assert f"{res.suggested_duration:.3g} s works (planned by the dense SQP" in res.message
    again = ci.plan(robot, ci.paper_target(), res.suggested_duration, solver="sqp-gn")
    assert again.success and again.duration == res.suggested_duration

"""Every engine plans every task family: one NLP, lowered to each (issue #19).

Each plan is judged independently of the NLP's graphs: the end state by the numpy DH FK and a
Pinocchio model of the IRB-120 (tests/oracles.py), the via-points likewise at their times,
positions / velocities / torques on a dense grid of the exact polynomial (Pinocchio RNEA), and
the distances to the floor / the obstacle by the library's numpy checker (a separate code path
from the CasADi rows)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.check import verify

from .oracles import PinIRB120, numpy_fk

ENGINES = ["sqp", "ipopt", "ipopt-lbfgs", "sqp-gn", "slsqp"]
Q_GOAL = np.array([0.4, 0.3, 0.2, 0.3, 0.4, 0.5])
Q_VIA = np.array([0.2, 0.15, 0.05, 0.1, 0.2, 0.25])
RADII = {"link1": 0.07, "link2": 0.06, "link3": 0.06, "link4": 0.05, "link5": 0.05,
         "link6": 0.03}  # fmt: skip


def _families():
    Tg = numpy_fk(Q_GOAL)
    p, R = Tg[:3, 3], Tg[:3, :3]
    p_via = numpy_fk(Q_VIA)[:3, 3]
    return {
        "full pose": (ci.Target(position=p, orientation=R), {}),
        "position": (ci.Target(position=p), {}),
        "axis": (ci.Target(position=p, axis=R[:, 2]), {}),
        "tolerances": (ci.Target(position=p, orientation=R, position_tolerance=0.002,
                                 orientation_tolerance=0.02), {}),
        "free twist": (ci.Target(position=p, orientation=R, linear_velocity=None,
                                 angular_velocity=None), {}),
        "joint": (ci.JointTarget(q=Q_GOAL), {}),
        "via position": (ci.Target(position=p, orientation=R),
                         {"via": [ci.Waypoint(time=1.0, target=ci.Target(position=p_via))]}),
        "via q": (ci.Target(position=p, orientation=R),
                  {"via": [ci.Waypoint(time=1.0, q=Q_VIA)]}),
        "smooth end": (ci.Target(position=p, orientation=R), {"end": "smooth"}),
        "floor": (ci.Target(position=p, orientation=R), {"floor": True, "radii": RADII}),
        "sphere": (ci.Target(position=p, orientation=R),
                   {"obstacles": [ci.Sphere(center=(0.45, 0.25, 0.25), radius=0.05)]}),
        "torque smoothness": (ci.Target(position=p, orientation=R), {"smoothness": "torque"}),
    }  # fmt: skip


FAMILIES = _families()
#: the engines built around (Ipopt) and the default (the dense SQP) run every family; the
#: others (limited-memory Ipopt, sqpmethod, SLSQP: 5-60 s a plan here) a family of each kind
#: (a partial goal, a tolerance, a joint goal, a via-point, the workspace) to keep CI short;
#: benchmarks/bench_engines.py runs the whole matrix
SUBSET = ("axis", "tolerances", "joint", "via q", "sphere")
CASES = [(e, f) for e in ENGINES for f in FAMILIES
         if e in ("sqp", "ipopt") or f in SUBSET]  # fmt: skip


@pytest.fixture(scope="module")
def pin():
    return PinIRB120()


def _reached(pin, target, q, qd, tol=1e-6):
    T = numpy_fk(q)
    P, tw = pin.pose_twist(q, qd)
    np.testing.assert_allclose(T, P, atol=1e-9)  # two independent FKs agree
    if isinstance(target, ci.JointTarget):
        np.testing.assert_allclose(q, target.q, atol=tol)
        return
    err = np.linalg.norm(T[:3, 3] - target.position)
    assert err <= target.position_tolerance + tol
    if target.orientation is not None:
        c = np.clip((np.trace(target.orientation.T @ T[:3, :3]) - 1) / 2, -1, 1)
        assert np.arccos(c) <= target.orientation_tolerance + 1e-5
    if target.axis is not None:
        assert T[:3, :3] @ target.tool_axis @ target.axis == pytest.approx(1.0, abs=1e-8)
    if target.linear_velocity is not None:
        np.testing.assert_allclose(tw[:3], target.linear_velocity, atol=tol)


@pytest.mark.parametrize("engine, family", CASES)
def test_every_engine_plans_every_task_family(irb120, pin, engine, family):
    target, kw = FAMILIES[family]
    kw = dict(kw)
    res = ci.plan(irb120, target, 2.0, solver=engine, raise_on_failure=False, **kw)
    assert res.success, (engine, family, res.status, res.message)
    assert all(a.name.startswith("stage 1") or "ipopt" not in a.name or engine == "ipopt"
               for a in res.attempts)  # a named engine runs alone (no Ipopt fallback)
    traj = res.trajectory
    T = traj.duration
    x = traj.sample(T)[0]
    _reached(pin, target, x[0], x[1])
    for w in kw.get("via", []):
        s = traj.sample(w.time)[0]
        _reached(pin, w.target, s[0], s[1])
    if kw.get("end") == "smooth":
        np.testing.assert_allclose(x[2:4], 0.0, atol=1e-7)
    t = np.linspace(0, T, 801)
    S = traj.sample(t)
    lim = irb120.limits
    tol = 1e-6
    assert np.all(S[:, 0] >= lim.q_min - tol) and np.all(S[:, 0] <= lim.q_max + tol)
    assert np.all(np.abs(S[:, 1]) <= lim.v_max * (1 + tol))
    tau = np.array([pin.rnea(s[0], s[1], s[2]) for s in S[::4]])
    assert np.all(np.abs(tau) <= lim.tau_max * (1 + tol))
    if kw.get("floor") or kw.get("obstacles"):
        assert min(res.clearance.values()) >= 0.01 - 1e-6, res.clearance


def test_sqp_gn_plans_feasible_tight_ur5_moving_starts_one_after_another():
    """Tight UR5 moving starts (benchmarks/tight_targets.py: an in-class plan exists at the
    case's duration; both planned by the dense SQP at 0.7 of it) on one sqp-gn planner, in
    turn: without sqpmethod's elastic mode a linearisation qpOASES called infeasible (its hot
    start from the previous solve's working set) sent the SQP off (200 iterations, constraint
    violation 1 -> 33) and the second failed. Each plan passes the independent check."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import tight_targets

    ur5 = ci.load_robot("ur5")
    cases = tight_targets.tight_cases(ur5, 4, seed=0)
    planner = ci.Planner(ur5, solver="sqp-gn")
    for c in (cases[3], cases[1]):
        res = planner.plan(c.target, 0.7 * c.duration, start=c.start, raise_on_failure=False)
        assert res.success, res.message
        assert {a.solver for a in res.attempts} <= {"sqp", "sqp-gn"}  # stage 1 on the SQP
        assert verify.check(res.trajectory, ur5, c.target).ok
        np.testing.assert_allclose(res.trajectory.sample(0.0)[0][:4], c.start, atol=1e-9)

"""redundancy: the end state on a redundant arm's goal manifold that minimises the steered
guess's smoothness. F is checked against a sampled ∫ jerk² minimised by its own KKT system;
the optimum meets the goal (the robot's FK) within the limits and lowers F; the Panda's plan
from it is within every limit on a dense grid and starts from the seed it gives."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.motion.trajectory import Trajectory
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.planning import redundancy
from casadi_interp.planning.attempt import Case

T = 2.0


@pytest.fixture(scope="module")
def panda():
    return ci.load_robot("panda")


def _sampled_value(spec, X0, e, n=40001):
    """min over one joint's controls of ∫ jerk² (trapezoid on n samples of the exact
    polynomial) with its end (q, q̇) = e: the KKT system of the sampled quadratic."""
    k = spec.intervals
    t = np.linspace(0.0, T, n)
    w = np.full(n, T / (n - 1))
    w[[0, -1]] *= 0.5

    def jerk_and_end(U):
        tr = Trajectory(T, X0, U.reshape(k, 1))
        return tr.sample(t)[:, 3, 0], tr.state(T)[:2, 0]

    a, c0 = jerk_and_end(np.zeros(k))
    cols = [jerk_and_end(np.eye(k)[i]) for i in range(k)]
    B = np.stack([c[0] - a for c in cols], axis=1)
    C = np.stack([c[1] - c0 for c in cols], axis=1)
    H = 2 * B.T @ (w[:, None] * B)
    g = 2 * B.T @ (w * a)
    K = np.block([[H, C.T], [C, np.zeros((2, 2))]])
    u = np.linalg.solve(K, np.r_[-g, e - c0])[:k]
    return float(np.sum(w * (a + B @ u) ** 2))


def test_the_end_quadratic_is_the_sampled_minimum_of_the_jerk_integral():
    """F(e) = V(e) − V(e_free): V the least ∫ jerk² reaching the end (q, q̇) = e, sampled
    independently of the Gauss–Legendre quadrature; from a moving start, over several ends."""
    spec = ProblemSpec(4, 6)
    X0 = np.array([[0.2], [0.5], [-0.3], [1.0]])
    e_free, M = redundancy.end_quadratic(spec, X0, T)
    v_free = _sampled_value(spec, X0, e_free[:, 0])
    rng = np.random.default_rng(3)
    for e in (e_free[:, 0] + rng.normal(size=2) for _ in range(4)):
        d = e - e_free[:, 0]
        assert _sampled_value(spec, X0, e) - v_free == pytest.approx(0.5 * d @ M @ d,
                                                                     rel=1e-6)  # fmt: skip
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_it_applies_only_to_a_redundant_exact_full_goal(panda):
    irb = ci.load_robot("irb120")
    tgt = ci.Target.from_pose(panda.fk(panda.home))
    spec = ProblemSpec()
    assert redundancy.applies(panda, spec, tgt, ())
    assert not redundancy.applies(irb, spec, ci.paper_target(), ())
    assert not redundancy.applies(panda, spec, tgt, (ci.Waypoint(time=1.0, target=tgt),))
    loose = ci.Target(position=tgt.position, orientation=tgt.orientation,
                      position_tolerance=1e-3)  # fmt: skip
    assert not redundancy.applies(panda, spec, loose, ())
    assert not redundancy.applies(panda, ProblemSpec(smoothness="torque"), tgt, ())


def test_the_optimal_end_meets_the_goal_within_the_limits_and_lowers_f(panda):
    """From stage 1's end on a witnessed Panda target: the optimum meets pose and twist (the
    robot's FK) to 1e-9, lies within the position and velocity limits, has F no higher than
    stage 1's end, and the plan's first guess steers to it."""
    planner = ci.Planner(panda, solver="sqp")
    rng = np.random.default_rng(11)
    q1 = panda.home + rng.uniform(-0.4, 0.4, 7)
    qd1 = rng.uniform(-0.2, 0.2, 7)
    tw = panda.twist(q1, qd1)
    target = ci.Target.from_pose(panda.fk(q1), tw[:3], tw[3:])
    X0 = np.zeros((4, 7))
    X0[0] = panda.home
    case = Case(X0, target, T, planner.spec)
    end = planner._stage1(case)[0]
    best = redundancy.optimal_end(panda, planner.spec, X0, T, target, (), end)
    assert redundancy.optimal_end(ci.load_robot("irb120"), planner.spec, X0[:, :6], T,
                                  ci.paper_target(), (), end[:, :6]) is None  # fmt: skip
    assert best is not None and best.shape == end.shape
    q, qd = best[0], best[1]
    np.testing.assert_allclose(panda.fk(q), target.pose, atol=1e-9)
    np.testing.assert_allclose(panda.twist(q, qd), target.twist, atol=1e-9)
    lim = panda.limits
    assert np.all((q >= lim.q_min) & (q <= lim.q_max)) and np.all(np.abs(qd) <= lim.v_max)
    e_free, M = redundancy.end_quadratic(planner.spec, X0, T)

    def F(E):
        d = np.stack([E[0] - e_free[0], E[1] - e_free[1]])
        return 0.5 * np.einsum("im,ij,jm->", d, M, d)

    assert F(best) <= F(end) + 1e-12
    guesses = planner._paper_seed(case, None)[0]
    k = planner.spec.intervals
    np.testing.assert_allclose(Trajectory(T, X0, guesses[0].reshape(k, 7)).knots[-1][:2],
                               best[:2], atol=1e-9)  # fmt: skip
    res = planner.plan(target, T, q0=panda.home)
    assert res.success and res.winner == "reach/paper-seeded"
    t = np.linspace(0.0, T, 4001)
    S = res.trajectory.sample(t)
    assert np.all(np.abs(S[:, 1]) <= lim.v_max * (1 + 1e-6))
    assert np.all((S[:, 0] >= lim.q_min - 1e-9) & (S[:, 0] <= lim.q_max + 1e-9))
    np.testing.assert_allclose(panda.fk(res.trajectory.state(T)[0]), target.pose, atol=1e-7)


def test_prepare_builds_the_solver_for_a_redundant_arm_only(panda):
    redundancy._SOLVERS.clear()
    ci.Planner(ci.load_robot("ur5")).prepare()
    assert not redundancy._SOLVERS
    ci.Planner(panda).prepare()
    assert len(redundancy._SOLVERS) == 1

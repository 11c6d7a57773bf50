"""The dense SQP's nonlinear function (casadi_interp/solvers/sqp_function.py): its torques are
the robot's RNEA over τ_max, its distance rows and goal rows have the shapes the back-end chains
to U, its Jacobians equal central differences, and the value-only call equals the full one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp import rules
from casadi_interp.nlp.problem import Problem
from casadi_interp.solvers.sqp_function import SqpFunction
from casadi_interp.task.goal import goal_spec
from casadi_interp.task.task import CollisionSpec, TaskSpec


@pytest.fixture(scope="module")
def irb():
    return ci.load_robot("irb120")


@pytest.fixture(scope="module")
def function(irb):
    spec = ci.Planner(irb).spec
    target = ci.Target(position=[0.35, 0.1, 0.45], rpy=(3.0, 0.2, 0.1))
    goals = (goal_spec(target, irb.dof),)
    coll = CollisionSpec(floor=True, model=irb.collision_model())
    spec = dataclasses.replace(spec, task=TaskSpec(goals, "free", coll))
    problem = Problem(irb, spec)  # the floor's numbers follow the goal's
    fn = SqpFunction(irb, spec, goals, coll, None, problem.n_obstacle, rules.point_times(spec))
    _, gp, _, _ = problem.unpack(problem.parameters(np.zeros((4, irb.dof)), target, 2.0))
    return fn, gp


def _states(fn, rng):
    D = rng.uniform(-0.5, 0.5, (3, fn.P, fn.m))
    DG = rng.uniform(-0.5, 0.5, (2, 1, fn.m))
    return D, DG


def test_torques_are_the_rnea_over_the_scale(irb, function):
    fn, gp = function
    D, DG = _states(fn, np.random.default_rng(1))
    tau, dtau, dist, ddist, e, de, loss = fn.evaluate(D, DG, gp)
    assert tau.shape == (fn.P, fn.m) and dtau.shape == (fn.P, 3 * fn.m, fn.m)
    assert dist.shape == (fn.P, fn.n_dist) and ddist.shape == (fn.P, fn.m, fn.n_dist)
    assert e.shape == (fn.ne,) and de.shape == (2 * fn.m, fn.ne) and loss.shape == (1,)
    assert fn.n_dist > 0 and fn.n_path == 0 and fn.library is None
    for p in (0, fn.P - 1):
        want = irb.inverse_dynamics(D[0, p], D[1, p], D[2, p]) / fn.tau_scale
        np.testing.assert_allclose(tau[p], want, rtol=1e-10, atol=1e-10)


def test_jacobians_equal_central_differences_and_values_match(function):
    fn, gp = function
    D, DG = _states(fn, np.random.default_rng(2))
    tau, dtau, dist, ddist, e, de, loss = fn.evaluate(D, DG, gp)
    val = fn.evaluate(D, DG, gp, jac=False)
    assert val[1] is None and val[3] is None and val[5] is None
    for a, b in zip((tau, dist, e, loss), val[0::2] + (val[6],)):
        np.testing.assert_array_equal(a, b)
    h, p, j = 1e-6, 3, 2
    for r in range(3):  # ∂τ(p)/∂q^(r)_j
        Dp, Dm = D.copy(), D.copy()
        Dp[r, p, j] += h
        Dm[r, p, j] -= h
        up, dn = fn.evaluate(Dp, DG, gp, jac=False), fn.evaluate(Dm, DG, gp, jac=False)
        np.testing.assert_allclose((up[0][p] - dn[0][p]) / (2 * h), dtau[p, r * fn.m + j],
                                   rtol=1e-5, atol=1e-6)  # fmt: skip
        if r == 0:
            np.testing.assert_allclose((up[2][p] - dn[2][p]) / (2 * h), ddist[p, j],
                                       rtol=1e-5, atol=1e-6)  # fmt: skip
    for r in range(2):  # ∂e/∂[q_g; q̇_g]
        Gp, Gm = DG.copy(), DG.copy()
        Gp[r, 0, j] += h
        Gm[r, 0, j] -= h
        up, dn = fn.evaluate(D, Gp, gp, jac=False), fn.evaluate(D, Gm, gp, jac=False)
        np.testing.assert_allclose((up[4] - dn[4]) / (2 * h), de[r * fn.m + j],
                                   rtol=1e-5, atol=1e-6)  # fmt: skip

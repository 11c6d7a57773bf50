"""The dense SQP's reach objective (casadi_interp/solvers/sqp_objective.py): the jerk quadratic
and the torque quadrature equal the problem's own objective, their gradients equal central
differences, and the torque objective's Gauss–Newton Hessian is PSD."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.solvers.sqp_objective import SmoothnessObjective


@pytest.fixture(scope="module")
def irb():
    return ci.load_robot("irb120")


@pytest.mark.parametrize("smoothness", ["jerk", "torque"])
def test_objective_is_the_problems_and_its_gradient_is_exact(irb, smoothness):
    spec = ProblemSpec(4, 6, "reach", 3, smoothness)
    problem = Problem(irb, spec)
    obj = SmoothnessObjective(irb, spec)
    rng = np.random.default_rng(5)
    X0 = np.zeros((4, irb.dof))
    X0[0] = rng.uniform(-0.5, 0.5, irb.dof)
    X0[1] = rng.uniform(-0.3, 0.3, irb.dof)
    T = 1.7
    p = problem.parameters(X0, ci.paper_target(), T)
    ctx = obj.context(X0, T / spec.intervals)
    assert set(ctx) == {"tquad" if smoothness == "torque" else "quad"}
    x = rng.standard_normal(problem.n_x)
    f, grad, H = obj.evaluate(x, ctx)
    want = float(problem.objective_fn(x, p))
    assert abs(f - want) <= 1e-10 * (1 + abs(want))
    assert obj.evaluate(x, ctx, jac=False)[:2] == (f, None)
    h = 1e-6
    for c in (0, 7, 35):
        e = np.zeros_like(x)
        e[c] = h
        fd = (obj.evaluate(x + e, ctx, jac=False)[0] - obj.evaluate(x - e, ctx, jac=False)[0])
        assert abs(fd / (2 * h) - grad[c]) <= 1e-5 * (1 + abs(grad[c]))
    assert H.shape == (x.size, x.size)
    assert np.linalg.eigvalsh(0.5 * (H + H.T)).min() >= -1e-8 * np.abs(H).max()

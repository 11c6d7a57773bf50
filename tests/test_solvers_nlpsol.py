"""solvers.nlpsol: Ipopt through casadi.nlpsol on a tiny convex NLP with a closed-form answer,
the per-iteration history it records, and sqpmethod's CPU budget."""

from __future__ import annotations

import types

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.solvers import CPU_BUDGET_STATUS
from casadi_interp.solvers.nlpsol import NlpsolBackend

# min (x0 − p)² + (x1 − 1)² + x2²  s.t.  x0 + x1 + x2 = 1,  x0 ≤ 1.2; at p = 3 the bound is
# active (the unbounded optimum has x0 = 2) and the KKT conditions give x* = (1.2, 0.4, −0.6).
X_STAR = np.array([1.2, 0.4, -0.6])


def tiny_problem():
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p")
    f = (x[0] - p) ** 2 + (x[1] - 1) ** 2 + x[2] ** 2
    g = ca.vertcat(x[0] + x[1] + x[2], x[0])
    ns = types.SimpleNamespace(
        nlp={"x": x, "p": p, "f": f, "g": g},
        lbg=np.array([1.0, -np.inf]), ubg=np.array([1.0, 1.2]),
        loss_fn=ca.Function("loss", [x, p], [f]), n_x=3, n_p=1,
    )
    ns.bounds = lambda p: (ns.lbg, ns.ubg)  # the per-call bounds every engine reads
    return ns


@pytest.mark.parametrize("name", ["ipopt", "ipopt-lbfgs"])
def test_ipopt_solves_the_tiny_nlp_to_its_closed_form(name):
    backend = NlpsolBackend(tiny_problem(), name)
    rep = backend.solve(np.zeros(3), np.array([3.0]))
    assert rep.solved and rep.iterations > 0
    np.testing.assert_allclose(rep.x, X_STAR, atol=1e-7)
    assert rep.loss_history == ()  # no history asked for
    assert backend.build_time >= 0.0


def test_history_records_loss_objective_and_violation_per_iteration():
    rep = NlpsolBackend(tiny_problem(), "ipopt", history=True).solve(np.zeros(3), np.array([3.0]))
    n = len(rep.loss_history)
    assert n >= rep.iterations and n == len(rep.objective_history) == len(rep.violation_history)
    assert rep.loss_history[0] == pytest.approx(9.0 + 1.0, rel=1e-6)  # f at the start x = 0
    assert rep.loss_history[-1] == pytest.approx(1.8**2 + 0.6**2 + 0.36, abs=1e-6)
    assert rep.violation_history[0] == pytest.approx(1.0) and rep.violation_history[-1] < 1e-8


def test_sqpmethod_stops_at_its_cpu_budget_and_says_so(irb120):
    """sqp-gn has no CPU cap of its own: the iteration callback stops it once the solve's
    thread CPU time passes ``max_cpu_time`` (here at once), with Ipopt's status for it."""
    pr = Problem(irb120, ProblemSpec())
    p = pr.parameters(np.zeros((4, 6)), ci.paper_target(), 2.0)
    rep = NlpsolBackend(pr, "sqp-gn", max_cpu_time=0.0).solve(np.full(pr.n_x, 0.1), p)
    assert rep.status == CPU_BUDGET_STATUS and not rep.solved
    assert rep.extras["cpu_budget"] == 0.0 and "CPU budget of 0 s" in rep.message
    ok = NlpsolBackend(pr, "sqp-gn").solve(np.full(pr.n_x, 0.1), p)  # the default: 20 s
    assert ok.status != CPU_BUDGET_STATUS and ok.extras == {}

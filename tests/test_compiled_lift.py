"""compiled.lift: the lifted NLP functions against CasADi's own derivatives (no compiler)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.compiled.lift import nlp_functions
from casadi_interp.nlp.hessian import gn_hessian
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec


@pytest.mark.parametrize("spec", [ProblemSpec(4, 6, "reach", 3, margin=0.02),
                                  ProblemSpec(4, 6, "paper", 0),
                                  ProblemSpec(3, 4, "reach", 1, "torque")],
                         ids=["reach", "paper", "torque"])  # fmt: skip
def test_lifted_derivatives_equal_casadis_own(irb120, spec):
    """nlp_functions' f, g, ∇f, ∂g/∂x, ∇²L and ∇_p L equal CasADi's SX derivatives (1e-12)."""
    problem = Problem(irb120, spec)
    mine = nlp_functions(problem, "ipopt")
    ref = ca.nlpsol("ref", "ipopt", problem.nlp, {"expand": True})
    rng = np.random.default_rng(4)
    for _ in range(3):
        X0 = rng.normal(size=(spec.order, irb120.dof)) * 0.1
        x = rng.normal(size=problem.n_x)
        p = problem.parameters(X0, ci.paper_target(), rng.uniform(1, 3))
        args = {"nlp_f": (x, p), "nlp_g": (x, p), "nlp_grad_f": (x, p), "nlp_jac_g": (x, p),
                "nlp_hess_l": (x, p, rng.normal(), rng.normal(size=problem.lbg.size))}  # fmt: skip
        args["nlp_grad"] = args["nlp_hess_l"]
        for name, a in args.items():
            got, want = mine[name].call(list(a)), ref.get_function(name).call(list(a))
            for g, w in zip(got, want):
                g, w = np.asarray(ca.densify(g)), np.asarray(ca.densify(w))
                np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-12 * max(1, abs(w).max()),
                                           err_msg=name)  # fmt: skip


def test_sqp_functions_equal_the_ipopt_ones_and_gn_hessian(irb120):
    """For "sqp-gn": nlp_jac_fg is (f, ∇f, g, ∂g/∂x) and ci_gn_hess is nlp.hessian.gn_hessian."""
    problem = Problem(irb120, ProblemSpec(4, 6, "paper", 0))
    sqp, ipo = nlp_functions(problem, "sqp-gn"), nlp_functions(problem, "ipopt")
    rng = np.random.default_rng(6)
    x, p = rng.normal(size=problem.n_x), problem.parameters(np.zeros((4, 6)), ci.paper_target(), 2)
    lam = [rng.normal(), rng.normal(size=problem.lbg.size)]
    want = [*ipo["nlp_grad_f"](x, p), *ipo["nlp_jac_g"](x, p)]
    for g, w in zip(sqp["nlp_jac_fg"](x, p), want):
        np.testing.assert_array_equal(np.asarray(ca.densify(g)), np.asarray(ca.densify(w)))
    np.testing.assert_allclose(np.asarray(sqp["ci_gn_hess"](x, p, *lam)),
                               np.asarray(gn_hessian(problem)(x, p, *lam)), rtol=1e-14)  # fmt: skip

"""nlp.hessian: the Gauss–Newton Hessian against 2 JᵣᵀJᵣ by finite differences."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci
from casadi_interp.nlp.hessian import gn_hessian
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec


def test_paper_gn_hessian_is_twice_jr_transpose_jr(irb120):
    """For the paper's loss (eq. 12): H = λ_f (2 JᵣᵀJᵣ + 1e-8 I), Jᵣ by central differences
    of the residual; the constraints' multipliers do not enter."""
    pr = Problem(irb120, ProblemSpec(4, 6, "paper", 0))
    rng = np.random.default_rng(4)
    x = rng.normal(size=pr.n_x) * 0.3
    p = pr.parameters(np.zeros((4, 6)), ci.paper_target(), 2.0)
    h = 1e-6
    res = lambda z: np.asarray(pr.residual_fn(z, p)).ravel()  # noqa: E731
    J = np.column_stack([(res(x + h * e) - res(x - h * e)) / (2 * h) for e in np.eye(pr.n_x)])
    want = 2 * J.T @ J + 1e-8 * np.eye(pr.n_x)
    lam_g = rng.normal(size=pr.lbg.size)
    H = np.asarray(gn_hessian(pr)(x, p, 0.5, lam_g))
    np.testing.assert_allclose(H, 0.5 * want, rtol=1e-5, atol=1e-6 * np.abs(want).max())

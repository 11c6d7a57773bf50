"""The Gauss–Newton Hessian of the NLP's Lagrangian (``hess_lag`` of the "sqp-gn" engine)."""

from __future__ import annotations

import casadi as ca

from .problem import Problem


def gn_hessian(problem: Problem) -> ca.Function:
    """Gauss–Newton Hessian of the Lagrangian: constraint curvature dropped; for the paper's
    least-squares loss (eq. 12) 2 JᵣᵀJᵣ (+1e-8 I, as JᵣᵀJᵣ has rank 12 of k·m), for the
    smoothness objectives their Hessian. With path constraints their rows' curvature
    λᵀ∇²g is kept (the engine convexifies it): a tube is curved in joint space, and without
    it sqpmethod crawls (200 iterations without converging on a 2 mm line)."""
    x, p, f = problem.nlp["x"], problem.nlp["p"], problem.nlp["f"]
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", problem.lbg.size)
    if problem.spec.formulation == "paper":
        Jr = ca.jacobian(problem.residual, x)
        H = 2 * ca.mtimes(Jr.T, Jr) + 1e-8 * ca.DM.eye(problem.n_x)
    else:
        H = ca.hessian(f, x)[0]
    if problem.paths is not None:
        i0, n = problem.path_row_span
        g = problem.nlp["g"][i0: i0 + n]
        H = lam_f * H + ca.hessian(ca.dot(lam_g[i0: i0 + n], g), x)[0]
        return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # fmt: skip
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [lam_f * H],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # fmt: skip

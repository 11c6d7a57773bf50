"""solvers.sqp_core: the numpy SQP core on small problems with known answers."""

from __future__ import annotations

import numpy as np

from casadi_interp.solvers import sqp_core


def test_elastic_mode_on_an_infeasible_linearisation_does_not_crash():
    """x ≥ 2 and x ≤ 1: no step satisfies the linearisation; the elastic QP takes over."""

    def evaluate(x, jac=True):
        g = np.array([x[0], x[0] ** 2])
        J = np.array([[1.0], [2 * x[0]]])
        return float(x @ x), 2 * x, 2 * np.eye(1), g, J, float(x @ x)

    res = sqp_core.solve(evaluate, np.array([1.5]), np.array([2.0, -np.inf]),
                         np.array([np.inf, 1.0]), sqp_core.Options(max_iter=20))  # fmt: skip
    assert not res.solved
    assert res.elastic_steps >= 1
    assert "elastic" in res.message and "infeasible" in res.message
    assert np.all(np.isfinite(res.x))
    # max_elastic: a check that only asks whether a plan exists gives up at its first elastic
    # step beyond the limit, before solving the elastic QP
    quick = sqp_core.solve(evaluate, np.array([1.5]), np.array([2.0, -np.inf]),
                           np.array([np.inf, 1.0]), sqp_core.Options(max_iter=20, max_elastic=0))
    assert quick.status == res.status  # 0: never gives up
    quick = sqp_core.solve(evaluate, np.array([1.5]), np.array([2.0, -np.inf]),
                           np.array([np.inf, 1.0]), sqp_core.Options(max_iter=20, max_elastic=1))
    assert quick.status == "line_search_failed"  # one elastic step allowed: as before
    never = sqp_core.Options(max_iter=20, max_elastic=1)
    never.max_elastic = -1  # any elastic step is one too many
    quick = sqp_core.solve(evaluate, np.array([1.5]), np.array([2.0, -np.inf]),
                           np.array([np.inf, 1.0]), never)
    assert quick.status == "elastic_limit" and not quick.solved and "given up" in quick.message


def test_equality_constrained_convex_qp_is_solved_to_its_closed_form():
    """min ½xᵀHx + cᵀx s.t. A x = b: the KKT system gives x*; one SQP step is exact."""
    rng = np.random.default_rng(0)
    n, m = 4, 2
    L = rng.normal(size=(n, n))
    H = L @ L.T + n * np.eye(n)
    c, A, b = rng.normal(size=n), rng.normal(size=(m, n)), rng.normal(size=m)
    kkt = np.block([[H, A.T], [A, np.zeros((m, m))]])
    x_star = np.linalg.solve(kkt, np.r_[-c, b])[:n]

    def evaluate(x, jac=True, **_):
        f = 0.5 * x @ H @ x + c @ x
        return float(f), H @ x + c, H, A @ x, A, float(f)

    res = sqp_core.solve(evaluate, np.zeros(n), b, b, sqp_core.Options(max_iter=20))
    assert res.solved, res.message
    np.testing.assert_allclose(res.x, x_star, atol=1e-8)
    assert res.iterations <= 3


def test_violation_is_the_distance_outside_the_bounds():
    g = np.array([-1.0, 0.5, 3.0])
    np.testing.assert_array_equal(sqp_core.violation(g, np.zeros(3), np.ones(3)), [1.0, 0.0, 2.0])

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
    # max_elastic: a check that only asks whether a plan exists gives up at the first elastic
    # step beyond the limit; from x = 3 the elastic steps go on to max_iter otherwise
    lo, hi = np.array([2.0, -np.inf]), np.array([np.inf, 1.0])
    long = sqp_core.solve(evaluate, np.array([3.0]), lo, hi, sqp_core.Options(max_iter=20))
    assert long.status == "elastic_max_iter" and long.elastic_steps > 10
    quick = sqp_core.solve(evaluate, np.array([3.0]), lo, hi,
                           sqp_core.Options(max_iter=20, max_elastic=1))
    assert quick.status == "elastic_limit" and not quick.solved and "given up" in quick.message
    assert quick.elastic_steps == 2 and quick.iterations <= 3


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


def test_a_stop_found_with_the_projected_curvature_is_confirmed_by_a_newton_step():
    """With ``curvature`` and ``newton_feas``, a converged stop reached before any Newton step
    asks evaluate(exact=True) once at that point and stops only when Newton's step is small
    too; without curvature no exact evaluation is asked for."""
    asked = []

    def evaluate(x, jac=True, lam=None, exact=False):
        if jac:
            asked.append(exact)
        f = float((x[0] - 1.0) ** 2 + x[1] ** 2) + 1.0  # > tol_f: not a zero-residual stop
        g = np.array([x[0] + x[1]])
        return f, np.array([2 * (x[0] - 1.0), 2 * x[1]]), 2 * np.eye(2), g, np.ones((1, 2)), f

    lo = hi = np.array([1.0])
    x_star = np.array([1.0, 0.0])  # the solution: a first QP step of zero
    opts = sqp_core.Options(curvature=True, newton_feas=1e-4)
    res = sqp_core.solve(evaluate, x_star, lo, hi, opts)
    assert res.solved and np.allclose(res.x, x_star, atol=1e-12)
    assert asked == [False, True]  # the stop was confirmed with the exact curvature
    asked.clear()
    res = sqp_core.solve(evaluate, x_star, lo, hi, sqp_core.Options(curvature=True))
    assert res.solved and asked == [False]  # newton_feas = 0: no Newton confirmation


def test_a_crawl_near_enough_stops_at_f_stall_near_and_only_there():
    """f = x⁴ with a Hessian 10× its own: each step takes x by (1 − 1/30), so f falls ~35 %
    over 3 steps — past f_stall (1 %), within f_stall_near (100 %). Once f <= near_f the crawl
    stops (converged, "stalled"), at the first iterate there that has 3 before it; above near_f,
    or with f_stall_near off, it runs to max_iter."""

    def evaluate(x, jac=True, lam=None, exact=False):
        f = float(x[0] ** 4)
        H = np.array([[120.0 * x[0] ** 2 + 1e-300]])
        return f, np.array([4.0 * x[0] ** 3]), H, np.zeros(0), np.zeros((0, 1)), f

    lo = hi = np.zeros(0)
    o = dict(max_iter=200, f_stall=0.01, tol_step=0.0)
    off = sqp_core.solve(evaluate, np.array([1.0]), lo, hi, sqp_core.Options(**o))
    assert off.status == "max_iter"
    near = sqp_core.solve(evaluate, np.array([1.0]), lo, hi,
                          sqp_core.Options(**o, f_stall_near=1.0, near_f=1e-2))  # fmt: skip
    assert near.solved and "stalled" in near.message
    f = np.array(near.objective_history)
    assert f[-1] <= 1e-2 < f[-5]  # stopped within 3 steps of crossing near_f
    assert f[-4] - f[-1] <= 1.0 * f[-1] and all(f[i - 3] - f[i] > 0.01 * f[i]
                                                 for i in range(3, len(f)))  # fmt: skip
    high = sqp_core.solve(evaluate, np.array([1.0]), lo, hi,
                          sqp_core.Options(**o, f_stall_near=1.0, near_f=1e-30))  # fmt: skip
    assert high.status == "max_iter"

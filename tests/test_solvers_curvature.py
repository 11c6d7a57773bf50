"""The reach SQP's curvature helpers: the PSD projection is the nearest PSD matrix, and the
convexified exact Hessian H + ρ JᵀJ is positive definite and gives the same equality-QP step
as the indefinite H (solved by its KKT system), or None where no ρ can (indefinite on J's
null space); the path rows' curvature is their second derivative in U."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import casadi_interp as ci
from casadi_interp.codegen.cplan import task_case
from casadi_interp.solvers import curvature

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from random_tasks import combined  # noqa: E402


def _kkt_step(H, g, J, b):
    """min ½dᵀHd + gᵀd s.t. J d = b by the KKT system (H need only be PD on null(J))."""
    n, m = H.shape[0], J.shape[0]
    K = np.block([[H, J.T], [J, np.zeros((m, m))]])
    return np.linalg.solve(K, np.r_[-g, b])[:n]


def test_psd_part_clips_the_eigenvalues():
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.standard_normal((5, 5)))
    w = np.array([-3.0, -0.5, 0.0, 1.0, 4.0])
    P = curvature.psd_part(Q @ np.diag(w) @ Q.T)
    np.testing.assert_allclose(P, Q @ np.diag(np.maximum(w, 0)) @ Q.T, atol=1e-12)
    assert np.linalg.eigvalsh(P).min() >= -1e-12


def test_convexified_keeps_the_equality_step():
    rng = np.random.default_rng(1)
    n, m = 8, 3
    J = rng.standard_normal((m, n))
    N = np.linalg.svd(J)[2][m:].T  # null space of J
    Y = np.linalg.svd(J)[2][:m].T
    # PD on null(J), strongly indefinite on its complement
    H = N @ np.diag(rng.uniform(0.5, 2.0, n - m)) @ N.T - 5.0 * Y @ Y.T
    assert np.linalg.eigvalsh(H).min() < 0
    g, b = rng.standard_normal(n), rng.standard_normal(m)
    Hc = curvature.convexified(H, J)
    assert Hc is not None and curvature.positive_definite(Hc)
    d = np.linalg.solve(np.block([[Hc, J.T], [J, np.zeros((m, m))]]), np.r_[-g, b])[:n]
    np.testing.assert_allclose(d, _kkt_step(H, g, J, b), rtol=1e-9, atol=1e-9)


def test_convexified_is_h_itself_when_positive_definite():
    H = np.diag([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(curvature.convexified(H, np.ones((1, 3))), H)


def test_convexified_refuses_negative_curvature_on_the_null_space():
    H = np.diag([1.0, -1.0, 2.0])
    J = np.array([[1.0, 0.0, 0.0]])  # null space: e2, e3, with curvature -1 on e2
    assert curvature.convexified(H, J) is None
    assert not curvature.positive_definite(H)


def test_convexified_over_the_active_rows_too():
    """Negative curvature on the equality rows' null space that an active inequality row
    removes: with that row in J (as the SQP passes the rows active in the last QP) ρ exists."""
    H = np.diag([1.0, -1.0, 2.0])
    eq = np.array([[1.0, 0.0, 0.0]])
    active = np.array([[0.0, 1.0, 0.0]])
    assert curvature.convexified(H, eq) is None
    Hc = curvature.convexified(H, np.vstack([eq, active]))
    assert Hc is not None and curvature.positive_definite(Hc)


def test_path_curvature_is_the_second_derivative_of_the_path_rows_in_u():
    """curvature.path (the path rows' λᵀ∇²c per point, chained by the point maps) equals
    central differences of λᵀ J_path(U) — the back-end's own path-row Jacobian — on a line
    path and a TCP-speed limit, at a random U with random multipliers."""
    robot = ci.load_robot("irb120")
    py = ci.Planner(robot, solver="sqp")
    rng = np.random.default_rng(3)
    for fam, seed in (("line path", 1), ("tcp speed", 2)):
        goal, kw = combined(robot, fam, seed)
        case = task_case(py, goal, 2.0, np.zeros((4, 6)), **kw)
        be = py._build(case.spec, "sqp").backend
        fn, p = be.function, case.params(py._build(case.spec, "sqp"))
        ctx = be._ctx(p)
        x = 0.3 * rng.standard_normal(be.k * be.m)
        lam = rng.uniform(0.1, 1.0, fn.P * fn.n_path)

        def grad(xx, be=be, ctx=ctx, lam=lam):
            path = [b for b in be.blocks(xx, ctx)[0] if b.name == "path"][0]
            return path.jac.T @ lam

        H = curvature.path(fn, x, ctx, lam)
        h = 1e-5
        ref = np.array([(grad(x + h * e) - grad(x - h * e)) / (2 * h)
                        for e in np.eye(x.size)])  # fmt: skip
        scale = np.abs(ref).max()
        assert scale > 1e-3, fam  # the rows bend: the check is not of zeros
        np.testing.assert_allclose(H, 0.5 * (ref + ref.T), atol=1e-6 * scale, err_msg=fam)
        assert curvature.path(fn, x, ctx, 0 * lam) == 0.0


def test_convexified_weighs_rows_by_direction_not_scale():
    """Two rows 1e8 apart in scale (as a goal's position and tolerance rows can be): with JᵀJ
    itself no ρ of RHO_STEPS reaches the weak row's direction; with unit rows ρ = 1 does, and
    the equality step is still the KKT system's."""
    H = np.diag([1.0, -1.0, 2.0])
    J = np.array([[1e5, 0.0, 0.0], [0.0, 1e-3, 0.0]])
    Hc = curvature.convexified(H, J)
    assert Hc is not None and curvature.positive_definite(Hc)
    assert Hc[1, 1] > 0 and Hc[1, 1] < 10  # ρ·scale of the unit row's order, not 1e15
    g, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, -0.1])
    d = np.linalg.solve(np.block([[Hc, J.T], [J, np.zeros((2, 2))]]), np.r_[-g, b])[:3]
    np.testing.assert_allclose(d, _kkt_step(H, g, J, b), rtol=1e-9, atol=1e-12)

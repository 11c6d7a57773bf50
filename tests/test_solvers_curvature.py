"""The reach SQP's curvature helpers: the PSD projection is the nearest PSD matrix, and the
convexified exact Hessian H + ρ JᵀJ is positive definite and gives the same equality-QP step
as the indefinite H (solved by its KKT system), or None where no ρ can (indefinite on J's
null space)."""

from __future__ import annotations

import numpy as np

from casadi_interp.solvers import curvature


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

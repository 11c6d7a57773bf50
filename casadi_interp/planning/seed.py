"""Initial guesses: a numerical IK of the target pose (:mod:`casadi_interp.robot.ik`) and the
minimum-smoothness controls that drive the integrator chain exactly to (q*, q̇*) at T — used to
seed (never replace) the NLP."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..motion.integrator import taylor_matrices
from ..nlp.rules import STEER_REG
from ..robot.ik import ik_solutions

__all__ = ["end_velocity", "goal_velocity", "ik", "steer_controls"]


def ik(robot, target, rng=None, restarts: int = 64, iters: int = 150, q_ref=None):
    """The IK solution closest to ``q_ref`` (see :func:`ik_solutions`), or None."""
    sols = ik_solutions(robot, target, rng, restarts, iters, q_ref)
    return sols[0] if sols else None


def goal_velocity(robot, q, target) -> np.ndarray:
    """q̇ meeting the goal's constrained twist components (least squares; free parts 0)."""
    if getattr(target, "kind", "") == "joint":
        return np.zeros(robot.dof) if target.qd is None else np.asarray(target.qd, float)
    return end_velocity(robot, q, target.twist)


def end_velocity(robot, q, twist):
    """q̇ with J(q) q̇ = twist (least squares)."""
    J = np.asarray(robot.symbolic["jacobian"](q))
    return np.linalg.lstsq(J, twist, rcond=None)[0]


def steer_controls(
    order: int,
    intervals: int,
    start: np.ndarray,
    end: np.ndarray,
    duration: float,
    r: int | None = None,
) -> np.ndarray:
    """Controls (k, m) that take every joint from ``start`` (n, m) exactly to ``end`` (n, m) at
    T while minimising Σ ∫ |q^(r)|² (r = jerk by default), from the KKT system of that QP."""
    n, k = order, intervals
    r = min(3, n) if r is None else r
    Gx, Cx, K = _steer_system(n, k, r, duration / k)
    # every joint at once, the KKT system's right-hand sides as columns: by LU with partial
    # pivoting as the C planner's steer (the pseudo-inverse instead moved 3 of 3,178 seeds of
    # benchmarks/bench_cplan.py --families beyond 1e-8 of the C's controls), least squares
    # where K is singular (fewer intervals than the order)
    rhs = np.vstack([-(Gx @ start), end - Cx @ start])
    if k < n:
        return np.linalg.lstsq(K, rhs, rcond=None)[0][:k]
    return np.linalg.solve(K, rhs)[:k]


@lru_cache(maxsize=64)
def _steer_system(n: int, k: int, r: int, dt: float) -> tuple[np.ndarray, ...]:
    """The minimum-∫|q^(r)|² steering's structure for one (order, intervals, r, dt), read-only:
    the r-th derivative at the Gauss–Legendre nodes of every interval as G u + Hx x0 with the
    weights W, the end state's map Cx of x0, and the KKT matrix K (the end state's map of u
    below the weighted quadratic); returned: (Gᵀ W Hx, Cx, K)."""
    A, B = taylor_matrices(n, dt)
    A, B = A[:n], B[:n]
    # state at knot i: Sx[i] @ x0 + Su[i] @ u  (per joint, u = (k,))
    Sx, Su = [np.eye(n)], [np.zeros((n, k))]
    for i in range(k):
        Sx.append(A @ Sx[i])
        su = A @ Su[i]
        su[:, i] += B
        Su.append(su)
    nodes, weights = np.polynomial.legendre.leggauss(n + 1)
    rows_g: list[np.ndarray] = []
    rows_h: list[np.ndarray] = []
    rows_w: list[float] = []
    for i in range(k):
        for s, wq in zip(0.5 * (nodes + 1) * dt, 0.5 * weights * dt):
            E, F = taylor_matrices(n, s)
            row_u = E[r] @ Su[i]
            row_u = row_u.copy()
            row_u[i] += F[r]
            rows_g.append(row_u)
            rows_h.append(E[r] @ Sx[i])
            rows_w.append(wq)
    G, Hx, W = np.array(rows_g), np.array(rows_h), np.array(rows_w)
    H = G.T @ (W[:, None] * G) + STEER_REG * np.eye(k)
    C, Cx = Su[k], Sx[k]
    K = np.block([[H, C.T], [C, np.zeros((n, n))]])
    out = (G.T @ (W[:, None] * Hx), Cx, K)
    for a in out:
        a.setflags(write=False)
    return out

"""The reach SQP's Lagrangian curvature in the QP: the PSD projection of the goal rows'
λᵀ∇²c (globally), or near a solution the exact Hessian made convex by a multiple of the
equality rows' JᵀJ (which leaves the QP's step unchanged: on J d = b the term is constant)."""

from __future__ import annotations

import numpy as np

#: the multiples of scale = max diag(H) / max diag(JᵀJ) tried for ρ in H + ρ JᵀJ, in order
#: (the C planner reads them too)
RHO_STEPS = (0.0, 1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3)


def psd_part(A: np.ndarray) -> np.ndarray:
    """The projection of the symmetric part of A onto the PSD cone."""
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    return (V * np.maximum(w, 0.0)) @ V.T


def positive_definite(A: np.ndarray) -> bool:
    """Whether A has a Cholesky factor (the QP solvers need a strictly convex QP)."""
    try:
        np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return False
    return True


def convexified(H: np.ndarray, Jeq: np.ndarray) -> np.ndarray | None:
    """H + ρ JeqᵀJeq with the first ρ of :data:`RHO_STEPS` (times the scale) that makes it
    positive definite, None if none does (the caller falls back to the projection)."""
    JtJ = Jeq.T @ Jeq
    djj = float(np.max(np.diag(JtJ), initial=0.0))
    scale = float(np.max(np.diag(H))) / djj if djj > 0 else 0.0
    for r in RHO_STEPS:
        if r and not scale:
            break
        Hr = H + (r * scale) * JtJ if r else H
        if positive_definite(Hr):
            return Hr
    return None

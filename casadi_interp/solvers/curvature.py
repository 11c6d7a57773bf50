"""The reach SQP's Lagrangian curvature in the QP: the PSD projection of the goal rows'
λᵀ∇²c (globally), or near a solution the exact Hessian — the goal rows' and the path rows'
λᵀ∇²c — made convex by a multiple of JᵀJ over the equality rows and the rows active in the
last QP (which leaves the QP's step unchanged while they stay active: on J d = b the term is
constant)."""

from __future__ import annotations

import numpy as np

#: the multiples of scale = max diag(H) / max diag(JᵀJ) tried for ρ in H + ρ JᵀJ, in order
#: (the C planner reads them too). Up to 1e6: on a line path the reduced Hessian's smallest
#: eigenvalue was ~6e-3 against a full one of -14, and no ρ <= 1e3 convexified it (every
#: Newton step fell back to the projection, which crawls at a linear rate: 80 iterations
#: where Newton takes 12); 1e7-1e9 convexified few more (Panda: 40 -> 31 of 371 fall backs)
RHO_STEPS = (0.0, 1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6)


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
    """H + ρ JnᵀJn with the first ρ of :data:`RHO_STEPS` (times the scale) that makes it
    positive definite, None if none does (the caller falls back to the projection); Jn: the
    rows of Jeq scaled to unit length (a goal's rows differ in scale by ~1e5: with JᵀJ itself
    the weakest row needed ρ ~1e8·scale, and every Newton step of such a plan fell back)."""
    norms = np.linalg.norm(Jeq, axis=1)
    Jn = Jeq[norms > 0] / norms[norms > 0, None]  # unit rows: ρ weighs their directions alike
    JtJ = Jn.T @ Jn
    djj = float(np.max(np.diag(JtJ), initial=0.0))
    scale = float(np.max(np.diag(H))) / djj if djj > 0 else 0.0
    for r in RHO_STEPS:
        if r and not scale:
            break
        Hr = H + (r * scale) * JtJ if r else H
        if positive_definite(Hr):
            return Hr
    return None


def goal(fn, x, ctx, lam_goal, project: bool = True):
    """Zᵀ P(λᵀ∇²c) Z in U: the goal rows' Lagrangian curvature over the goal states (``fn``: the
    back-end's :class:`~.sqp_function.SqpFunction`), mapped by their affine maps Z and
    projected onto the PSD cone (DAQP needs a convex QP); ``project=False``: Zᵀ (λᵀ∇²c) Z,
    symmetrised only; 0.0 without multipliers."""
    if not np.any(lam_goal):
        return 0.0
    gCu = ctx["gCu"][:2]
    G, k = gCu.shape[1], gCu.shape[2]
    U = x.reshape(k, -1)
    m = U.shape[1]
    DG = ctx["goff"][:2] + np.einsum("rgi,ij->rgj", gCu, U)
    Hz = fn.goal_curvature(DG, ctx["gp"], lam_goal)
    Hz = psd_part(Hz) if project else 0.5 * (Hz + Hz.T)
    Z = ctx.get("Z")
    if Z is None:  # the goal states' map, row (r, g, j), column (i, j): gCu[r, g, i]
        Z = ctx["Z"] = np.zeros((2 * m * G, k * m))
        Z5 = Z.reshape(2, G, m, k, m)
        for j in range(m):
            Z5[:, :, j, :, j] = gCu
    return Z.T @ Hz @ Z


def path(fn, x, ctx, lam_path):
    """Σ_p Cu_pᵀ (λ_pᵀ∇²c_p) Cu_p in U: the path rows' Lagrangian curvature at each constraint
    point over its (q, q̇, q̈), chained by the point maps Cu (exact, symmetrised; the caller
    convexifies); 0.0 without path rows or multipliers. ``lam_path``: (P · n_path,), point
    by point, as the rows."""
    if not fn.n_path or not np.any(lam_path):
        return 0.0
    Cu = ctx["Cu"][:3]
    k, P = Cu.shape[2], fn.P
    D = ctx["off"][:3] + np.einsum("rpi,ij->rpj", Cu, x.reshape(k, -1))
    m = D.shape[2]
    Hz = fn.path_curvature(D, ctx["gp"], lam_path.reshape(P, fn.n_path))
    H = np.einsum("rpi,prjsl,spk->ijkl", Cu, Hz.reshape(P, 3, m, 3, m), Cu)
    H = H.reshape(k * m, k * m)
    return 0.5 * (H + H.T)

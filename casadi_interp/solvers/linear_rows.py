"""The dense SQP's parts that are linear in the controls U: joint position, velocity,
acceleration and jerk limits at the constraint points (eq. 13, with the margin), the smooth
end, the smoothness objective's residuals (an exact quadratic in U); and the generic row block
every family of rows is returned as."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..integrator import point_maps
from ..problem import _gauss_legendre


@dataclass
class Block:
    """Rows lo <= value <= hi with their Jacobian in U (k·m columns) and one label per row."""

    name: str
    value: np.ndarray
    jac: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list


def linear_rows(limits, spec, times, end: str, X0, Cx, Cu, CxT, CuT, labels: bool = True):
    """Limit rows that are linear in U: (G, c, lo, hi, labels) with value G·vec(U) + c, from
    the point maps (Cx, Cu) (eq. 9) at the constraint points' ``times`` (fractions of T), the
    limits tightened by ``spec.margin`` (on the first interval never past the start state X0's
    own value); with end "smooth" also q^(r)(T) = 0 for r = 2 … n−1 from the maps at T (CxT,
    CuT). Row (p, j) of a family is point p, joint j; ``labels=False``: an empty label list."""
    lim, mg, n, P = limits, spec.margin, spec.order, len(times)
    m, k = lim.q_max.size, Cu.shape[-1]
    half = 0.5 * (lim.q_max - lim.q_min)
    shrink = np.where(np.isfinite(half), mg * 0.1 * half, 0.0)
    one = np.ones(m) * (1 - mg)
    specs = [(0, 1.0, lim.q_min + shrink, lim.q_max - shrink, "position"),
             (1, lim.v_max, -one, one, "velocity")]  # fmt: skip
    if np.any(np.isfinite(lim.a_max)) and n >= 2:
        specs.append((2, lim.a_max, -one, one, "acceleration"))
    if np.any(np.isfinite(lim.j_max)) and n >= 3:
        specs.append((3, lim.j_max, -one, one, "jerk"))
    first = first_interval(times, spec.intervals)
    G, c, lo, hi, labs = [], [], [], [], []
    for r, scale, lo_r, hi_r, name in specs:
        s = np.broadcast_to(np.asarray(scale, float), (m,))
        J = np.flatnonzero(np.isfinite(s) & (np.isfinite(lo_r) | np.isfinite(hi_r)))
        G4 = np.zeros((P, J.size, k, m))
        G4[:, np.arange(J.size), :, J] = Cu[r][None] / s[J][:, None, None]
        off = (Cx[r] @ X0)[:, J] / s[J]
        lo_p, hi_p = np.tile(lo_r[J], (P, 1)), np.tile(hi_r[J], (P, 1))
        if r < n:  # a start at (or within the margin of) a limit stays plannable: on the
            # first interval its own value is allowed (within the limit: checked at the boundary)
            x0 = X0[r, J] / s[J]
            lo_p[first] = np.minimum(lo_p[first], x0)
            hi_p[first] = np.maximum(hi_p[first], x0)
        G.append(G4.reshape(P * J.size, k * m))
        c.append(off.ravel())
        lo.append(lo_p.ravel())
        hi.append(hi_p.ravel())
        if labels:
            labs += [(name, int(j), t) for t in times for j in J]
    if end == "smooth" and spec.formulation != "paper":
        for r in range(2, n):
            G.append(np.kron(CuT[r], np.eye(m)))
            c.append((CxT[r] @ X0).ravel())
            lo.append(np.zeros(m))
            hi.append(np.zeros(m))
            if labels:
                labs += [(f"end derivative {r}", j, 1.0) for j in range(m)]
    return np.vstack(G), np.concatenate(c), np.concatenate(lo), np.concatenate(hi), labs


def first_interval(times, intervals: int) -> np.ndarray:
    """Which constraint points (times as fractions of T) lie on the first interval."""
    return np.asarray(times, float) <= 1.0 / intervals + 1e-12


def quadratic_objective(spec, X0, dt: float):
    """S(U) = Σ W (Gx X0 + Gq U)² over Gauss–Legendre nodes (exact: the integrand is a
    polynomial of degree 2(n − r) per interval): (Gx X0, Gq, W)."""
    n, k = spec.order, spec.intervals
    r = {"jerk": min(3, n), "jounce": n, "acceleration": min(2, n)}[spec.smoothness]
    nodes, weights = _gauss_legendre(n + 1)
    Cx, Cu = point_maps(n, k, dt, nodes)
    return Cx[r] @ X0, Cu[r], np.tile(weights * dt, k)

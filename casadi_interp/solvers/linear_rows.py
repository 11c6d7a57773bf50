"""The dense SQP's rows that are linear in the controls U: joint position, velocity,
acceleration and jerk limits at the constraint points (eq. 13, with the margin) and the
smooth end; and the generic row block every family of rows is returned as."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Block:
    """Rows lo <= value <= hi with their Jacobian in U (k·m columns) and one label per row."""

    name: str
    value: np.ndarray
    jac: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list


def linear_rows(limits, spec, times, end: str, X0, Cx, Cu, CxT, CuT):
    """Limit rows that are linear in U: (G, c, lo, hi, labels) with value G·vec(U) + c, from
    the point maps (Cx, Cu) (eq. 9) at the constraint points' ``times`` (fractions of T), the
    limits tightened by ``spec.margin`` (on the first interval never past the start state X0's
    own value); with end
    "smooth" also q^(r)(T) = 0 for r = 2 … n−1 from the maps at T (CxT, CuT)."""
    lim, mg, n, P = limits, spec.margin, spec.order, len(times)
    m = lim.q_max.size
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
    G, c, lo, hi, labels = [], [], [], [], []
    for r, scale, lo_r, hi_r, name in specs:
        s = np.broadcast_to(np.asarray(scale, float), (m,))
        joints = [j for j in range(m) if np.isfinite(s[j]) and
                  (np.isfinite(lo_r[j]) or np.isfinite(hi_r[j]))]  # fmt: skip
        full = np.kron(Cu[r], np.eye(m)) / np.tile(s, P)[:, None]  # rows p·m + j
        off = ((Cx[r] @ X0) / s).ravel()
        rows = np.array([p * m + j for p in range(P) for j in joints], dtype=int)
        lo_p, hi_p = np.tile(lo_r[joints], (P, 1)), np.tile(hi_r[joints], (P, 1))
        if r < n:  # a start at (or within the margin of) a limit stays plannable: on the
            # first interval its own value is allowed (within the limit: checked at the boundary)
            with np.errstate(invalid="ignore"):
                x0 = np.where(np.isfinite(s), X0[r] / s, 0.0)[joints]
            lo_p[first] = np.minimum(lo_p[first], x0)
            hi_p[first] = np.maximum(hi_p[first], x0)
        G.append(full[rows])
        c.append(off[rows])
        lo.append(lo_p.ravel())
        hi.append(hi_p.ravel())
        labels += [(name, j, t) for t in times for j in joints]
    if end == "smooth" and spec.formulation != "paper":
        for r in range(2, n):
            G.append(np.kron(CuT[r], np.eye(m)))
            c.append((CxT[r] @ X0).ravel())
            lo.append(np.zeros(m))
            hi.append(np.zeros(m))
            labels += [(f"end derivative {r}", j, 1.0) for j in range(m)]
    return np.vstack(G), np.concatenate(c), np.concatenate(lo), np.concatenate(hi), labels


def first_interval(times, intervals: int) -> np.ndarray:
    """Which constraint points (times as fractions of T) lie on the first interval."""
    return np.asarray(times, float) <= 1.0 / intervals + 1e-12

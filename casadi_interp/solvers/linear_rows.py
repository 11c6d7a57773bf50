"""The dense SQP's parts that are linear in the controls U: joint position, velocity,
acceleration and jerk limits at the constraint points (eq. 13, with the margin), the smooth
end, the smoothness objective's residuals (an exact quadratic in U); and the generic row block
every family of rows is returned as."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..motion.integrator import point_maps
from ..nlp import rules


@dataclass
class Block:
    """Rows lo <= value <= hi with their Jacobian in U (k·m columns) and one label per row."""

    name: str
    value: np.ndarray
    jac: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list


class LinearRows:
    """:func:`linear_rows` of one structure (``limits``, ``spec``, the points' ``times``,
    ``end``): the families, their tiled bounds, the Jacobian's sparsity and the labels are
    computed once; a call fills in what depends on (X0, T)."""

    def __init__(self, limits, spec, times, end: str):
        self.spec, self.times, self.n, self.P = spec, times, spec.order, len(times)
        self.m = limits.q_max.size
        self.families = rules.limit_families(limits, spec)
        self.joints = [fam.joints for fam in self.families]
        self.bounds = [fam.bounds(times, spec.intervals) for fam in self.families]
        self.first = rules.first_interval(times, spec.intervals)
        self.smooth = (tuple(rules.smooth_end_orders(spec))
                       if end == "smooth" and spec.formulation != "paper" else ())  # fmt: skip
        labs = []
        for fam, J in zip(self.families, self.joints):
            labs += [(fam.name, int(j), t) for t in times for j in J]
        for r in self.smooth:
            labs += [(f"end derivative {r}", j, 1.0) for j in range(self.m)]
        self.labels = labs
        self._scatter: dict[int, list] = {}  # intervals k -> each family's flat G indices
        self._G: tuple | None = None  # the last read-only maps' (Cu, CuT's owner, G)

    def scatter(self, k: int) -> list:
        """Each family's flat indices into G (rows, k·m) of its entries G4[p, jj, i, J[jj]] in
        the order (jj, p, i) of ``Cu[r][None] / s[J][:, None, None]``."""
        hit = self._scatter.get(k)
        if hit is None:
            hit, row0, P, m = [], 0, self.P, self.m
            for J in self.joints:
                jj, p, i = np.meshgrid(np.arange(J.size), np.arange(P), np.arange(k),
                                       indexing="ij")  # fmt: skip
                hit.append(((row0 + p * J.size + jj) * (k * m) + i * m + J[jj]).ravel())
                row0 += P * J.size
            self._scatter[k] = hit
        return hit

    def jacobian(self, Cu, CuT) -> np.ndarray:
        """G of :func:`linear_rows` (it depends on the maps only); kept, read-only, while the
        maps are the same read-only arrays (:func:`~casadi_interp.motion.integrator.point_maps`
        caches its own: every solve at one duration)."""
        owner = CuT if CuT.base is None else CuT.base
        hit = self._G
        if hit is not None and hit[0] is Cu and hit[1] is owner:
            return hit[2]
        P, m, k = self.P, self.m, Cu.shape[-1]
        rows = sum(P * J.size for J in self.joints)
        G = np.zeros((rows + m * len(self.smooth), k * m))
        Gf = G.reshape(-1)
        for fam, J, idx in zip(self.families, self.joints, self.scatter(k)):
            Gf[idx] = (Cu[fam.order][None] / fam.scale[J][:, None, None]).ravel()
        for i, r in enumerate(self.smooth):
            G[rows + i * m: rows + (i + 1) * m] = np.kron(CuT[r], np.eye(m))
        if _immutable(Cu) and _immutable(owner):
            G.setflags(write=False)
            self._G = (Cu, owner, G)
        return G

    def __call__(self, X0, Cx, Cu, CxT, CuT, labels: bool = True):
        """See :func:`linear_rows`."""
        n, m = self.n, self.m
        G = self.jacobian(Cu, CuT)
        c, lo, hi = [], [], []
        for fam, J, (lo_t, hi_t) in zip(self.families, self.joints, self.bounds):
            r, s = fam.order, fam.scale
            c.append(((Cx[r] @ X0)[:, J] / s[J]).ravel())
            lo_p, hi_p = lo_t, hi_t
            if r < n:  # on the first interval never tighter than the start's own value
                lo_p, hi_p = lo_t.copy(), hi_t.copy()
                fam.relax(lo_p, hi_p, X0[r], self.first, J)
            lo.append(lo_p.ravel())
            hi.append(hi_p.ravel())
        for r in self.smooth:
            c.append((CxT[r] @ X0).ravel())
            lo.append(np.zeros(m))
            hi.append(np.zeros(m))
        return G, np.concatenate(c), np.concatenate(lo), np.concatenate(hi), (
            list(self.labels) if labels else [])


def _immutable(a: np.ndarray) -> bool:
    """Whether nothing can write to a's data (it and its owner are read-only)."""
    b = a.base
    return not a.flags.writeable and (b is None or isinstance(b, np.ndarray)
                                      and not b.flags.writeable)  # fmt: skip


def linear_rows(limits, spec, times, end: str, X0, Cx, Cu, CxT, CuT, labels: bool = True):
    """Limit rows that are linear in U: (G, c, lo, hi, labels) with value G·vec(U) + c, from
    the point maps (Cx, Cu) (eq. 9) at the constraint points' ``times`` (fractions of T), each
    family's bounds by :func:`casadi_interp.nlp.rules.limit_families` (margin, first-interval
    rule); with end "smooth" also q^(r)(T) = 0 for r = 2 … n−1 from the maps at T (CxT,
    CuT). Row (p, j) of a family is point p, joint j; ``labels=False``: an empty label list.
    One structure's repeated calls: :class:`LinearRows`."""
    return LinearRows(limits, spec, times, end)(X0, Cx, Cu, CxT, CuT, labels)


def quadratic_objective(spec, X0, dt: float):
    """S(U) = Σ W (Gx X0 + Gq U)² over Gauss–Legendre nodes (exact: the integrand is a
    polynomial of degree 2(n − r) per interval): (Gx X0, Gq, W)."""
    n, k = spec.order, spec.intervals
    r = rules.smoothness_order(spec)
    nodes, weights = rules.quadrature(n + 1)
    Cx, Cu = point_maps(n, k, dt, nodes)
    return Cx[r] @ X0, Cu[r], np.tile(weights * dt, k)

"""Minimum time with T as a decision variable, on the dense SQP's own rows.

In normalised time s = t/T ∈ [0, 1] the chain's n-th derivative W = d^n q/ds^n = T^n U is
piecewise constant on k intervals of length 1/k, so the maps of eq. (9) are constants and the
physical r-th derivative at any point is

    D_r = Σ_c Cx[r, c] T^(c−r) X_0,c + T^(−r) Cu[r] W,

smooth in (W, T) with an exact ∂D_r/∂T. Every row of the fixed-T problem (limits with their
margins, torques, goal rows, end "smooth", distance rows: :meth:`SqpBackend.blocks`, one
problem definition) then gets one more Jacobian column, and

    min  T    s.t. the same rows, T >= T_lo,

is solved by the same dense SQP (:mod:`sqp_core`) from a plan that works at some T_0: a
feasible start and an ℓ1-merit line search make it descend towards a locally minimal T. The
QP's curvature is proximal only (δ = 2e-4/|W_0|² on W, ρ = 20/T_0 on T: steps stay bounded
where no row binds yet; the minimiser is unchanged). Without the torques' curvature the
iterations converge linearly: T gets within ~0.5 % of its limit in ~20 iterations and then
crawls, so the caller stops early and polishes at fixed T. The minimum is local (the
problem is not convex): the caller descends from more than one start.

Why not Ipopt on an ``Opti`` statement of the same NLP (tried): from a feasible plan at 1.0 s
on Table IV (k = 16) Ipopt's interior point left it and converged to a local minimum at
1.098 s, in 1–14 s depending on its warm-start options; this SQP starts where the plan is.
Via-points are not handled (their normalised times t_i/T move across knots as T changes).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ..errors import SolverError
from ..motion.integrator import point_maps, time_maps
from . import sqp_core
from .base import SolveReport
from .sqp import SqpBackend

REG = 1e-4  # the proximal weight on W, relative to |W_0|² (H only: the minimiser stays)


@dataclass(frozen=True)
class FreeTimeSolution:
    """A locally minimal duration T [s] and the SQP's report; ``report.x`` is vec U, the
    physical controls (k·m) at T."""

    T: float
    report: SolveReport


@lru_cache(maxsize=16)
def _unit_maps(n: int, k: int, fracs: tuple[float, ...]) -> tuple[np.ndarray, ...]:
    """The maps of eq. (9) in normalised time (intervals of 1/k): constants, read-only."""
    maps = (*point_maps(n, k, 1.0 / k, fracs), *time_maps(n, k, 1.0 / k, [1.0]))
    for a in maps:
        a.setflags(write=False)
    return maps


def time_ctx(backend: SqpBackend, p: np.ndarray, T: float, tau0=None) -> dict:
    """The rows' context at duration T [s] for the variables (vec W, T), with the ∂/∂T maps
    that :meth:`SqpBackend.blocks` turns into the T column (``tau0``: the start's torques,
    if known)."""
    return TimeRows(backend, p, tau0).ctx(T)


class TimeRows:
    """What :func:`time_ctx` needs that does not depend on T, for one back-end and start:
    the linear rows' bounds and their offsets split by the start's derivative c (an offset
    scales as T^(c−r)), the torque bounds; ``ctx(T)`` then only rescales. Built once per
    descent: every trial point of the line search changes T."""

    def __init__(self, backend: SqpBackend, p: np.ndarray, tau0=None):
        n, k = backend.n, backend.k
        X0, gp, times, _ = backend.unpack(np.asarray(p, float))
        if times.size:
            raise SolverError("free time: via-points are not handled (their times are absolute)")
        self.backend, self.X0, self.n = backend, X0, n
        self.maps = Cx, Cu, gCx, gCu = _unit_maps(n, k, tuple(backend.fracs))
        nd = Cx.shape[0]
        self.r = np.arange(nd)[:, None, None].astype(float)
        self.c = np.arange(n)[None, None, :].astype(float)
        # the linear rows: G(T) = T^(-r) G(1) row by row (r the row's derivative), and the
        # offsets Σ_c T^(c−r) K_c with K_c the part of X0's row c (no control columns)
        self.G1, self.fam, self.labels = _unit_rows(backend, X0, Cx, Cu, gCx, gCu)
        none, gnone = Cu[..., :0], gCu[..., :0]
        parts = []
        for c in range(n):
            Xc = np.zeros_like(X0)
            Xc[c] = X0[c]
            parts.append(backend.linear_blocks(Xc, Cx, none, gCx[:, 0], gnone[:, 0],
                                                labels=False)[1])  # fmt: skip
        self.K = np.array(parts)  # (n, rows)
        self.lo, self.hi = backend.linear_blocks(X0, Cx, none, gCx[:, 0], gnone[:, 0],
                                                  labels=False)[2:4]  # fmt: skip
        self.expo = np.arange(n)[:, None] - self.fam[None, :]  # (n, rows): c − r
        lin = (self.G1, self.K.sum(axis=0), self.lo, self.hi, self.labels)
        self.base = backend.maps_ctx(X0, gp, Cx, Cu, gCx, gCu, lin=lin, tau0=tau0)

    def ctx(self, T: float) -> dict:
        """The rows' context at T [s] (see :func:`time_ctx`)."""
        Cx, Cu, gCx, gCu = self.maps
        r, c, X0, fam = self.r, self.c, self.X0, self.fam
        sx, dsx = T ** (c - r), (c - r) * T ** (c - r - 1)
        su, dsu = T ** (-r), -r * T ** (-r - 1)
        e = self.expo
        c0 = np.sum(T**e * self.K, axis=0)
        dc = np.sum(e * T ** (e - 1) * self.K, axis=0)
        Cxs, gCxs = Cx * sx, gCx * sx
        ctx = dict(self.base)
        ctx.update({"off": Cxs @ X0, "Cu": Cu * su, "goff": gCxs @ X0, "gCu": gCu * su,
                    "lin": (self.G1 * (T ** -fam)[:, None], c0, self.lo, self.hi, self.labels),
                    "doff": (Cx * dsx) @ X0, "dCu": Cu * dsu, "dgoff": (gCx * dsx) @ X0,
                    "dgCu": gCu * dsu,
                    "dlin": (self.G1 * (-fam * T ** (-fam - 1))[:, None], dc)})  # fmt: skip
        return ctx


_ROWS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_FAMILY = {"position": 0, "velocity": 1, "acceleration": 2, "jerk": 3}


def _unit_rows(backend: SqpBackend, X0, Cx, Cu, gCx, gCu) -> tuple[np.ndarray, np.ndarray, list]:
    """(G at T = 1, each row's derivative order r, labels), once per back-end (G is X0-free)."""
    hit = _ROWS.get(backend)
    if hit is None:
        G, _, _, _, labels = backend.linear_blocks(X0, Cx, Cu, gCx[:, 0], gCu[:, 0])
        fam = np.array([_FAMILY.get(nm, int(nm.rsplit(" ", 1)[-1]) if nm.startswith("end")
                                    else -1) for nm, _, _ in labels], float)  # fmt: skip
        if np.any(fam < 0):  # pragma: no cover - a row family this module does not know
            raise SolverError(f"free time: unknown linear row families in {set(labels)}")
        hit = _ROWS[backend] = (G, fam, labels)
    return hit


def descend(backend: SqpBackend, p: np.ndarray, T0: float, U0: np.ndarray, *,
            lower: float = 0.0, max_iter: int = 60,
            max_elastic: int = 0) -> FreeTimeSolution:  # fmt: skip
    """From the plan (or guess) U0 (k, m) at T0 [s] (parameters p, whose T is ignored) to a
    locally minimal T >= ``lower``; ``max_elastic``: give up after that many elastic steps
    (0 = never)."""
    t0 = time.perf_counter()
    n, km = backend.n, backend.k * backend.m
    W0 = np.asarray(U0, float).ravel() * T0**n
    delta = 2 * REG / max(float(W0 @ W0), 1e-12)  # proximal curvature on W (in H only)
    rho = 20.0 / T0
    T_lo = max(lower, 0.05 * T0)
    tau0 = backend.start_torque(backend.unpack(np.asarray(p, float))[0])
    rows = TimeRows(backend, p, tau0)

    B = np.diag(np.r_[np.full(km, delta), rho])  # the Lagrangian's curvature, by BFGS
    last: dict = {}

    def evaluate(x, jac=True, lam=None):
        nonlocal B
        W, T = x[:-1], float(x[-1])
        if T <= 0.5 * T_lo:  # far below the bound: maps blow up; reject the trial point
            return np.inf, None, None, np.full(n_rows, np.nan), None, np.inf
        ctx = rows.ctx(T)
        blocks, loss = backend.blocks(W, ctx, jac)
        g = np.concatenate([b.value for b in blocks] + [[T]])
        if not jac:
            return T, None, None, g, None, float(loss[0])
        J = np.vstack([b.jac for b in blocks] + [np.r_[np.zeros(km), 1.0][None, :]])
        if lam is not None and last:  # damped BFGS (Powell) on ∇L = ∇f + Jᵀλ (DAQP's sign)
            sv, y = x - last["x"], (J - last["J"]).T @ lam
            Bs = B @ sv
            sBs, sy = float(sv @ Bs), float(sv @ y)
            if sBs > 1e-300:
                if sy < 0.2 * sBs:
                    th = 0.8 * sBs / (sBs - sy)
                    y, sy = th * y + (1 - th) * Bs, float(sv @ (th * y + (1 - th) * Bs))
                B = B - np.outer(Bs, Bs) / sBs + np.outer(y, y) / sy
        last.update(x=x.copy(), J=J)
        return T, np.r_[np.zeros(km), 1.0], B, g, J, float(loss[0])

    blocks, _ = backend.blocks(W0, rows.ctx(T0), jac=False)
    n_rows = sum(b.value.size for b in blocks) + 1
    lo = np.concatenate([b.lo for b in blocks] + [[T_lo]])
    hi = np.concatenate([b.hi for b in blocks] + [[np.inf]])
    opts = sqp_core.Options(max_iter=max_iter, tol_step=1e-7, curvature=True, f_stall=1e-4,
                            max_elastic=max_elastic)  # fmt: skip
    try:
        res = sqp_core.solve(evaluate, np.r_[W0, T0], lo, hi, opts)
    except (ValueError, np.linalg.LinAlgError) as e:
        return FreeTimeSolution(T0, SolveReport(np.asarray(U0, float), "solver_error", False, 0,
                                                time.perf_counter() - t0,
                                                f"{type(e).__name__}: {e}"))  # fmt: skip
    T = float(res.x[-1])
    rep = SolveReport(x=res.x[:-1] / T**n, status=res.status, solved=res.solved,
                      iterations=res.iterations, solve_time=time.perf_counter() - t0,
                      message=res.message, objective_history=tuple(res.objective_history),
                      violation_history=tuple(res.violation_history),
                      extras={"elastic_steps": res.elastic_steps})  # fmt: skip
    return FreeTimeSolution(T, rep)


_IPOPT_FT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def ipopt_free_time(problem, name: str = "ipopt") -> IpoptFreeTime:
    """The free-time Ipopt solver of ``problem``, built once per problem and engine."""
    per = _IPOPT_FT.setdefault(problem, {})
    if name not in per:
        per[name] = IpoptFreeTime(problem, name)
    return per[name]


class IpoptFreeTime:
    """Ipopt on the problem's free-time NLP (:attr:`Problem.free_time`: the same rows, T a
    decision variable, minimise T), built once per problem; ``solve`` descends from a plan."""

    def __init__(self, problem, name: str = "ipopt", max_iter: int = 200):
        self.problem = problem
        ip: dict[str, Any] = {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": 1e-9,
                              "max_cpu_time": 30.0}  # fmt: skip
        if name == "ipopt-lbfgs":
            ip["hessian_approximation"] = "limited-memory"
        opts: dict[str, Any] = {"print_time": False, "expand": True, "ipopt": ip}
        self.solver = ca.nlpsol("free_time", "ipopt", problem.free_time, opts)

    def solve(self, p: np.ndarray, T0: float, U0: np.ndarray, T_lo: float,
              T_hi: float) -> FreeTimeSolution:  # fmt: skip
        """From the plan U0 (k, m) at T0 [s] (p's duration slot unused): the T* found and a
        report whose x is vec U at T*."""
        t0 = time.perf_counter()
        lbg, ubg = self.problem.bounds(p)
        x0 = np.r_[np.asarray(U0, float).ravel(), T0]
        try:
            sol = self.solver(x0=x0, p=p, lbg=np.r_[lbg, T_lo], ubg=np.r_[ubg, T_hi])
        except RuntimeError as e:
            rep = SolveReport(x=x0[:-1], status="solver_error", solved=False, iterations=0,
                              solve_time=time.perf_counter() - t0, message=str(e))
            return FreeTimeSolution(T0, rep)
        st = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        rep = SolveReport(x=x[:-1], status=str(st.get("return_status", "")),
                          solved=bool(st.get("success", False)),
                          iterations=int(st.get("iter_count", 0)),
                          solve_time=time.perf_counter() - t0,
                          message=str(st.get("return_status", "")))  # fmt: skip
        return FreeTimeSolution(float(x[-1]), rep)

"""A small dense SQP for problems whose constraint rows come in generic blocks.

    min f(x)  s.t.  lo <= g(x) <= hi      (lo == hi: equality rows)

The caller supplies ``evaluate(x, jac=True) -> (f, grad f, H, g, J, loss)`` (with
``jac=False`` only f and g are needed: line-search trial points) with H a positive
(semi)definite curvature (exact for quadratic objectives, Gauss–Newton for least squares; no
constraint curvature). Each iteration solves one QP with DAQP on the rows that can be active
(row screening, re-solved with every row the step would violate), falls back to an elastic QP
(ℓ1 slacks, big penalty) when the linearisation is infeasible, and backtracks on the ℓ1 merit
f + μ Σ viol. Nothing is kept between calls: the same inputs give the same x bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import daqp
import numpy as np

BIG = 1e30
#: DAQP's primal tolerance in the SQP's QPs (the generated C planner reads it too)
QP_PRIMAL_TOL = 1e-9


@dataclass
class Options:
    max_iter: int = 100
    tol_feas: float = 1e-10  # largest row violation
    tol_step: float = 1e-9  # ||d||_inf / (1 + ||x||_inf)
    tol_f: float = 0.0  # stop as soon as f <= tol_f and feasible (zero-residual problems)
    screen: float = 0.3  # keep inequality rows within this fraction of their range of a bound
    #: re-solve the QP (at most screen_rounds times) with every unscreened row its step
    #: would break by more than screen_break
    screen_rounds: int = 10
    screen_break: float = 1e-9
    #: the ℓ1-merit weight μ ≥ mu_factor · max |λ| + mu_floor, and the Armijo fraction
    mu_factor: float = 1.5
    mu_floor: float = 1e-6
    armijo: float = 1e-4
    #: converged when no step length lowers the merit, feasible, and the step is below this
    #: (relative to 1 + max |x|)
    tiny_step: float = 1e-6
    elastic_penalty: float = 1e6
    max_backtracks: int = 30
    verbose: bool = False
    #: pass the QP's multipliers to ``evaluate(x, lam=...)`` so that it can add constraint
    #: curvature to H (the caller keeps H positive semidefinite)
    curvature: bool = False
    #: stop (converged) once feasible to ``stall_feas`` when f fell by less than this fraction
    #: over the last ``stall_window`` iterations (0 = off): the free-time SQP's crawl on a
    #: degenerate vertex, a stage-1 trial stalled at a local minimum of eq. (12)
    f_stall: float = 0.0
    #: and the same with this larger fraction once f <= ``near_f`` (0 = off): near enough to
    #: the goal a linear crawl is not worth its iterations (stage 1, whose end only seeds)
    f_stall_near: float = 0.0
    near_f: float = 0.0
    stall_feas: float = 1e-8
    stall_window: int = 3
    #: give up (status "elastic_limit") after this many elastic steps (0 = never): a check that
    #: only asks whether a plan exists need not run a hopeless solve to max_iter
    max_elastic: int = 0
    #: with ``curvature``: from the first full step (α = 1) that lands at a largest row
    #: violation of at most this on, ask ``evaluate(x, lam=..., exact=True)`` for the exact
    #: (convexified) curvature: Newton steps (0 = never). The projected curvature alone
    #: converges only linearly where a partial goal leaves a flat valley (rate ~0.6 on
    #: position-only goals), and its stop then falls where the merit's rounding stops the
    #: line search, ~1e-6 from the solution (issue #19: the C and Python SQPs parted there).
    #: Where the step lands, not where it starts: a steered seed is feasible but far from the
    #: optimum, and on a 7-joint arm its first full step left it at violations ~1e-3, where
    #: the exact model's steps crept (witnessed Panda targets, seeds 0-1, 30 each: every
    #: attempt's iterations 2,745 -> 2,474, the largest 224 -> 160; UR5 and IRB-120 the same)
    newton_feas: float = 0.0
    #: a step bound: the line search starts at α = min(1, min_i step_max_i / |(step_map d)_i|)
    #: (None: at 1). Stage 1 bounds each joint's change of q(T) (``rules.stage1_step``)
    step_map: np.ndarray | None = None
    step_max: np.ndarray | None = None
    #: second-order correction where the full step is rejected (Nocedal & Wright §18.3): the QP
    #: re-linearised at x + d gives d_s, the search runs on x + α d + α² (d_s − d) from α = 1 (a
    #: Panda reach's goal rows bend along its long steps: it crawled at α ≈ 1/64 to max_iter)
    soc: bool = False


@dataclass(frozen=True)
class TraceRow:
    """One SQP iteration as the trace records it (the C planner's ``ci_plan_trace_row``): the
    iterate x at its start, f and the largest row violation there, the QP step's ∞-norm, the
    accepted step length α (0 when the iteration stopped before the line search), the rows
    the QP saw (screened) and those with a non-zero multiplier (active), elastic mode."""

    iteration: int
    x: np.ndarray
    objective: float
    violation: float
    step: float
    alpha: float
    kept: int
    active: int
    elastic: bool


@dataclass
class Result:
    x: np.ndarray
    status: str
    solved: bool
    iterations: int
    loss_history: list = field(default_factory=list)
    objective_history: list = field(default_factory=list)
    violation_history: list = field(default_factory=list)
    message: str = ""
    elastic_steps: int = 0


def violation(g, lo, hi) -> np.ndarray:
    v = np.maximum(g - hi, lo - g)
    return np.maximum(0.0, v, out=v)


def _qp(H, c, J, blo, bhi, sense, tol):
    """min ½dᵀHd + cᵀd s.t. blo <= J d <= bhi (``sense``: DAQP's row kinds, 5 equalities, 0
    inequalities); (d, λ, exitflag)."""
    up = np.where(np.isfinite(bhi), bhi, BIG)
    lo = np.where(np.isfinite(blo), blo, -BIG)
    d, _, flag, info = daqp.solve(H, c, np.ascontiguousarray(J), up, lo, sense,
                                  primal_tol=tol, iter_limit=2000)  # fmt: skip
    return np.asarray(d), np.asarray(info["lam"]), flag


def _elastic_qp(H, c, J, blo, bhi, eq, rho):
    """The QP with every row soft (DAQP's soft constraints: a violation costs ~ρ·s²·1e6), so it
    is always feasible: the least-violation step when the linearisation has no feasible one."""
    sense = np.where(eq, 5 | 8, 8).astype(np.int32)
    up = np.where(np.isfinite(bhi), bhi, BIG)
    lo = np.where(np.isfinite(blo), blo, -BIG)
    d, _, flag, info = daqp.solve(H, c, np.ascontiguousarray(J), up, lo, sense,
                                  iter_limit=5000, rho_soft=1.0 / rho)  # fmt: skip
    return np.asarray(d), np.asarray(info["lam"]), flag


def _note(trace: list | None, row: tuple, alpha: float) -> None:
    """Append this iteration's :class:`TraceRow` (``row``: it, x, f, viol, step, keep, lam,
    elastic) to ``trace`` if there is one."""
    if trace is not None:
        it, x, f, viol, step, keep, lam, elastic = row
        trace.append(TraceRow(it, x.copy(), f, float(viol.max(initial=0.0)), step, alpha,
                              int(keep.size), int(np.count_nonzero(lam)), bool(elastic)))


def solve(evaluate, x0, lo, hi, opts: Options | None = None,
          trace: list | None = None) -> Result:  # fmt: skip
    """Run the SQP from x0; see the module docstring. ``trace``: a list that gets one
    :class:`TraceRow` per iteration."""
    o = opts or Options()
    x = np.array(x0, dtype=float)
    eq = lo == hi
    sense = np.where(eq, 5, 0).astype(np.int32)
    rng = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    near_hi, near_lo = hi - o.screen * rng, lo + o.screen * rng
    f, grad, H, g, J, loss = evaluate(x)
    viol = violation(g, lo, hi)  # always that of the current g
    history, mu, elastic = [], 0.0, 0
    objectives: list[float] = []
    violations: list[float] = []

    def record():
        history.append(loss)
        objectives.append(f)
        violations.append(float(viol.max(initial=0.0)))

    status, message = "max_iter", "iteration limit reached"
    it = 0
    newton = False
    for it in range(1, o.max_iter + 1):
        vmax, vsum = float(viol.max(initial=0.0)), float(viol.sum())
        # row screening: equalities, violated rows and inequalities near a bound
        near = eq | (viol > 0) | (g > near_hi) | (g < near_lo)
        keep = near.nonzero()[0]
        blo, bhi = lo - g, hi - g
        for _ in range(o.screen_rounds):
            d, lam_k, flag = _qp(H, grad, J[keep], blo[keep], bhi[keep], sense[keep],
                                 QP_PRIMAL_TOL)
            if flag not in (1, 2):
                break
            pred = violation(J @ d, blo, bhi)  # rows the step would break
            pred[keep] = 0.0
            extra = (pred > o.screen_break).nonzero()[0]
            if extra.size == 0:
                break
            near[extra] = True  # the union, sorted: extra and keep are disjoint
            keep = near.nonzero()[0]
        lam = np.zeros(g.size)
        elastic_step = flag not in (1, 2)
        if flag in (1, 2):
            lam[keep] = lam_k
            mu = max(mu, o.mu_factor * float(np.abs(lam).max(initial=0.0)) + o.mu_floor)
            dphi = float(grad @ d) - mu * vsum
        else:  # infeasible (or failed) linearisation: elastic mode on the screened rows
            elastic += 1
            if o.max_elastic and elastic > o.max_elastic:
                status, message = "elastic_limit", f"{o.max_elastic} elastic steps: given up"
                record()
                break
            d, lam_k, flag = _elastic_qp(H, grad, J[keep], blo[keep], bhi[keep], eq[keep],
                                         o.elastic_penalty)  # fmt: skip
            if flag not in (1, 2):
                status, message = "qp_failed", f"elastic QP failed (DAQP exit flag {flag})"
                break
            lam = np.zeros(g.size)
            lam[keep] = lam_k
            mu = max(mu, min(o.elastic_penalty,
                             o.mu_factor * float(np.abs(lam).max()) + o.mu_floor))
            lin = violation(g + J @ d, lo, hi).sum()
            dphi = float(grad @ d + 0.5 * d @ H @ d) - mu * float(viol.sum() - lin)
        phi = f + mu * vsum
        step = float(np.abs(d).max(initial=0.0))
        row = (it, x, f, viol, step, keep, lam, elastic_step)  # what the trace records
        if vmax <= o.tol_feas and (
            step <= o.tol_step * (1 + float(np.abs(x).max())) or f <= o.tol_f
        ):
            _note(trace, row, 0.0)
            if o.curvature and o.newton_feas and not newton and not f <= o.tol_f:
                # a stop found with the projected curvature: where a partial goal leaves a flat
                # valley its step understates the distance to the solution; Newton's confirms
                newton = True
                f, grad, H, g, J, loss = evaluate(x, lam=lam, exact=True)
                viol = violation(g, lo, hi)
                continue
            status, message = "converged", "step and constraint violation below tolerance"
            record()
            it -= 1
            break
        alpha, accepted = 1.0, False
        if o.step_map is not None:
            ratio = float((np.abs(o.step_map @ d) / o.step_max).max())
            if ratio > 1.0:
                alpha = 1.0 / ratio
        soc, arc = o.soc and alpha == 1.0 and not elastic_step, None  # arc: d_s − d
        for _ in range(o.max_backtracks):
            xt = x + alpha * d if arc is None else x + alpha * d + alpha * alpha * arc
            ft, _, _, gt, _, _ = evaluate(xt, jac=False)
            vt = violation(gt, lo, hi)
            phit = ft + mu * float(vt.sum())
            if math.isfinite(phit) and phit <= phi + o.armijo * alpha * min(dphi, 0.0):
                accepted = True
                break
            if soc:  # the full step rejected: correct it, and search along the arc from α = 1
                soc = False
                Jd = J @ d
                ds, _, fs = _qp(H, grad, J[keep], (lo - gt + Jd)[keep], (hi - gt + Jd)[keep],
                                sense[keep], QP_PRIMAL_TOL)  # fmt: skip
                if fs in (1, 2):
                    arc = ds - d
                    continue
            alpha *= 0.5
        if not accepted:
            if vmax <= o.tol_feas and step <= o.tiny_step * (
                    1 + np.abs(x).max()):  # fmt: skip
                status, message = "converged", "no merit decrease along a tiny step"
            else:
                status, message = "line_search_failed", f"no ℓ1-merit decrease (μ = {mu:.3g})"
            _note(trace, row, 0.0)
            record()
            break
        if vmax <= o.tol_feas and alpha * step <= o.tol_step * (
                1 + float(np.abs(x).max())):  # fmt: skip
            _note(trace, row, alpha)
            # feasible, and the merit accepts only a step at rounding level: on redundant
            # arms the search otherwise ran to max_iter at α ~ 1e-9 (7 joints: 100 iterations
            # where the optimum was reached in 50)
            status, message = "converged", "feasible; the accepted step is below tolerance"
            record()
            break
        if o.verbose:
            print(
                f"{it:3d} f {f:.6e} viol {vmax:.1e} |d| {step:.1e}"
                f" alpha {alpha:.3g} mu {mu:.2e} rows {keep.size} flag {flag}"
            )
        _note(trace, row, alpha)
        x = xt
        if o.curvature and o.newton_feas:
            newton = newton or (alpha == 1.0 and vt.max(initial=0.0) <= o.newton_feas)
            f, grad, H, g, J, loss = evaluate(x, lam=lam, exact=newton)
        else:
            f, grad, H, g, J, loss = evaluate(x, lam=lam) if o.curvature else evaluate(x)
        viol = violation(g, lo, hi)
        record()
        w = o.stall_window
        if (o.f_stall and len(objectives) > w and violations[-1] <= o.stall_feas
                and objectives[-1 - w] - f <= (o.f_stall_near if f <= o.near_f
                                               else o.f_stall) * abs(f)):  # fmt: skip
            status, message = "converged", "objective stalled (feasible)"
            break
    solved = status == "converged"
    if elastic and not solved:
        message += f"; {elastic} elastic step(s): linearisation was infeasible"
        if status == "max_iter":
            status = "elastic_max_iter"
    return Result(x, status, solved, it, history, objectives, violations, message, elastic)

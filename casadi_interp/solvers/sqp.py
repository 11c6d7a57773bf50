"""The dense SQP back-end (``solver="sqp"``) over one :class:`~casadi_interp.problem.Problem`.

Given (T, X_0) every derivative at every constraint point is affine in the controls U
(``D_r = Cx_r X_0 + Cu_r U``, exact Taylor maps, eq. 9), so position/velocity (and finite
acceleration/jerk) limits are linear rows and ∫|q^(r)|² is an exact quadratic, both built in
numpy once per ``solve`` call. Only the torques at the constraint points and the end pose/twist
are nonlinear: ONE CasADi function per structure returns them and their Jacobians w.r.t. the
point states (:mod:`.sqp_function`), chained to U here in numpy. The rows are generic blocks
(:class:`Block`: value, Jacobian in U, bounds, labels) solved by :mod:`.sqp_core`; "reach"
minimises the quadratic, "paper" (eq. 12) runs Gauss–Newton on the end residual; smoothness
"torque" runs Gauss–Newton on Σ w |τ/τ_max|² at the quadrature nodes (:mod:`.sqp_objective`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..motion.integrator import point_maps, time_maps
from ..nlp import rules
from ..symbolic.buffered import Buffered
from ..task.goal import GoalSpec
from . import curvature, sqp_core
from .base import SolveReport
from .linear_rows import Block, LinearRows
from .sqp_function import SqpFunction
from .sqp_objective import SmoothnessObjective

#: Gauss–Newton's Hessian 2JᵀJ + GN_REG·I on the "paper" residual (JᵀJ is singular: fewer
#: residuals than controls); the generated C planner reads it
GN_REG = 1e-8
#: the "paper" problem's stall rule (``sqp_core.Options.f_stall``; the C planner reads it)
PAPER_F_STALL = 0.01
#: and once its loss is at most rules.STAGE1_STALLED (near enough to seed stage 2), a trial that
#: fell by less than this fraction over 3 iterations stops too (``Options.f_stall_near``)
PAPER_F_STALL_NEAR = 1.0


class SqpBackend:
    """``solve(x0, p) -> SolveReport`` like the other back-ends, on the problem's structure.

    The problem is a :class:`~casadi_interp.nlp.problem.Problem` (any task: goals at T and at
    via-point times, smooth end, collision rows); its rows' bounds, scales and margins come from
    :mod:`casadi_interp.nlp.rules`, as the symbolic form's do, and its Opti form is never built
    here. Its history (loss, objective, violation per iteration) is always recorded: it is
    free."""

    def __init__(self, problem, name: str = "sqp", *, verbose: bool = False, max_iter: int = 100,
                 history: bool = True, compiled: bool = False):  # fmt: skip
        t0 = time.perf_counter()
        self.name, self.compiled = name, compiled
        self.problem, self.spec, self.robot = problem, problem.spec, problem.robot
        s, robot = self.spec, self.robot
        self.n, self.k, self.m = s.order, s.intervals, robot.dof
        self.fracs = rules.point_fractions(s)
        self.P = s.intervals * len(self.fracs)
        self.times = rules.point_times(s)
        task = getattr(problem, "task", None)
        self.goals = task.goals if task else (GoalSpec("full", robot.dof),)
        self.end = task.end if task else "free"
        self.collision = task.collision if task else None
        self.paths = task.paths if task else None
        self.unpack = problem.unpack
        self.verbose = verbose
        self.opts = sqp_core.Options(max_iter=max_iter, verbose=verbose)
        self.opts.curvature = s.formulation != "paper"
        if self.opts.curvature:
            self.opts.newton_feas = 1e-4
            self.opts.soc = True  # the reach's second-order correction (sqp_core.Options.soc)
        if s.formulation == "paper":
            self.opts.tol_f = 1e-24
            # Gauss–Newton on eq. (12) converges in ~10–20 iterations when it converges at
            # all; a stalled start is better abandoned for the next seeded one (measured on
            # benchmarks/bench_fastcore.py: the long tail was stalls of 60–230 iterations)
            self.opts.max_iter = min(max_iter, 40)
            # and a trial whose loss fell by less than 1 % over 3 iterations has stalled at a
            # local minimum (on a branch its limits forbid): the next seeded one starts at once
            # (witnessed IRB-120, UR5, Panda targets, seeds 0-1, and Table IV at T = 1-2 s:
            # 236 of 250 failed trials end earlier, 3,155 of their 6,712 iterations saved; none
            # of 323 trials that reached loss < 1e-12 ever fell by less than 1.7 % over 3)
            self.opts.f_stall = PAPER_F_STALL
            self.opts.f_stall_near, self.opts.near_f = PAPER_F_STALL_NEAR, rules.STAGE1_STALLED
            self.opts.step_max = rules.stage1_step(robot)
        n_obs = getattr(problem, "n_obstacle", 0)
        self.function = SqpFunction(robot, s, self.goals, self.collision, self.paths, n_obs,
                                    self.times, compiled)  # fmt: skip
        self.library = self.function.library
        self.reach_objective = SmoothnessObjective(robot, s)
        # what every solve shares: the linear rows' structure, the torque bounds, the labels
        self.linear = LinearRows(robot.limits, s, self.times, self.end)
        self.torque = rules.torque_family(robot.limits, s)
        self.torque_bounds = self.torque.bounds(self.times, self.k, joints=np.arange(self.m))
        self.first = rules.first_interval(self.times, self.k)
        self.tlab = [("torque", j, t) for t in self.times for j in range(self.m)]
        self._tau = Buffered(robot.symbolic["inverse_dynamics"])
        self._last_ctx: tuple[tuple, dict] | None = None
        self.build_time = time.perf_counter() - t0

    # ---- one solve ----------------------------------------------------------------------------
    def linear_blocks(self, X0, Cx, Cu, CxT, CuT, labels: bool = True):
        """See :func:`casadi_interp.solvers.linear_rows.linear_rows`."""
        return self.linear(X0, Cx, Cu, CxT, CuT, labels)

    def row_bounds(self, ctx) -> list[tuple]:
        """(lo, hi, labels) of each of :meth:`blocks`' blocks, in its order (x-free)."""
        f, lin = self.function, ctx["lin"]
        out = [lin[2:5], (ctx["tlo"], ctx["thi"], ctx["tlab"])]
        if f.n_dist:
            out.append((ctx["dlo"], ctx["dhi"], ctx["dlab"]))
        if f.n_path:
            n = self.P * f.n_path
            out.append((np.full(n, -np.inf), np.zeros(n), f.path_labels))
        out.append((f.end_lo, f.end_hi, f.goal_labels))
        return out

    def blocks(self, x, ctx, jac=True):
        """Every constraint block at x (vec U); ctx holds the per-call maps. Without jac the
        nonlinear blocks' Jacobians are None (line-search trial points)."""
        k, m, P, f = self.k, self.m, self.P, self.function
        bounds = iter(self.row_bounds(ctx))
        U = x.reshape(k, m)
        # the point states (q, q̇, q̈) and the goal states (q, q̇): the orders the rows read
        pts = ctx.get("pts") or f.state_maps(ctx["off"], ctx["Cu"], ctx["goff"], ctx["gCu"])
        tau, dtau, dist, ddist, e, de, loss = f.evaluate_affine(*pts, U, ctx["gp"], jac)
        lin = ctx["lin"]
        out = [Block("linear limits", lin[0] @ x + lin[1], lin[0], *next(bounds))]
        Jt = Jd = Je = None
        if jac:
            Cu = ctx["Cu"]
            # ∂τ[p, a]/∂U[i, j] = Σ_r dtau[p, r·m + j, a] Cu[r, p, i]
            Jt = np.einsum("prja,rpi->paij", dtau.reshape(P, 3, m, m), Cu[:3]).reshape(P * m,
                                                                                      k * m)
            if f.n_dist:
                Jd = np.einsum("pja,pi->paij", ddist, Cu[0]).reshape(P * f.n_dist, k * m)
            G = len(self.goals)
            dE = de.reshape(2, G, m, -1)  # rows of [vec(QG); vec(QDG)] = (r, g, j)
            Je = np.einsum("rgje,rgi->eij", dE, ctx["gCu"][:2]).reshape(-1, k * m)
        out.append(Block("torque", tau.ravel(), Jt, *next(bounds)))
        if f.n_dist:
            out.append(Block("distance", dist.ravel(), Jd, *next(bounds)))
        if f.n_path:
            pv, dpv = f.path_out
            npr = f.n_path
            Jp = None
            if jac:
                Jp = np.einsum("prja,rpi->paij", dpv.reshape(P, 3, m, npr),
                               ctx["Cu"][:3]).reshape(P * npr, k * m)  # fmt: skip
            out.append(Block("path", pv.ravel(), Jp, *next(bounds)))
        out.append(Block("goal", e, Je, *next(bounds)))
        if jac and "dCu" in ctx:  # free time (solvers/free_time.py): every row's ∂/∂T at fixed W
            dD = ctx["doff"][:3] + np.einsum("rpi,ij->rpj", ctx["dCu"][:3], U)
            dDG = ctx["dgoff"][:2] + np.einsum("rgi,ij->rgj", ctx["dgCu"][:2], U)
            cols = [ctx["dlin"][0] @ x + ctx["dlin"][1],
                    np.einsum("prja,rpj->pa", dtau.reshape(P, 3, m, m), dD[:3]).ravel()]
            if f.n_dist:
                cols.append(np.einsum("pja,pj->pa", ddist, dD[0]).ravel())
            if f.n_path:
                cols.append(np.einsum("prja,rpj->pa", f.path_out[1].reshape(
                    P, 3, m, f.n_path), dD[:3]).ravel())  # fmt: skip
            cols.append(np.einsum("rgje,rgj->e", dE, dDG[:2]))
            for b, col in zip(out, cols):
                b.jac = np.hstack([b.jac, col[:, None]])
        return out, loss

    def _ctx(self, p):
        """The per-call maps for p: point and goal-time maps, linear rows, the solve's bounds and
        labels (stage 1's without its residual), the quadratic. The goal numbers aside they
        depend on (X0, via times, T) only: the last are kept (trials, seeds, one start share)."""
        n, k = self.n, self.k
        X0, gp, times, T = self.unpack(np.array(p, float))  # a copy: gp is a view into it
        key = (X0.tobytes(), times.tobytes(), float(T))
        if self._last_ctx is None or self._last_ctx[0] != key:
            dt = T / k
            Cx, Cu = point_maps(n, k, dt, self.fracs)
            gCx, gCu = time_maps(n, k, dt, np.r_[T, times])  # the final goal first, then vias
            ctx = self.maps_ctx(X0, None, Cx, Cu, gCx, gCu)
            ctx["pts"] = self.function.state_maps(ctx["off"], Cu, ctx["goff"], gCu)
            rows = self.row_bounds(ctx)[:-1 if self.spec.formulation == "paper" else None]
            ctx["rows"] = (np.concatenate([b[0] for b in rows]),
                           np.concatenate([b[1] for b in rows]), [a for b in rows for a in b[2]])
            if self.spec.formulation != "paper":
                ctx |= self.reach_objective.context(X0, dt)
            else:  # stage 1's step bound: each joint's q(T) = Σ_i gCu[0, 0, i] U[i, j]
                ctx["step_map"] = np.kron(gCu[0, 0], np.eye(self.m))
            self._last_ctx = (key, ctx)
        return self._last_ctx[1] | {"gp": gp}

    def start_torque(self, X0) -> np.ndarray:
        """τ at the start state X0 (order, dof): the robot's CasADi RNEA through a buffer."""
        z = np.zeros(self.m)
        return self._tau(X0[0], X0[1] if self.n >= 2 else z, X0[2] if self.n >= 3 else z)[0][0]

    def maps_ctx(self, X0, gp, Cx, Cu, gCx, gCu, lin=None, tau0=None) -> dict:
        """The rows' context from the point maps (Cx, Cu) and the goal-time maps (gCx, gCu):
        offsets, linear rows (``lin`` if the caller has them), bounds and labels; ``tau0``:
        the start's torques if known (:meth:`start_torque`)."""
        m, f, fam = self.m, self.function, self.torque
        tlo, thi = self.torque_bounds
        if np.any(np.isfinite(fam.hi)):  # on the first interval never tighter than the start's
            tau0 = self.start_torque(X0) if tau0 is None else tau0
            tlo, thi = tlo.copy(), thi.copy()
            fam.relax(tlo, thi, tau0, self.first, np.arange(m))
        ctx = {"off": Cx @ X0, "Cu": Cu, "goff": gCx @ X0, "gCu": gCu, "gp": gp,
               "lin": lin or self.linear_blocks(X0, Cx, Cu, gCx[:, 0], gCu[:, 0]),
               "tlo": tlo.ravel(), "thi": thi.ravel(), "tlab": list(self.tlab)}  # fmt: skip
        if f.n_dist:
            # a margin at the points (1 mm + 10 % of the clearance), as the limits have theirs:
            # the exact distance dips between constraint points; the dense check uses the
            # clearance itself
            assert self.collision is not None  # n_dist > 0 comes from a collision spec
            bound = rules.distance_bound(self.collision.clearance)
            ctx["dlo"] = np.full(self.P * f.n_dist, bound)
            ctx["dhi"] = np.full(self.P * f.n_dist, np.inf)
            ctx["dlab"] = [(lab, -1, t) for t in self.times for lab in f.dist_labels]
        return ctx

    def objective(self, x, p, ctx=None):
        """The reach objective S(U) (exact quadratic) at x; the stage-1 loss for "paper"."""
        if self.spec.formulation == "paper":
            return self.loss(x, p, ctx)
        if ctx is None:  # only the objective's maps, not every row's
            X0, _, _, T = self.unpack(np.asarray(p, float))
            ctx = self.reach_objective.context(X0, T / self.k)
        return self.reach_objective.evaluate(np.asarray(x, float), ctx, jac=False)[0]

    def loss(self, x, p, ctx=None):
        """Σ residual² of the goals (eq. 12 for the paper's goal)."""
        ctx = ctx or self._ctx(p)
        return float(self.blocks(np.asarray(x, float), ctx, jac=False)[1][0])

    def solve(self, x0: np.ndarray, p: np.ndarray, max_iter: int | None = None,
              max_elastic: int = 0, trace: list | None = None) -> SolveReport:  # fmt: skip
        """Solve from x0 with parameters p (``max_iter``: this call's iteration limit;
        ``max_elastic``: give up after that many elastic steps, 0 = never; ``trace``: a list
        that gets one :class:`~casadi_interp.solvers.sqp_core.TraceRow` per iteration)."""
        t0 = time.perf_counter()
        k, m, ne = self.k, self.m, self.function.ne
        ctx = self._ctx(p)
        opts = self.opts
        if max_iter is not None or max_elastic:
            opts = dataclasses.replace(opts, max_iter=opts.max_iter if max_iter is None
                                       else max_iter, max_elastic=max_elastic)  # fmt: skip
        paper = self.spec.formulation == "paper"
        if paper:
            opts = dataclasses.replace(opts, step_map=ctx["step_map"])
        reg = GN_REG * np.eye(k * m)

        def evaluate(x, jac=True, lam=None, exact=False):
            blocks, loss = self.blocks(x, ctx, jac)
            if paper:
                r, Jr = blocks[-1].value, blocks[-1].jac
                blocks = blocks[:-1]
            g = np.concatenate([b.value for b in blocks])
            J = np.concatenate([b.jac for b in blocks]) if jac else None
            if paper:
                if not jac:
                    return float(r @ r), None, None, g, None, float(loss[0])
                return float(r @ r), 2 * Jr.T @ r, 2 * Jr.T @ Jr + reg, g, J, float(loss[0])
            f, grad, Hq = self.reach_objective.evaluate(x, ctx, jac)
            if lam is not None and jac:
                Hx = None
                fn, lg = self.function, lam[-ne:]
                if exact:  # near a solution: Newton's curvature (the goal and path rows'),
                    # convex on the null space of the equality and the active rows
                    Hx = curvature.convexified(
                        Hq + curvature.goal(fn, x, ctx, lg, project=False)
                        + curvature.path(fn, x, ctx, lam[lam.size - ne - fn.P * fn.n_path:
                                                         lam.size - ne]),
                        J[eq_rows | (lam != 0)])  # fmt: skip
                Hq = Hx if Hx is not None else Hq + curvature.goal(fn, x, ctx, lg)
            return f, grad, Hq, g, J, float(loss[0])

        np.asarray(x0, float).reshape(k, m)  # a wrong size raises here, not as a solver error
        lo, hi, self.labels = ctx["rows"]
        eq_rows = lo == hi
        try:
            res = sqp_core.solve(evaluate, x0, lo, hi, opts, trace)
        except (ValueError, np.linalg.LinAlgError) as e:
            return SolveReport(x=np.asarray(x0, float), status="solver_error", solved=False,
                               iterations=0, solve_time=time.perf_counter() - t0,
                               message=f"{type(e).__name__}: {e}")  # fmt: skip
        return SolveReport(x=res.x, status=res.status, solved=res.solved,
                           iterations=res.iterations, solve_time=time.perf_counter() - t0,
                           message=res.message, loss_history=tuple(res.loss_history),
                           objective_history=tuple(res.objective_history),
                           violation_history=tuple(res.violation_history),
                           extras={"elastic_steps": res.elastic_steps})  # fmt: skip

"""The dense SQP back-end (``solver="sqp"``) over one :class:`~casadi_interp.problem.Problem`.

Given (T, X_0) every derivative at every constraint point is affine in the controls U
(``D_r = Cx_r X_0 + Cu_r U``, exact Taylor maps, eq. 9), so position/velocity (and finite
acceleration/jerk) limits are linear rows and ∫|q^(r)|² is an exact quadratic, both built in
numpy once per ``solve`` call. Only the torques at the constraint points and the end pose/twist
are nonlinear: ONE CasADi function per structure returns them and their Jacobians w.r.t. the
point states, evaluated through ``Function.buffer()`` and chained to U in numpy. The rows are
generic blocks (:class:`Block`: value, Jacobian in U, bounds, labels) solved by
:mod:`casadi_interp.solvers.sqp_core`; "reach" minimises the quadratic, "paper" (eq. 12) runs
Gauss–Newton on the end residual; smoothness "torque" runs Gauss–Newton on Σ w |τ/τ_max|² at
the quadrature nodes.
"""

from __future__ import annotations

import dataclasses
import time

import casadi as ca
import numpy as np

from ..compiled.build import compiled_functions
from ..motion.integrator import point_maps, time_maps
from ..nlp import rules
from ..task import path_rows
from ..task.goal import GoalSpec
from . import curvature, sqp_core
from .base import SolveReport
from .linear_rows import Block, linear_rows, quadratic_objective

#: Gauss–Newton's Hessian 2JᵀJ + GN_REG·I on the "paper" residual (JᵀJ is singular: fewer
#: residuals than controls); the generated C planner reads it
GN_REG = 1e-8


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
        self.name, self.compiled, self.library = name, compiled, None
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
        if s.formulation == "paper":
            self.opts.tol_f = 1e-24
            # Gauss–Newton on eq. (12) converges in ~10–20 iterations when it converges at
            # all; a stalled start is better abandoned for the next seeded one (measured on
            # benchmarks/bench_fastcore.py: the long tail was stalls of 60–230 iterations)
            self.opts.max_iter = min(max_iter, 40)
        self._build_function()
        self.build_time = time.perf_counter() - t0

    # ---- the one nonlinear function ---------------------------------------------------------
    def _build_function(self):
        robot, m, P, G = self.robot, self.m, self.P, len(self.goals)
        self.tau_scale = rules.torque_scale(robot.limits)
        q, qd, qdd = (ca.SX.sym(nm, m) for nm in ("q", "qd", "qdd"))
        z = ca.vertcat(q, qd, qdd)
        tau = robot.symbolic["inverse_dynamics"](q, qd, qdd) / ca.DM(self.tau_scale)
        outs = [tau, ca.densify(ca.jacobian(tau, z))]
        self.n_dist, self.dist_labels = 0, []
        n_goal = sum(g.n_params for g in self.goals)
        n_obs = getattr(self.problem, "n_obstacle", 0)  # obstacles' numbers follow the goals'
        op = ca.SX.sym("op", n_obs)
        if self.collision is not None:  # distance rows at every constraint point (q only)
            dist, self.dist_labels = self.collision.rows(robot, q, op)
            self.n_dist = dist.numel()
            outs += [dist, ca.densify(ca.jacobian(dist, q))]
        # the path rows at every constraint point (q, q̇, q̈ and the point's own numbers),
        # as the symbolic form states them (task.path_rows)
        self.n_path = self.paths.n_rows if self.paths is not None else 0
        n_pnum = self.paths.n_numbers if self.paths is not None else 0
        pn = ca.SX.sym("pn", n_pnum)
        if self.n_path:
            pr = path_rows.rows(robot, self.paths, q, qd, qdd, pn)
            outs += [pr, ca.densify(ca.jacobian(pr, z))]
            self.path_labels = [(lab, -1, t) for t in self.times for lab in self.paths.labels()]
        # the obstacles' numbers only when there are any: CasADi's C for a mapped empty input
        # does not compile (casadi_copy(0, 0, 0 + i*0))
        pin = [q, qd, qdd] + ([op] if n_obs else []) + ([pn] if n_pnum else [])
        per_point = ca.Function("point_rows", pin, outs)
        if self.spec.smoothness == "torque":  # the objective's torques at the nodes
            nq = self.k * (self.n + 1)
            self.node_fn = ca.Function("node_tau", [q, qd, qdd], outs[:2]).expand().map(nq)
        # every goal's rows at its own state, one block per goal
        QG, QDG = ca.SX.sym("qg", m, G), ca.SX.sym("qdg", m, G)
        GP = ca.SX.sym("gp", n_goal + n_obs + n_pnum * P)
        rows, resid, lo, hi, self.goal_labels, off = [], [], [], [], [], 0
        for j, g in enumerate(self.goals):
            gp = GP[off: off + g.n_params]
            off += g.n_params
            r, rl, rh, lab = g.rows(robot, QG[:, j], QDG[:, j], gp)
            rows.append(r)
            resid.append(g.residual(robot, QG[:, j], QDG[:, j], gp))
            lo.append(rl)
            hi.append(rh)
            where = "target" if j == 0 else f"waypoint {j}"
            self.goal_labels += [(f"{where} {name}", i, 1.0 if j == 0 else -1.0)
                                 for name, i in lab]  # fmt: skip
        rows_v, resid_v = ca.vertcat(*rows), ca.vertcat(*resid)
        self.end_lo, self.end_hi = np.concatenate(lo), np.concatenate(hi)
        if self.spec.formulation == "paper":
            rows_v = resid_v
            self.end_lo = self.end_hi = np.zeros(resid_v.numel())
            self.goal_labels = [("target residual", j, 1.0) for j in range(resid_v.numel())]
        self.ne = rows_v.numel()
        dq = ca.vertcat(ca.vec(QG), ca.vec(QDG))
        # the curvature of the goal rows, λᵀ∇²c over the goal states: with it the SQP converges
        # fast where the goal leaves a manifold of solutions (position-only or axis goals,
        # via-points), where Gauss–Newton alone crawled (100 iterations at 1e-7 errors)
        lam_goal = ca.SX.sym("lam", rows_v.numel())
        self.goal_hess = ca.Function("goal_hess", [QG, QDG, GP, lam_goal],
                                     [ca.densify(ca.hessian(ca.dot(lam_goal, rows_v), dq)[0])])
        goal_fn = ca.Function("goal", [QG, QDG, GP],
                              [rows_v, ca.densify(ca.jacobian(rows_v, dq)),
                               ca.sumsqr(resid_v)])  # fmt: skip
        Q, QD, QDD = (ca.MX.sym(nm, m, P) for nm in ("Q", "QD", "QDD"))
        QGm, QDGm = ca.MX.sym("QG", m, G), ca.MX.sym("QDG", m, G)
        GPm = ca.MX.sym("GP", GP.numel())
        PTS = [Q, QD, QDD] + ([GPm[n_goal: n_goal + n_obs]] if n_obs else [])  # broadcast
        if n_pnum:  # one column of numbers per point
            PTS.append(ca.reshape(GPm[n_goal + n_obs:], n_pnum, P))
        pts = per_point.map(P)(*PTS)
        pts = list(pts) if isinstance(pts, (list, tuple)) else [pts]
        e, de, loss = goal_fn(QGm, QDGm, GPm)
        ins = [Q, QD, QDD, QGm, QDGm, GPm]
        fn_mx = ca.Function("sqp_nl", ins, [*pts, e, de, loss])
        self.fn = fn_mx.expand()
        keep = outs[0::2]  # the values, not the Jacobians
        vals = ca.Function("point_vals", pin, keep).map(P)(*PTS)
        vals = list(vals) if isinstance(vals, (list, tuple)) else [vals]
        e_v, _, loss_v = goal_fn(QGm, QDGm, GPm)
        fn_val_mx = ca.Function("sqp_nl_val", ins, [*vals, e_v, loss_v])
        self.fn_val = fn_val_mx.expand()
        self.fn_mx, self.fn_val_mx = fn_mx, fn_val_mx  # unexpanded: codegen.cplan's C
        if self.compiled:  # the same two functions as generated C, compiled once and cached;
            # from the MX graphs, so the per-point RNEA is one C function run in a loop (map)
            # instead of P unrolled copies: ~1 s to compile at -O1 instead of ~20 s
            what = f"the dense SQP's functions ({self.spec}, robot {robot.name!r})"
            self.library = compiled_functions([fn_mx, fn_val_mx], what,
                                              {"solver": "sqp", "robot": robot.name})  # fmt: skip
            self.fn = ca.external("sqp_nl", str(self.library))
            self.fn_val = ca.external("sqp_nl_val", str(self.library))
        nd, npr = self.n_dist, self.n_path
        # the buffers (column-major casadi = row-major numpy of the transposed shape)
        self._in = [np.zeros((P, m)) for _ in range(3)] + [np.zeros((G, m)), np.zeros((G, m)),
                                                            np.zeros(GP.numel())]  # fmt: skip
        full = [np.zeros((P, m)), np.zeros((P, 3 * m, m))]
        if nd:
            full += [np.zeros((P, nd)), np.zeros((P, m, nd))]
        if npr:
            full += [np.zeros((P, npr)), np.zeros((P, 3 * m, npr))]
        full += [np.zeros(self.ne), np.zeros((2 * m * G, self.ne)), np.zeros(1)]
        val = full[0:-3:2] + [full[-3], full[-1]]
        self._out = full
        self._evals = []
        for fn, outs_ in ((self.fn, full), (self.fn_val, val)):
            buf, ev = fn.buffer()
            for i, a in enumerate(self._in):
                buf.set_arg(i, memoryview(a))
            for i, a in enumerate(outs_):
                buf.set_res(i, memoryview(a))
            self._evals.append((buf, ev))  # the buffer must outlive its evaluator

    def nonlinear(self, D, DG, gp, jac=True):
        """At the point derivatives D and the goal states DG: torques/τ_max (P, m) and their
        ∂/∂[q; q̇; q̈] (P, 3m, m), distance rows (P, nd) and ∂/∂q (P, m, nd) if any, goal rows,
        their ∂/∂[q_g…; q̇_g…] (2mG, ne) and the stage-1 loss (without jac: Jacobians None);
        the path rows (P, npr) and their ∂/∂[q; q̇; q̈] (P, 3m, npr) are left in
        :attr:`path_out` (None without paths)."""
        for i in range(3):
            self._in[i][...] = D[i]
        self._in[3][...] = DG[0]
        self._in[4][...] = DG[1]
        self._in[5][...] = gp
        self._evals[0 if jac else 1][1]()
        o = self._out
        nd = self.n_dist
        if self.n_path:  # the path outputs sit after the distances'
            i = 4 if nd else 2
            self.path_out = (o[i].copy(), o[i + 1].copy() if jac else None)
            o = o[:i] + o[i + 2:]
        if not jac:
            return (o[0].copy(), None, o[2].copy() if nd else None, None, o[-3].copy(), None,
                    o[-1].copy())  # fmt: skip
        if nd:
            return tuple(a.copy() for a in o)
        return (o[0].copy(), o[1].copy(), None, None, o[2].copy(), o[3].copy(), o[4].copy())

    # ---- one solve ----------------------------------------------------------------------------
    def _linear_blocks(self, X0, Cx, Cu, CxT, CuT, labels: bool = True):
        """See :func:`casadi_interp.solvers.linear_rows.linear_rows`."""
        return linear_rows(self.robot.limits, self.spec, self.times, self.end, X0, Cx, Cu,
                           CxT, CuT, labels)  # fmt: skip

    def blocks(self, x, ctx, jac=True):
        """Every constraint block at x (vec U); ctx holds the per-call maps. Without jac the
        nonlinear blocks' Jacobians are None (line-search trial points)."""
        k, m, P = self.k, self.m, self.P
        U = x.reshape(k, m)
        D = ctx["off"] + np.einsum("rpi,ij->rpj", ctx["Cu"], U)
        DG = ctx["goff"] + np.einsum("rgi,ij->rgj", ctx["gCu"], U)
        tau, dtau, dist, ddist, e, de, loss = self.nonlinear(D, DG[:2], ctx["gp"], jac)
        lin = ctx["lin"]
        out = [Block("linear limits", lin[0] @ x + lin[1], lin[0], lin[2], lin[3], lin[4])]
        Jt = Jd = Je = None
        if jac:
            Cu = ctx["Cu"]
            # ∂τ[p, a]/∂U[i, j] = Σ_r dtau[p, r·m + j, a] Cu[r, p, i]
            Jt = np.einsum("prja,rpi->paij", dtau.reshape(P, 3, m, m), Cu[:3]).reshape(P * m,
                                                                                      k * m)
            if self.n_dist:
                Jd = np.einsum("pja,pi->paij", ddist, Cu[0]).reshape(P * self.n_dist, k * m)
            G = len(self.goals)
            dE = de.reshape(2, G, m, -1)  # rows of [vec(QG); vec(QDG)] = (r, g, j)
            Je = np.einsum("rgje,rgi->eij", dE, ctx["gCu"][:2]).reshape(-1, k * m)
        out.append(Block("torque", tau.ravel(), Jt, ctx["tlo"], ctx["thi"], ctx["tlab"]))
        if self.n_dist:
            out.append(Block("distance", dist.ravel(), Jd, ctx["dlo"], ctx["dhi"], ctx["dlab"]))
        if self.n_path:
            pv, dpv = self.path_out
            npr = self.n_path
            Jp = None
            if jac:
                Jp = np.einsum("prja,rpi->paij", dpv.reshape(P, 3, m, npr),
                               ctx["Cu"][:3]).reshape(P * npr, k * m)  # fmt: skip
            out.append(Block("path", pv.ravel(), Jp, np.full(P * npr, -np.inf),
                             np.zeros(P * npr), self.path_labels))  # fmt: skip
        out.append(Block("goal", e, Je, self.end_lo, self.end_hi, self.goal_labels))
        if jac and "dCu" in ctx:  # free time (solvers/free_time.py): every row's ∂/∂T at fixed W
            dD = ctx["doff"] + np.einsum("rpi,ij->rpj", ctx["dCu"], U)
            dDG = ctx["dgoff"] + np.einsum("rgi,ij->rgj", ctx["dgCu"], U)
            cols = [ctx["dlin"][0] @ x + ctx["dlin"][1],
                    np.einsum("prja,rpj->pa", dtau.reshape(P, 3, m, m), dD[:3]).ravel()]
            if self.n_dist:
                cols.append(np.einsum("pja,pj->pa", ddist, dD[0]).ravel())
            if self.n_path:
                cols.append(np.einsum("prja,rpj->pa", self.path_out[1].reshape(
                    P, 3, self.m, self.n_path), dD[:3]).ravel())  # fmt: skip
            cols.append(np.einsum("rgje,rgj->e", dE, dDG[:2]))
            for b, col in zip(out, cols):
                b.jac = np.hstack([b.jac, col[:, None]])
        return out, loss

    def _goal_curvature(self, x, ctx, lam_goal, project: bool = True) -> np.ndarray:
        """Zᵀ P(λᵀ∇²c) Z in U: the goal rows' Lagrangian curvature over the goal states, mapped
        by their affine maps Z and projected onto the PSD cone (DAQP needs a convex QP);
        ``project=False``: Zᵀ (λᵀ∇²c) Z, symmetrised only."""
        if not np.any(lam_goal):
            return 0.0  # type: ignore[return-value]
        k, m, G = self.k, self.m, len(self.goals)
        U = x.reshape(k, m)
        DG = ctx["goff"] + np.einsum("rgi,ij->rgj", ctx["gCu"], U)
        Hz = np.asarray(self.goal_hess(DG[0].T, DG[1].T, ctx["gp"], lam_goal))
        Hz = curvature.psd_part(Hz) if project else 0.5 * (Hz + Hz.T)
        Z = np.zeros((2 * m * G, k * m))
        for r in range(2):
            for g in range(G):
                for j in range(m):
                    Z[r * m * G + g * m + j, j::m] = ctx["gCu"][r, g]
        return Z.T @ Hz @ Z

    def _ctx(self, p):
        """The per-call maps for parameters p: point maps, goal-time maps, linear rows, the
        quadratic."""
        n, k = self.n, self.k
        X0, gp, times, T = self.unpack(np.asarray(p, float))
        dt = T / k
        Cx, Cu = point_maps(n, k, dt, self.fracs)
        gCx, gCu = time_maps(n, k, dt, np.r_[T, times])  # the final goal first, then vias
        ctx = self.maps_ctx(X0, gp, Cx, Cu, gCx, gCu)
        if self.spec.formulation == "paper":
            return ctx
        return ctx | self._objective_ctx(X0, dt)

    def _objective_ctx(self, X0, dt: float) -> dict:
        """What the reach objective needs (no rows): the smoothness quadratic, or the torque
        quadrature's maps."""
        n, k, m = self.n, self.k, self.m
        if self.spec.smoothness == "torque":  # Σ w |τ/τ_max|² at the quadrature nodes
            nodes, weights = rules.quadrature(n + 1)
            Cxn, Cun = point_maps(n, k, dt, nodes)
            return {"tquad": (Cxn @ X0, Cun, np.tile(weights * dt, k))}
        ox, Gq, W = quadratic_objective(self.spec, X0, dt)
        return {"quad": (ox, Gq, W, np.kron(2 * Gq.T @ (W[:, None] * Gq), np.eye(m)))}

    def _torque_objective(self, x, ctx, jac: bool = True):
        """S(U) = Σ_nodes w |τ/τ_max|² (eq. 11 at the Gauss–Legendre nodes), its gradient and
        Gauss–Newton Hessian 2 Jᵀ W J (a sum of squares: exact first order, PSD)."""
        k, m = self.k, self.m
        off, Cun, W = ctx["tquad"]
        D = off + np.einsum("rpi,ij->rpj", Cun, x.reshape(k, m))
        tau, dtau = self.node_fn(D[0].T, D[1].T, D[2].T)
        tau = np.asarray(tau)  # (m, nodes)
        Wr = np.repeat(W, m)
        r = tau.T.ravel()  # (node, joint)
        f = float(np.sum(Wr * r * r))
        if not jac:
            return f, None, None
        A = np.asarray(dtau).reshape(m, W.size, 3, m)  # [a, p, r, j] = ∂τ_a(p)/∂q^(r)_j
        J = np.einsum("aprj,rpi->paij", A, Cun[:3]).reshape(W.size * m, k * m)
        return f, 2 * J.T @ (Wr * r), 2 * J.T @ (Wr[:, None] * J)

    def start_torque(self, X0) -> np.ndarray:
        """τ at the start state X0 (order, dof): the robot's CasADi RNEA (~0.1 ms; the numpy
        one takes ~1 ms, once per solve)."""
        z = np.zeros(self.m)
        return np.asarray(self.robot.symbolic["inverse_dynamics"](
            X0[0], X0[1] if self.n >= 2 else z, X0[2] if self.n >= 3 else z)).ravel()

    def maps_ctx(self, X0, gp, Cx, Cu, gCx, gCu, lin=None, tau0=None) -> dict:
        """The rows' context from the point maps (Cx, Cu) and the goal-time maps (gCx, gCu):
        offsets, linear rows (``lin`` if the caller has them), bounds and labels; ``tau0``:
        the start's torques if known (:meth:`start_torque`)."""
        m = self.m
        fam = rules.torque_family(self.robot.limits, self.spec)
        if np.any(np.isfinite(fam.hi)):  # on the first interval never tighter than the start's
            tau0 = self.start_torque(X0) if tau0 is None else tau0
        tlo, thi = fam.bounds(self.times, self.k, tau0, joints=np.arange(m))
        ctx = {"off": Cx @ X0, "Cu": Cu, "goff": gCx @ X0, "gCu": gCu, "gp": gp,
               "lin": lin or self._linear_blocks(X0, Cx, Cu, gCx[:, 0], gCu[:, 0]),
               "tlo": tlo.ravel(), "thi": thi.ravel(),
               "tlab": [("torque", j, t) for t in self.times for j in range(m)]}  # fmt: skip
        if self.n_dist:
            # a margin at the points (1 mm + 10 % of the clearance), as the limits have theirs:
            # the exact distance dips between constraint points; the dense check uses the
            # clearance itself
            assert self.collision is not None  # n_dist > 0 comes from a collision spec
            bound = rules.distance_bound(self.collision.clearance)
            ctx["dlo"] = np.full(self.P * self.n_dist, bound)
            ctx["dhi"] = np.full(self.P * self.n_dist, np.inf)
            ctx["dlab"] = [(lab, -1, t) for t in self.times for lab in self.dist_labels]
        return ctx

    def objective(self, x, p, ctx=None):
        """The reach objective S(U) (exact quadratic) at x; the stage-1 loss for "paper"."""
        if self.spec.formulation == "paper":
            return self.loss(x, p, ctx)
        if ctx is None:  # only the objective's maps, not every row's
            X0, _, _, T = self.unpack(np.asarray(p, float))
            ctx = self._objective_ctx(X0, T / self.k)
        if "tquad" in ctx:
            return self._torque_objective(np.asarray(x, float), ctx, jac=False)[0]
        ox, Gq, W, _ = ctx["quad"]
        R = ox + Gq @ np.asarray(x, float).reshape(self.k, self.m)
        return float(np.sum(W[:, None] * R * R))

    def loss(self, x, p, ctx=None):
        """Σ residual² of the goals (eq. 12 for the paper's goal, Euler angles modulo 2π)."""
        ctx = ctx or self._ctx(p)
        blocks, loss = self.blocks(np.asarray(x, float), ctx, jac=False)
        if self.spec.formulation == "paper" and self.goals[0].is_full:
            r = blocks[-1].value.copy()
            r[3:6] = (r[3:6] + np.pi) % (2 * np.pi) - np.pi
            extra = r[12:]
            return float(r[:12] @ r[:12] + extra @ extra)
        return float(loss[0])

    def solve(self, x0: np.ndarray, p: np.ndarray, max_iter: int | None = None,
              max_elastic: int = 0, trace: list | None = None) -> SolveReport:  # fmt: skip
        """Solve from x0 with parameters p (``max_iter``: this call's iteration limit;
        ``max_elastic``: give up after that many elastic steps, 0 = never; ``trace``: a list
        that gets one :class:`~casadi_interp.solvers.sqp_core.TraceRow` per iteration)."""
        t0 = time.perf_counter()
        k, m = self.k, self.m
        ctx = self._ctx(p)
        opts = self.opts
        if max_iter is not None or max_elastic:
            opts = dataclasses.replace(opts, max_iter=opts.max_iter if max_iter is None
                                       else max_iter, max_elastic=max_elastic)  # fmt: skip
        paper = self.spec.formulation == "paper"

        def evaluate(x, jac=True, lam=None, exact=False):
            blocks, loss = self.blocks(x, ctx, jac)
            if paper:
                r, Jr = blocks[-1].value, blocks[-1].jac
                blocks = blocks[:-1]
            g = np.concatenate([b.value for b in blocks])
            J = np.vstack([b.jac for b in blocks]) if jac else None
            if paper:
                if not jac:
                    return float(r @ r), None, None, g, None, float(loss[0])
                return (float(r @ r), 2 * Jr.T @ r, 2 * Jr.T @ Jr + GN_REG * np.eye(k * m),
                        g, J, float(loss[0]))  # fmt: skip
            if "tquad" in ctx:
                f, grad, Hq = self._torque_objective(x, ctx, jac)
            else:
                ox, Gq, W, Hq = ctx["quad"]
                R = ox + Gq @ x.reshape(k, m)
                f = float(np.sum(W[:, None] * R * R))
                grad = (2 * Gq.T @ (W[:, None] * R)).ravel() if jac else None
            if lam is not None and jac:
                Hx = None
                if exact:  # near a solution: Newton's curvature, convex on J_eq's null space
                    Hx = curvature.convexified(
                        Hq + self._goal_curvature(x, ctx, lam[-self.ne:], project=False),
                        J[eq_rows])  # fmt: skip
                Hq = Hx if Hx is not None else Hq + self._goal_curvature(x, ctx, lam[-self.ne:])
            return f, grad, Hq, g, J, float(loss[0])

        blocks, _ = self.blocks(np.asarray(x0, float), ctx, jac=False)
        if paper:
            blocks = blocks[:-1]
        self.labels = [lab for b in blocks for lab in b.labels]
        lo = np.concatenate([b.lo for b in blocks])
        hi = np.concatenate([b.hi for b in blocks])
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

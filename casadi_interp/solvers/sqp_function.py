"""The dense SQP's one nonlinear CasADi function per structure, and its evaluation.

Only the torques at the constraint points, the distance and path rows there and the goal rows
at the goal states are nonlinear in the point states: one CasADi function returns them and
their Jacobians w.r.t. those states (``fn``; ``fn_val`` the values only), evaluated through
``Function.buffer()`` into preallocated numpy arrays; :class:`~.sqp.SqpBackend` chains them to
the controls U. The unexpanded MX graphs (``fn_mx``, ``fn_val_mx``) and the goal rows'
curvature (``goal_hess``) are what the generated C planner is built from (:mod:`.cplan`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..compiled.build import compiled_functions
from ..nlp import rules
from ..symbolic.buffered import Buffered
from ..task import path_rows


class SqpFunction:
    """The nonlinear rows of one problem structure (``robot``, ``spec``, its ``goals``,
    ``collision`` and ``paths`` rows, ``n_obstacle`` obstacle numbers) at the constraint points
    at ``times``; ``compiled``: both functions as generated C, compiled once and cached
    (``library``)."""

    def __init__(self, robot, spec, goals, collision, paths, n_obstacle: int, times,
                 compiled: bool = False):  # fmt: skip
        self.robot, self.spec, self.goals = robot, spec, goals
        self.collision, self.paths, self.times = collision, paths, times
        self.m, self.P = robot.dof, len(times)
        self.library = None
        self._build(n_obstacle, compiled)

    def _build(self, n_obs, compiled):
        robot, m, P, G = self.robot, self.m, self.P, len(self.goals)
        self.tau_scale = rules.torque_scale(robot.limits)
        q, qd, qdd = (ca.SX.sym(nm, m) for nm in ("q", "qd", "qdd"))
        z = ca.vertcat(q, qd, qdd)
        tau = robot.symbolic["inverse_dynamics"](q, qd, qdd) / ca.DM(self.tau_scale)
        outs = [tau, ca.densify(ca.jacobian(tau, z))]
        self.n_dist, self.dist_labels = 0, []
        n_goal = sum(g.n_params for g in self.goals)
        op = ca.SX.sym("op", n_obs)  # obstacles' numbers follow the goals'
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
            lam_p = ca.SX.sym("lam_p", self.n_path)  # their Lagrangian curvature, below
            path_hess_pt = ca.Function(
                "path_hess_pt", [q, qd, qdd] + ([pn] if n_pnum else []) + [lam_p],
                [ca.densify(ca.hessian(ca.dot(lam_p, pr), z)[0])])  # fmt: skip
            self.path_labels = [(lab, -1, t) for t in self.times for lab in self.paths.labels()]
        # the obstacles' numbers only when there are any: CasADi's C for a mapped empty input
        # does not compile (casadi_copy(0, 0, 0 + i*0))
        pin = [q, qd, qdd] + ([op] if n_obs else []) + ([pn] if n_pnum else [])
        per_point = ca.Function("point_rows", pin, outs)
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
        self._goal_hess = Buffered(self.goal_hess)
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
        self.path_hess = None
        if self.n_path:
            # the path rows' λᵀ∇²c at every point over its (q, q̇, q̈), (3m, P·3m): with the
            # goal rows' it makes the Newton steps Newton's where a path row is active (a
            # line path crawled linearly without it: 80 iterations where 12 do)
            LP = ca.MX.sym("LP", self.n_path, P)
            hess = path_hess_pt.map(P)(*PTS[:3], *PTS[3 + bool(n_obs):], LP)
            self.path_hess = ca.Function("path_hess", [Q, QD, QDD, GPm, LP], [hess])
            self._path_hess = Buffered(self.path_hess.expand())
        if compiled:  # the same two functions as generated C, compiled once and cached;
            # from the MX graphs, so the per-point RNEA is one C function run in a loop (map)
            # instead of P unrolled copies: ~1 s to compile at -O1 instead of ~20 s
            what = f"the dense SQP's functions ({self.spec}, robot {robot.name!r})"
            self.library = compiled_functions([fn_mx, fn_val_mx], what,
                                              {"solver": "sqp", "robot": robot.name})  # fmt: skip
            self.fn = ca.external("sqp_nl", str(self.library))
            self.fn_val = ca.external("sqp_nl_val", str(self.library))
        nd, npr = self.n_dist, self.n_path
        # the buffers (column-major casadi = row-major numpy of the transposed shape)
        # the states, one array: (q, q̇, q̈) at the points, then (q, q̇) at the goals
        self._states = np.zeros((3 * P + 2 * G, m))
        self._D = self._states[:3 * P].reshape(3, P, m)
        self._DG = self._states[3 * P:].reshape(2, G, m)
        self._in = [*self._D, *self._DG, np.zeros(GP.numel())]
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

    def path_curvature(self, D, gp, lam) -> np.ndarray:
        """λᵀ∇²c of the path rows at each point over its [q; q̇; q̈]: (P, 3m, 3m) at the point
        derivatives D (3, P, m) with their multipliers lam (P, n_path) (:attr:`path_hess`)."""
        H = self._path_hess(D[0], D[1], D[2], gp, lam)[0]  # (P·3m, 3m): symmetric blocks
        return H.reshape(self.P, 3 * self.m, 3 * self.m)

    def goal_curvature(self, DG, gp, lam) -> np.ndarray:
        """λᵀ∇²c of the goal rows over [vec(q_g…); vec(q̇_g…)] at the goal states DG (2, G, m)
        (:attr:`goal_hess` through a buffer)."""
        return self._goal_hess(DG[0], DG[1], gp, lam)[0].T

    def evaluate(self, D, DG, gp, jac=True):
        """At the point derivatives D and the goal states DG: torques/τ_max (P, m) and their
        ∂/∂[q; q̇; q̈] (P, 3m, m), distance rows (P, nd) and ∂/∂q (P, m, nd) if any, goal rows,
        their ∂/∂[q_g…; q̇_g…] (2mG, ne) and the stage-1 loss (without jac: Jacobians None);
        the path rows (P, npr) and their ∂/∂[q; q̇; q̈] (P, 3m, npr) are left in
        :attr:`path_out` (None without paths)."""
        self._D[...] = D[:3]
        self._DG[...] = DG[:2]
        return self._run(gp, jac)

    @staticmethod
    def state_maps(off, Cu, goff, gCu) -> tuple[np.ndarray, np.ndarray]:
        """The affine maps (offset, matrix) from U to the states :meth:`evaluate_affine` reads
        ((q, q̇, q̈) at the points, then (q, q̇) at the goals) from the point maps' offsets and
        matrices (r, p, ·) and the goal-time maps' (r, g, ·)."""
        m, k = off.shape[-1], Cu.shape[-1]
        return (np.concatenate([off[:3].reshape(-1, m), goff[:2].reshape(-1, m)]),
                np.concatenate([Cu[:3].reshape(-1, k), gCu[:2].reshape(-1, k)]))

    def evaluate_affine(self, off, C, U, gp, jac=True):
        """:meth:`evaluate` at the states off + C U (:meth:`state_maps`), formed in place."""
        np.einsum("ai,ij->aj", C, U, out=self._states)
        self._states += off
        return self._run(gp, jac)

    def _run(self, gp, jac):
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
